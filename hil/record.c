/* SPDX-License-Identifier: GPL-3.0-or-later */
/* record.c - the recording's ring and its writer thread. */
#include "record.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

static const char *const event_names[] = {"stale", "fresh", "lockstep_timeout", "reject",
					  "overrun"};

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
				it->code ? "applied" : "rejected");
		break;
	case REC_STATE:
		fprintf(r->state, "%.9f", (double)it->tick * r->dt_s);
		for (size_t i = 0; i < r->ops->n_out && i < REC_MAX_VALS; i++)
			fprintf(r->state, ",%.17g", it->v[i]);
		fputc('\n', r->state);
		break;
	case REC_EVENT: {
		const char *what = "";
		char num[16];
		if ((it->code == 0 || it->code == 1) && it->arg >= 0 && (size_t)it->arg < r->n_rx)
			what = r->rx_names[it->arg];
		else if (it->code == 3)
			what = hil_reject_name((hil_reject)it->arg);
		else
			what = (snprintf(num, sizeof num, "%d", it->arg), num);
		fprintf(r->events, "%.9f,%lld,%s,%s\n", (double)it->tick * r->dt_s, (long long)it->tick,
			it->code >= 0 && it->code < 5 ? event_names[it->code] : "?", what);
		break;
	}
	}
}

static void *writer(void *arg)
{
	recorder *r = arg;
	for (;;) {
		size_t t = atomic_load_explicit(&r->tail, memory_order_relaxed);
		size_t h = atomic_load_explicit(&r->head, memory_order_acquire);
		if (t == h) {
			if (atomic_load(&r->stop))
				break;
			struct timespec ts = {0, 2000000};
			nanosleep(&ts, NULL);
			continue;
		}
		while (t != h) {
			write_item(r, &r->ring[t & (r->cap - 1)]);
			t++;
		}
		atomic_store_explicit(&r->tail, t, memory_order_release);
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
	r->cap = 1u << 15;
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	r->ring = calloc(r->cap, sizeof *r->ring); /* touched now, not in the loop */
	r->can = open_in(r, "can.log");
	r->applied = open_in(r, "applied.csv");
	r->state = open_in(r, "state.csv");
	r->events = open_in(r, "events.csv");
	if (!r->ring || !r->can || !r->applied || !r->state || !r->events) {
		rec_close(r);
		return -EIO;
	}
	memset(r->ring, 0, r->cap * sizeof *r->ring);
	fprintf(r->applied, "can_log_line,tick,result\n");
	fprintf(r->events, "t [s],tick,event,what\n");
	state_header(r);
	if (pthread_create(&r->th, NULL, writer, r)) {
		rec_close(r);
		return -EAGAIN;
	}
	r->started = 1;
	return 0;
}

void rec_push(recorder *r, const rec_item *it)
{
	size_t h = atomic_load_explicit(&r->head, memory_order_relaxed);
	size_t t = atomic_load_explicit(&r->tail, memory_order_acquire);
	if (h - t >= r->cap) {
		atomic_fetch_add(&r->dropped, 1);
		return;
	}
	r->ring[h & (r->cap - 1)] = *it;
	atomic_store_explicit(&r->head, h + 1, memory_order_release);
}

void rec_close(recorder *r)
{
	if (r->started) {
		atomic_store(&r->stop, 1);
		pthread_join(r->th, NULL);
		r->started = 0;
	}
	FILE **fs[] = {&r->can, &r->applied, &r->state, &r->events};
	for (size_t i = 0; i < 4; i++) {
		if (*fs[i])
			fclose(*fs[i]);
		*fs[i] = NULL;
	}
	free(r->ring);
	r->ring = NULL;
}
