/* SPDX-License-Identifier: GPL-3.0-or-later */
/* record.c - the recording's ring and its writer thread. */
#include "record.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

static const char *const event_names[] = {"stale", "fresh", "lockstep_timeout", "reject",
					  "overrun", "plant_error", "clamped", "fault"};

static FILE *open_in(const recorder *r, const char *name)
{
	char path[600];
	snprintf(path, sizeof path, "%s/%s", r->dir, name);
	return fopen(path, "w");
}

static void write_item(recorder *r, const rec_item *it)
{
	char line[256];
	switch (it->kind) {
	case REC_RX:
	case REC_TX:
		can_log_format(&it->f, r->iface, line, sizeof line);
		fprintf(r->can, "%s\n", line);
		r->can_lines++;
		if (it->kind == REC_RX)
			fprintf(r->applied, "%ld,%lld,%s\n", r->can_lines, (long long)it->tick,
				it->code == REC_RX_AFTER_END ? "after_end"
				: it->code == REC_RX_FAULT_DROPPED ? "fault_dropped"
				: it->code == REC_RX_APPLIED ? "applied"
							     : "rejected");
		break;
	case REC_EVENT: {
		const char *what = "";
		char num[16];
		if ((it->code == 0 || it->code == 1) && it->arg >= 0 && (size_t)it->arg < r->n_rx)
			what = r->rx_names[it->arg];
		else if (it->code == 3)
			what = hil_reject_name((hil_reject)it->arg);
		else if (it->code == 5)
			what = strerror(it->arg);
		else if (it->code == 6 && it->arg >= 0 && (size_t)it->arg < r->n_tx)
			what = r->tx_names[it->arg];
		else if (it->code == 7 && it->arg >= 0 && (size_t)it->arg < r->n_fault_names)
			what = r->fault_names[it->arg];
		else
			what = (snprintf(num, sizeof num, "%d", it->arg), num);
		fprintf(r->events, "%.9f,%lld,%s,%s\n", (double)it->tick * r->dt_s, (long long)it->tick,
			it->code >= 0 && it->code < 8 ? event_names[it->code] : "?", what);
		break;
	}
	}
}

static void write_row(recorder *r, const rec_row *row)
{
	fprintf(r->state, "%.9f", (double)row->tick * r->dt_s);
	for (size_t i = 0; i < r->ops->n_out && i < REC_MAX_VALS; i++)
		fprintf(r->state, ",%.17g", row->v[i]);
	fputc('\n', r->state);
}

static int ring_init(rec_ring *g, size_t cap, size_t size)
{
	g->cap = cap;
	g->size = size;
	g->buf = malloc(cap * size);
	if (!g->buf)
		return -ENOMEM;
	memset(g->buf, 0, cap * size);   /* touched now, not in the loop */
	return 0;
}

/* The next free slot, or NULL (counted as a drop) when the ring is full. */
static void *ring_slot(recorder *r, rec_ring *g)
{
	size_t h = atomic_load_explicit(&g->head, memory_order_relaxed);
	size_t t = atomic_load_explicit(&g->tail, memory_order_acquire);
	if (h - t >= g->cap) {
		atomic_fetch_add(&r->dropped, 1);
		return NULL;
	}
	return g->buf + (h & (g->cap - 1)) * g->size;
}

static void ring_commit(rec_ring *g)
{
	size_t h = atomic_load_explicit(&g->head, memory_order_relaxed);
	atomic_store_explicit(&g->head, h + 1, memory_order_release);
}

/* Writes what is in the ring; returns how many. */
static size_t ring_drain(recorder *r, rec_ring *g, int rows)
{
	size_t t = atomic_load_explicit(&g->tail, memory_order_relaxed);
	size_t h = atomic_load_explicit(&g->head, memory_order_acquire);
	size_t n = h - t;
	for (; t != h; t++) {
		const void *p = g->buf + (t & (g->cap - 1)) * g->size;
		if (rows)
			write_row(r, p);
		else
			write_item(r, p);
	}
	atomic_store_explicit(&g->tail, t, memory_order_release);
	return n;
}

static void *writer(void *arg)
{
	recorder *r = arg;
	for (;;) {
		if (ring_drain(r, &r->items, 0) + ring_drain(r, &r->rows, 1))
			continue;
		if (atomic_load(&r->stop)) {
			/* what was pushed before the stop */
			ring_drain(r, &r->items, 0);
			ring_drain(r, &r->rows, 1);
			break;
		}
		/* 10 ms: the rings hold seconds; fewer wake-ups cost the loop's
		 * CPU less (under user-mode-linux a wake-up is a costly trap) */
		struct timespec ts = {0, 10000000};
		nanosleep(&ts, NULL);
	}
	return NULL;
}

static void state_header(recorder *r)
{
	fprintf(r->state, "t [s]");
	for (size_t i = 0; i < r->ops->n_out && i < REC_MAX_VALS; i++)
		fprintf(r->state, ",%s [%s]", r->ops->out[i].name, r->ops->out[i].unit);
	fputc('\n', r->state);
}

int rec_open(recorder *r, const char *dir, const hil_plant_ops *ops, const char *iface, double dt_s)
{
	memset(r, 0, sizeof *r);
	snprintf(r->dir, sizeof r->dir, "%s", dir);
	r->ops = ops;
	r->iface = iface;
	r->dt_s = dt_s;
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	int rc_i = ring_init(&r->items, REC_ITEM_SLOTS, sizeof(rec_item));
	int rc_r = ring_init(&r->rows, REC_ROW_SLOTS, sizeof(rec_row));
	r->can = open_in(r, "can.log");
	r->applied = open_in(r, "applied.csv");
	r->state = open_in(r, "state.csv");
	r->events = open_in(r, "events.csv");
	if (rc_i || rc_r) {
		rec_close(r, NULL, 0);
		return -ENOMEM;
	}
	if (!r->can || !r->applied || !r->state || !r->events) {
		rec_close(r, NULL, 0);
		return -EIO;
	}
	fprintf(r->applied, "can_log_line,tick,result\n");
	fprintf(r->events, "t [s],tick,event,what\n");
	state_header(r);
	if (pthread_create(&r->th, NULL, writer, r)) {
		rec_close(r, NULL, 0);
		return -EAGAIN;
	}
	r->started = 1;
	return 0;
}

void rec_push(recorder *r, const rec_item *it)
{
	rec_item *slot = ring_slot(r, &r->items);
	if (slot) {
		*slot = *it;
		ring_commit(&r->items);
	}
}

void rec_push_state(recorder *r, int64_t tick, const double *v, size_t n)
{
	rec_row *slot = ring_slot(r, &r->rows);
	if (slot) {
		slot->tick = tick;
		memcpy(slot->v, v, sizeof(double) * (n < REC_MAX_VALS ? n : REC_MAX_VALS));
		ring_commit(&r->rows);
	}
}

int rec_close(recorder *r, char *err, size_t n)
{
	if (r->started) {
		atomic_store(&r->stop, 1);
		pthread_join(r->th, NULL);
		r->started = 0;
	}
	FILE **fs[] = {&r->can, &r->applied, &r->state, &r->events};
	static const char *const names[] = {"can.log", "applied.csv", "state.csv", "events.csv"};
	int failed = 0;
	for (size_t i = 0; i < 4; i++) {
		if (*fs[i]) {
			/* a write that failed (disk full, a file-size limit) sets the
			 * stream's error flag; fclose reports what was still buffered */
			int bad = ferror(*fs[i]);
			errno = 0;
			if ((fclose(*fs[i]) || bad) && failed++ == 0 && err)
				snprintf(err, n, "%s/%s: %s", r->dir, names[i],
					 strerror(errno ? errno : EIO));
		}
		*fs[i] = NULL;
	}
	free(r->items.buf);
	free(r->rows.buf);
	r->items.buf = r->rows.buf = NULL;
	return failed;
}
