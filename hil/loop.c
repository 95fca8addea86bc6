/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * loop.c - the bridge's loop.  Simulation time is an integer count of
 * ticks; iteration k advances the plant from k*T to (k+1)*T:
 *
 *   apply the frames received during the previous tick, in kernel time-stamp
 *   order -> stale check -> [inputs seam] -> plant step -> [outputs seam]
 *   -> feedback frames due at tick k+1 -> PlantSync(k+1) on its cycle
 *   -> record -> receive (lockstep: wait for the commands that echo k+1;
 *   realtime: sleep to the absolute start of the next tick).
 *
 * The loop thread never allocates, never prints and never blocks on a file:
 * the recording goes through a ring to its own thread.
 */
#include "hil.h"
#include "record.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>

#define PEND_MAX HIL_PEND_MAX
#define EV_STALE 0
#define EV_FRESH 1
#define EV_LOCKSTEP_TIMEOUT 2
#define EV_REJECT 3
#define EV_OVERRUN 4
#define EV_PLANT_ERROR 5
#define EV_TX_CLAMP 6
#define EV_FAULT 7
_Static_assert(HIL_MAX_MSGS <= 64, "clamp_seen holds a bit a feedback message");

typedef struct rx_track {
	int64_t last_tick;   /* tick of the last frame applied */
	int64_t last_cmd;    /* its Tick signal */
	int last_alive, same_alive;
	int seen, stale;
} rx_track;

/* What the progress view shows, published by the loop with a sequence lock. */
typedef struct snapshot {
	_Atomic unsigned seq;
	double t_s, speed_mps, depth_m, att_rad[3];
	uint64_t rx, tx, rejects, stale;
	int64_t wake_max_ns;
} snapshot;

typedef struct bridge {
	hil_config *c;
	const hil_run_opts *o;
	const hil_plant_ops *ops;
	void *plant;
	double u[HIL_MAX_PORTS], y[HIL_MAX_PORTS + HIL_BP_N]; /* y: the plant's, then the bridge's own */
	can_sock sock;
	rx_track trk[HIL_MAX_MSGS];
	uint8_t tx_alive[HIL_MAX_MSGS], sync_alive;
	int64_t period_ns, n_ticks;
	int64_t sync_sent_rt_ns;  /* CLOCK_REALTIME of the last sync sent */
	int64_t rt_off_ns;        /* CLOCK_REALTIME less CLOCK_MONOTONIC, read once a second */
	int64_t tick_rt_ns;       /* the tick's start on CLOCK_REALTIME: its frames' stamp */
	can_msg txq[HIL_MAX_MSGS + 1]; /* a tick's frames, sent together */
	can_msg fx[64];                /* frames the fault layer hands in, one tick's */
	double uf[HIL_MAX_PORTS];      /* the inputs after the actuator faults */
	int txq_rc[HIL_MAX_MSGS + 1];
	size_t n_txq;
	int64_t sync_tick;        /* its tick */
	int response_seen;
	hil_stats *st;
	recorder rec;
	can_msg pend[PEND_MAX];
	size_t n_pend;
	uint64_t pend_overflow;
	double vals[CAN_MAX_SIGS]; /* a message's signals: the catalog holds no more */
	uint8_t act[CAN_MAX_SIGS];
	int state_every;
	hil_faults faults;
	snapshot snap;
	int port_speed, port_depth, port_att[3];
	FILE *replay_log, *replay_applied;
	can_msg replay_next;
	int64_t replay_next_tick;
	long replay_line;
	uint64_t clamp_seen;     /* feedback messages (bit i: c->tx[i]) that have clamped */
	int replay_eof;
	long replay_aline;       /* lines of applied.csv read (the header is line 1) */
	long replay_last_tick;
	int replay_next_dropped; /* replay_next was lost to an rx fault in the recorded run */
	char replay_err[300];    /* why the recording stopped reading as one */
} bridge;

static volatile sig_atomic_t g_stop;

static void on_signal(int s)
{
	(void)s;
	g_stop = 1;
}

static int64_t now_ns(clockid_t c)
{
	struct timespec ts;
	clock_gettime(c, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

const char *hil_reject_name(hil_reject r)
{
	static const char *const n[] = {"unknown_id", "wrong_dlc", "out_of_range", "nan",
					"not_a_command", "error_frame"};
	return r < HIL_REJ_N ? n[r] : "?";
}

void hil_histo_add(hil_histo *h, int64_t ns)
{
	if (ns < 0)
		ns = 0;
	h->n++;
	h->sum_ns = h->sum_ns > INT64_MAX - ns ? INT64_MAX : h->sum_ns + ns;   /* saturates */
	if (ns > h->max_ns)
		h->max_ns = ns;
	int64_t us = ns / 1000;
	if (us >= HIL_LAT_BUCKETS)
		h->over++;
	else
		h->b[us]++;
}

int64_t hil_histo_pct(const hil_histo *h, double p)
{
	if (!h->n)
		return 0;
	uint64_t want = (uint64_t)ceil(p * (double)h->n), acc = 0;
	if (want == 0)
		want = 1;
	for (int i = 0; i < HIL_LAT_BUCKETS; i++) {
		acc += h->b[i];
		if (acc >= want)
			return (int64_t)i * 1000 + 500;
	}
	return h->max_ns;
}

static void event(bridge *b, int64_t tick, int code, int arg)
{
	rec_item it = {.kind = REC_EVENT, .tick = tick, .code = code, .arg = arg};
	rec_push(&b->rec, &it);
	if (b->o->sink.event) {
		static const int kinds[] = {HIL_EVK_STALE, HIL_EVK_FRESH, HIL_EVK_LOCKSTEP_TIMEOUT,
					    HIL_EVK_REJECT, HIL_EVK_OVERRUN, HIL_EVK_PLANT_ERROR,
					    HIL_EVK_TX_CLAMP, HIL_EVK_FAULT};
		const char *what = code == EV_FAULT ? (arg >= 0 && (size_t)arg < b->faults.n_names
						       ? b->faults.names[arg] : "fault")
				   : code == EV_REJECT ? hil_reject_name((hil_reject)arg)
				   : (code == EV_STALE || code == EV_FRESH) ? b->c->rx[arg].msg->name
				   : code == EV_OVERRUN ? "overrun"
				   : code == EV_PLANT_ERROR ? strerror(arg)
				   : code == EV_TX_CLAMP ? b->c->tx[arg].msg->name
							 : "lockstep timeout";
		b->o->sink.event(b->o->sink.ctx, tick, kinds[code], what);
	}
}

/* Count a frame under its id and direction (a bounded linear search). */
static void count_id(hil_stats *st, const can_msg *f, int tx)
{
	uint8_t ext = (f->flags & CAN_MSG_EFF) != 0;
	for (uint32_t i = 0; i < st->n_ids; i++) {
		hil_id_count *c = &st->per_id[i];
		if (c->id == f->id && c->ext == ext && c->tx == tx) {
			c->frames++;
			return;
		}
	}
	if (st->n_ids == HIL_MAX_IDS) {
		st->ids_over++;
		return;
	}
	st->per_id[st->n_ids++] = (hil_id_count){.id = f->id, .ext = ext, .tx = (uint8_t)tx, .frames = 1};
}

/* ------------------------------------------------------------- receive */

static void reject(bridge *b, int64_t tick, hil_reject why)
{
	if (b->st->rejects[why]++ == 0)
		event(b, tick, EV_REJECT, (int)why);
}

static int find_rx(const bridge *b, const can_msg *f)
{
	for (size_t i = 0; i < b->c->n_rx; i++) {
		const can_msgdef *m = b->c->rx[i].msg;
		if (m->id == f->id && m->ext == !!(f->flags & CAN_MSG_EFF))
			return (int)i;
	}
	return -1;
}

/* Validate a command frame and write its values to the plant inputs. */
static int apply_frame(bridge *b, int64_t tick, const can_msg *f)
{
	if (f->flags & CAN_MSG_ERR) {
		reject(b, tick, HIL_REJ_ERROR_FRAME);
		return 0;
	}
	int i = find_rx(b, f);
	if (i < 0) {
		reject(b, tick, can_dbc_find_id(b->c->dbc, f->id, !!(f->flags & CAN_MSG_EFF))
					? HIL_REJ_NOT_COMMAND : HIL_REJ_UNKNOWN_ID);
		return 0;
	}
	const hil_rx_msg *r = &b->c->rx[i];
	if (f->len != r->msg->dlc || (f->flags & CAN_MSG_RTR)) {
		reject(b, tick, HIL_REJ_WRONG_DLC);
		return 0;
	}
	int out_of_range = can_msg_decode(r->msg, f, b->vals, b->act);
	if (out_of_range < 0) {
		reject(b, tick, HIL_REJ_WRONG_DLC);
		return 0;
	}
	for (size_t k = 0; k < r->n; k++)
		if (!isfinite(b->vals[r->b[k].sig])) {
			reject(b, tick, HIL_REJ_NAN); /* NaN or infinite: a float signal gone bad */
			return 0;
		}
	if (out_of_range > 0) {
		reject(b, tick, HIL_REJ_OUT_OF_RANGE);
		return 0;
	}
	for (size_t k = 0; k < r->n; k++)
		b->u[r->b[k].port] = b->vals[r->b[k].sig] * r->b[k].scale + r->b[k].offset;
	rx_track *t = &b->trk[i];
	if (r->alive_sig >= 0) {
		int a = (int)b->vals[r->alive_sig];
		t->same_alive = t->seen && a == t->last_alive ? t->same_alive + 1 : 0;
		t->last_alive = a;
	}
	if (r->tick_sig >= 0)
		t->last_cmd = (int64_t)b->vals[r->tick_sig];
	t->last_tick = tick;
	t->seen = 1;
	b->st->rx_applied++;
	return 1;
}

/* Insertion sort by time stamp: the list is short and nearly sorted, and
 * unlike qsort it never allocates. */
static void sort_by_stamp(can_msg *f, size_t n)
{
	for (size_t i = 1; i < n; i++) {
		can_msg x = f[i];
		size_t j = i;
		while (j > 0 && f[j - 1].t_ns > x.t_ns) {
			f[j] = f[j - 1];
			j--;
		}
		f[j] = x;
	}
}

/* Frames received during the last tick, applied now in time-stamp order. */
static void apply_pending(bridge *b, int64_t tick)
{
	/* frames the fault layer held back (delayed) or repeats, first: they
	 * came before this tick's own */
	if (b->faults.rx_extra) {
		size_t n = b->faults.rx_extra(b->faults.ctx, tick, b->fx, sizeof b->fx / sizeof b->fx[0]);
		for (size_t i = 0; i < n; i++) {
			b->st->rx_fault_added++;
			int ok = apply_frame(b, tick, &b->fx[i]);
			rec_item it = {.kind = REC_RX, .tick = tick,
				       .code = ok ? REC_RX_APPLIED : REC_RX_REJECTED, .f = b->fx[i]};
			rec_push(&b->rec, &it);
		}
	}
	/* a replay feeds them in the order they were applied already */
	if (b->n_pend > 1 && b->c->mode != HIL_REPLAY)
		sort_by_stamp(b->pend, b->n_pend);
	for (size_t i = 0; i < b->n_pend; i++) {
		can_msg f = b->pend[i];
		int pass = b->faults.rx_frame ? b->faults.rx_frame(b->faults.ctx, tick, &f) : 1;
		int ok = pass ? apply_frame(b, tick, &f) : 0;
		if (!pass)
			b->st->rx_fault_dropped++; /* a scripted loss: recorded as such */
		/* recorded as applied (a corrupted frame as the bridge took it), a
		 * dropped one as it came */
		rec_item it = {.kind = REC_RX, .tick = tick,
			       .code = !pass ? REC_RX_FAULT_DROPPED : ok ? REC_RX_APPLIED : REC_RX_REJECTED,
			       .f = pass ? f : b->pend[i]};
		rec_push(&b->rec, &it);
	}
	b->n_pend = 0;
}

/* Drain the socket into the pending list (non-blocking); a full list
 * drops what follows and counts it, or with keep, leaves it in the socket. */
static void receive_some(bridge *b, int keep)
{
	can_msg f;
	int64_t now_rt = 0;
	int rc = 0;
	int bad = 0;
	while ((!keep || b->n_pend < PEND_MAX) &&
	       ((rc = can_sock_recv(&b->sock, &f)) == 1 || (rc == -EPROTO && bad++ < PEND_MAX))) {
		if (rc == -EPROTO)
			continue; /* not a frame: counted by the socket (rx_bad_size) */
		b->st->rx_frames++;
		count_id(b->st, &f, 0);
		if (f.t_ns <= 0) {   /* a socket pair stamps nothing: the time it was read, once a batch */
			if (!now_rt)
				now_rt = now_ns(CLOCK_MONOTONIC) + b->rt_off_ns;
			f.t_ns = now_rt;
		}
		if (b->n_pend == PEND_MAX) {
			b->pend_overflow++;
			b->st->rx_overflow++;
			continue;
		}
		b->pend[b->n_pend++] = f;
		if (!b->response_seen && b->sync_sent_rt_ns > 0 && find_rx(b, &f) >= 0) {
			b->response_seen = 1;
			hil_histo_add(&b->st->response, f.t_ns - b->sync_sent_rt_ns);
		}
	}
	if (rc < 0 && b->o->bus_fd <= 0)
		can_sock_check_link(&b->sock);
}

static void receive(bridge *b)
{
	receive_some(b, 0);
}

/* --------------------------------------------------------------- stale */

static void check_stale(bridge *b, int64_t tick)
{
	for (size_t i = 0; i < b->c->n_rx; i++) {
		rx_track *t = &b->trk[i];
		const hil_rx_msg *r = &b->c->rx[i];
		int64_t window = hil_stale_window(b->c, r);
		int missing = t->seen ? tick - t->last_tick > window : tick > window;
		int frozen = r->alive_sig >= 0 && t->same_alive >= b->c->stale_alive_frames;
		int stale = missing || frozen;
		if (stale && !t->stale) {
			b->st->stale_events++;
			event(b, tick, EV_STALE, (int)i);
		} else if (!stale && t->stale) {
			event(b, tick, EV_FRESH, (int)i);
			hil_fresh_inputs(b->c, r, b->u);
		}
		t->stale = stale;
		if (stale)
			hil_stale_inputs(b->c, r, b->u);
	}
}

/* ---------------------------------------------------------------- send */

/* A frame for the bus: it goes out with the tick's others (flush_tx),
 * stamped with the tick's start. */
static void flush_tx(bridge *b, int64_t tick);

static void send_frame(bridge *b, int64_t tick, can_msg *f)
{
	if (b->faults.tx_frame && !b->faults.tx_frame(b->faults.ctx, tick, f)) {
		b->st->tx_fault_dropped++;
		return;
	}
	if (b->n_txq == sizeof b->txq / sizeof b->txq[0])
		flush_tx(b, tick);
	f->t_ns = b->tick_rt_ns;
	b->txq[b->n_txq++] = *f;
}

/* The tick's frames in one system call where the bus takes them all. */
static void flush_tx(bridge *b, int64_t tick)
{
	if (!b->n_txq)
		return;
	can_sock_send_many(&b->sock, b->txq, b->n_txq, b->txq_rc);
	for (size_t i = 0; i < b->n_txq; i++) {
		int rc = b->txq_rc[i];
		if (rc < 0 && rc != -ENOBUFS) {
			/* refused, not sent and not queued: counted, and not in can.log,
			 * which holds what went on the bus (ENOBUFS under the DROP policy
			 * is the socket's own tx_dropped) */
			if (b->st->tx_errors++ == 0)
				b->st->tx_error_code = -rc;
			continue;
		}
		b->st->tx_frames++;
		count_id(b->st, &b->txq[i], 1);
		rec_item it = {.kind = REC_TX, .tick = tick, .f = b->txq[i]};
		rec_push(&b->rec, &it);
	}
	b->n_txq = 0;
}

void hil_tx_values(const hil_tx_msg *t, const double *y, uint8_t *alive, double *vals)
{
	for (size_t k = 0; k < t->n_const; k++)
		vals[t->const_sig[k]] = t->const_val[k];
	for (size_t k = 0; k < t->n; k++)
		vals[t->b[k].sig] = (y[t->b[k].port] - t->b[k].offset) / t->b[k].scale;
	if (t->alive_sig >= 0)
		vals[t->alive_sig] = (*alive)++ & 15;
}

static void send_feedback(bridge *b, int64_t tick)
{
	for (size_t i = 0; i < b->c->n_tx; i++) {
		const hil_tx_msg *t = &b->c->tx[i];
		if (tick % t->period_ticks != t->phase_ticks)
			continue;
		hil_tx_values(t, b->y, &b->tx_alive[i], b->vals);
		can_msg f;
		int nc = can_msg_encode(t->msg, b->vals, CAN_RANGE_CLAMP, &f, NULL);
		if (nc < 0) { /* a NaN output: nothing to send */
			b->st->tx_encode_errors++;
			continue;
		}
		if (nc > 0) { /* an output past its signal's range: sent at the limit */
			b->st->tx_clamped += (uint64_t)nc;
			if (!(b->clamp_seen & (1ull << i))) { /* i < HIL_MAX_MSGS <= 64 */
				b->clamp_seen |= 1ull << i;
				event(b, tick, EV_TX_CLAMP, (int)i);
			}
		}
		send_frame(b, tick, &f);
	}
}

static void send_sync(bridge *b, int64_t tick)
{
	const hil_config *c = b->c;
	memset(b->vals, 0, sizeof b->vals);
	b->vals[c->sync_tick_sig] = (double)(tick & 0xffffffff);
	if (c->sync_period_sig >= 0)
		b->vals[c->sync_period_sig] = 1e6 / c->rate_hz * c->sync_period_ticks;
	if (c->sync_alive_sig >= 0)
		b->vals[c->sync_alive_sig] = b->sync_alive++ & 15;
	can_msg f;
	if (can_msg_encode(c->sync_msg, b->vals, CAN_RANGE_CLAMP, &f, NULL) >= 0) {
		send_frame(b, tick, &f);
		b->sync_sent_rt_ns = f.t_ns;
		b->sync_tick = tick;
		b->response_seen = 0;
	}
}

/* --------------------------------------------------------------- modes */

/* Lockstep: have all command frames that carry a tick echoed `tick`? */
static int commands_in(const bridge *b, int64_t tick)
{
	for (size_t i = 0; i < b->c->n_rx; i++) {
		const hil_rx_msg *r = &b->c->rx[i];
		if (r->tick_sig < 0)
			continue;
		int found = 0;
		for (size_t k = 0; k < b->n_pend && !found; k++) {
			const can_msg *f = &b->pend[k];
			if (f->id != r->msg->id || r->msg->ext != !!(f->flags & CAN_MSG_EFF) ||
			    f->len < r->msg->dlc)
				continue;
			uint64_t raw;
			if (can_sig_get_raw(&r->msg->sigs[r->tick_sig], f->data, f->len, &raw) == 0 &&
			    (int64_t)can_sig_raw_to_phys(&r->msg->sigs[r->tick_sig], raw) == (tick & 0xffffffff))
				found = 1;
		}
		if (!found)
			return 0;
	}
	return 1;
}

static void wait_lockstep(bridge *b, int64_t tick)
{
	int64_t deadline = now_ns(CLOCK_MONOTONIC) + (int64_t)(b->c->lockstep_timeout_s * 1e9);
	/* the board's answer comes within microseconds when it has a CPU of its
	 * own: polled for without sleeping first (loop.lockstep_spin_us), each
	 * wake-up of the wait saved */
	long spin = (long)(b->c->lockstep_spin_us * 1e3);
	receive(b);
	while (!commands_in(b, tick) && !g_stop) {
		int64_t left = deadline - now_ns(CLOCK_MONOTONIC);
		if (left <= 0) {
			b->st->lockstep_timeouts++;
			event(b, tick, EV_LOCKSTEP_TIMEOUT, 0);
			return;
		}
		can_sock_wait_spin(&b->sock, (int)(left / 1000000) + 1, spin);
		receive(b);
	}
}

static int open_replay(bridge *b, const char *dir)
{
	char p[600];
	snprintf(p, sizeof p, "%s/can.log", dir);
	b->replay_log = fopen(p, "r");
	snprintf(p, sizeof p, "%s/applied.csv", dir);
	b->replay_applied = fopen(p, "r");
	if (!b->replay_log || !b->replay_applied)
		return -ENOENT;
	char hdr[128];
	if (!fgets(hdr, sizeof hdr, b->replay_applied) || strcmp(hdr, "can_log_line,tick,result\n"))
		return -EINVAL;
	b->replay_aline = 1;
	b->replay_next_tick = -1;
	/* as many ticks as the recording ran, unless told otherwise */
	snprintf(p, sizeof p, "%s/manifest.json", dir);
	FILE *m = fopen(p, "r");
	char line[256];
	long long ticks;
	while (m && fgets(line, sizeof line, m))
		if (sscanf(line, " \"ticks\": %lld", &ticks) == 1 && b->o->duration_s <= 0)
			b->n_ticks = ticks;
	if (m)
		fclose(m);
	return 0;
}

/* A recording that does not read as one: the replay stops there, and the
 * run fails with the file, line and reason (hil_run returns -EBADMSG). */
static int replay_bad(bridge *b, const char *file, long line, const char *why)
{
	if (!b->replay_err[0])
		snprintf(b->replay_err, sizeof b->replay_err, "%s/%s:%ld: %s", b->o->replay_dir, file,
			 line, why);
	return -2;
}

/* The next received frame of the recording and the tick it was applied at:
 * 0, -1 at the end of applied.csv, -2 for a recording that is not one. */
static int replay_advance(bridge *b)
{
	char a[128], line[512] = "", res[32], tail;
	long want_line, tick;
	if (!fgets(a, sizeof a, b->replay_applied))
		return -1;
	b->replay_aline++;
	if (sscanf(a, "%ld,%ld,%31[a-z_]%c", &want_line, &tick, res, &tail) != 4 || tail != '\n' ||
	    (strcmp(res, "applied") && strcmp(res, "rejected") && strcmp(res, "after_end") &&
	     strcmp(res, "fault_dropped")))
		return replay_bad(b, "applied.csv", b->replay_aline,
				  "want can_log_line,tick,applied|rejected|after_end|fault_dropped");
	if (want_line <= b->replay_line)
		return replay_bad(b, "applied.csv", b->replay_aline,
				  "can_log_line does not increase");
	if (tick < b->replay_last_tick)
		return replay_bad(b, "applied.csv", b->replay_aline, "tick goes backwards");
	while (b->replay_line < want_line) {
		if (!fgets(line, sizeof line, b->replay_log))
			return replay_bad(b, "applied.csv", b->replay_aline,
					  "can_log_line past the end of can.log");
		b->replay_line++;
	}
	char iface[32];
	can_diag d;
	if (can_log_parse(line, &b->replay_next, iface, sizeof iface, &d))
		return replay_bad(b, "can.log", b->replay_line, d.msg[0] ? d.msg : "not a candump -L line");
	b->replay_next_tick = b->replay_last_tick = tick;
	b->replay_next_dropped = !strcmp(res, "fault_dropped");
	return 0;
}

static void replay_feed(bridge *b, int64_t tick)
{
	if (b->replay_eof)
		return;
	if (b->replay_next_tick < 0 && replay_advance(b)) {
		b->replay_eof = 1;
		return;
	}
	while (b->replay_next_tick == tick) {
		if (b->n_pend == PEND_MAX) { /* the bridge never records more */
			replay_bad(b, "applied.csv", b->replay_aline, "more frames in one tick than "
				   "the bridge takes");
			b->replay_eof = 1;
			return;
		}
		if (b->replay_next_dropped) { /* lost to a fault in the run: lost again */
			b->st->rx_frames++;
			b->st->rx_fault_dropped++;
			rec_item it = {.kind = REC_RX, .tick = tick, .code = REC_RX_FAULT_DROPPED,
				       .f = b->replay_next};
			rec_push(&b->rec, &it);
			if (replay_advance(b)) {
				b->replay_eof = 1;
				return;
			}
			continue;
		}
		b->pend[b->n_pend++] = b->replay_next;
		b->st->rx_frames++;
		if (replay_advance(b)) {
			b->replay_eof = 1;
			return;
		}
	}
}

/* ------------------------------------------------------------ realtime */

static void realtime_setup(bridge *b, char *warn, size_t n)
{
	struct sched_param sp = {.sched_priority = 80};
	warn[0] = 0;
	if (b->c->cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		CPU_SET(b->c->cpu, &set);
		if (sched_setaffinity(0, sizeof set, &set))
			snprintf(warn + strlen(warn), n - strlen(warn), "cannot pin to CPU %d: %s; ", b->c->cpu,
				 strerror(errno));
	}
	if (sched_setscheduler(0, SCHED_FIFO, &sp))
		snprintf(warn + strlen(warn), n - strlen(warn),
			 "no SCHED_FIFO (%s): wake-up latency will suffer; ", strerror(errno));
	if (mlockall(MCL_CURRENT | MCL_FUTURE))
		snprintf(warn + strlen(warn), n - strlen(warn), "no mlockall (%s); ", strerror(errno));
	volatile char stack[256 * 1024]; /* prefault the stack the loop will use */
	memset((char *)stack, 0, sizeof stack);
}

static void sleep_abs(int64_t t)
{
	struct timespec ts = {.tv_sec = t / 1000000000, .tv_nsec = t % 1000000000};
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !g_stop)
		;
}

/* The tick's start at t: asleep until spin_ns before it, then reading the
 * clock until it comes (loop.wake_spin_us).  A wake-up then costs what the
 * sleep's own lateness leaves past the margin, not the whole of it, and the
 * loop's code and data are still in the caches when the tick starts; the
 * price is the margin's CPU time every tick.  The time read at the end. */
static int64_t wait_tick(int64_t t, int64_t spin_ns)
{
	if (spin_ns <= 0) {
		sleep_abs(t);
		return now_ns(CLOCK_MONOTONIC);
	}
	sleep_abs(t - spin_ns);
	int64_t n;
	while ((n = now_ns(CLOCK_MONOTONIC)) < t && !g_stop) {
#if defined(__x86_64__) || defined(__i386__)
		__builtin_ia32_pause();
#endif
	}
	return n;
}

/* ---------------------------------------------------------------- run */

static void record_state(bridge *b, int64_t tick)
{
	if (tick % b->state_every)
		return;
	rec_push_state(&b->rec, tick, b->y, b->ops->n_out);
}

/* Outputs of tick `tick` out on the bus, then the sync (lockstep waits). */
static void publish(bridge *b, int64_t tick)
{
	b->ops->outputs(b->plant, b->y);
	if (b->faults.outputs)
		b->faults.outputs(b->faults.ctx, tick, b->y, b->ops->n_out);
	if (b->c->mode != HIL_REPLAY) {
		/* the bridge's own figures, after the plant's outputs */
		double *bp = b->y + b->ops->n_out;
		uint64_t rej = 0;
		for (int r = 0; r < HIL_REJ_N; r++)
			rej += b->st->rejects[r];
		bp[HIL_BP_REJECTS] = (double)rej;
		bp[HIL_BP_STALE] = (double)b->st->stale_events;
		bp[HIL_BP_OVERRUNS] = (double)b->st->overruns;
		bp[HIL_BP_SKIPPED] = (double)b->st->skipped_ticks;
		bp[HIL_BP_RX] = (double)b->st->rx_frames;
		bp[HIL_BP_LOCKSTEP_TIMEOUTS] = (double)b->st->lockstep_timeouts;
		bp[HIL_BP_PLANT_ERRORS] = (double)b->st->plant_errors;
		send_feedback(b, tick);
		if (tick % b->c->sync_period_ticks == 0)
			send_sync(b, tick);
		if (b->faults.tx_extra) {   /* not faulted again */
			size_t n = b->faults.tx_extra(b->faults.ctx, tick, b->fx,
						      sizeof b->fx / sizeof b->fx[0]);
			for (size_t i = 0; i < n; i++) {
				if (b->n_txq == sizeof b->txq / sizeof b->txq[0])
					flush_tx(b, tick);
				b->fx[i].t_ns = b->tick_rt_ns;
				b->txq[b->n_txq++] = b->fx[i];
				b->st->tx_fault_added++;
			}
		}
		flush_tx(b, tick);
	}
	record_state(b, tick);
	if (b->o->sink.state)
		b->o->sink.state(b->o->sink.ctx, tick, (double)tick * (double)b->period_ns * 1e-9, b->y,
				 b->ops->n_out);
}

static double port_or_nan(const bridge *b, int i)
{
	return i >= 0 ? b->y[i] : NAN;
}

/* Publish the progress snapshot (a sequence lock: the reader retries). */
static void snap_publish(bridge *b, int64_t k)
{
	snapshot *s = &b->snap;
	unsigned q = atomic_load_explicit(&s->seq, memory_order_relaxed);
	atomic_store_explicit(&s->seq, q + 1, memory_order_relaxed);
	atomic_thread_fence(memory_order_release);
	s->t_s = (double)k / b->c->rate_hz;
	s->speed_mps = port_or_nan(b, b->port_speed);
	s->depth_m = port_or_nan(b, b->port_depth);
	for (int i = 0; i < 3; i++)
		s->att_rad[i] = port_or_nan(b, b->port_att[i]);
	s->rx = b->st->rx_frames;
	s->tx = b->st->tx_frames;
	s->rejects = 0;
	for (int r = 0; r < HIL_REJ_N; r++)
		s->rejects += b->st->rejects[r];
	s->stale = b->st->stale_events;
	s->wake_max_ns = b->st->wake.max_ns;
	atomic_thread_fence(memory_order_release);
	atomic_store_explicit(&s->seq, q + 2, memory_order_relaxed);
}

static void snap_read(bridge *b, snapshot *out)
{
	unsigned q1, q2;
	do {
		q1 = atomic_load_explicit(&b->snap.seq, memory_order_acquire);
		out->t_s = b->snap.t_s;
		out->speed_mps = b->snap.speed_mps;
		out->depth_m = b->snap.depth_m;
		memcpy(out->att_rad, b->snap.att_rad, sizeof out->att_rad);
		out->rx = b->snap.rx;
		out->tx = b->snap.tx;
		out->rejects = b->snap.rejects;
		out->stale = b->snap.stale;
		out->wake_max_ns = b->snap.wake_max_ns;
		atomic_thread_fence(memory_order_acquire);
		q2 = atomic_load_explicit(&b->snap.seq, memory_order_relaxed);
	} while (q1 != q2 || (q1 & 1));
}

static int one_tick(bridge *b, int64_t k)
{
	if (b->c->mode == HIL_REPLAY)
		replay_feed(b, k);
	apply_pending(b, k);
	check_stale(b, k);
	/* the actuator faults change what the plant gets this step, not the
	 * commands in force (a copy: a fault that ends leaves them as sent) */
	const double *u = b->u;
	if (b->faults.inputs) {
		memcpy(b->uf, b->u, b->ops->n_in * sizeof b->uf[0]);
		b->faults.inputs(b->faults.ctx, k, b->uf, b->ops->n_in);
		u = b->uf;
	}
	if (b->faults.params)
		b->faults.params(b->faults.ctx, k, b->plant);
	int rc = b->ops->step(b->plant, u, (double)b->period_ns * 1e-9);
	if (rc) {
		/* the plant keeps its last valid state and the loop goes on (the
		 * controller still gets its frames); counted, recorded, reported */
		if (b->st->plant_errors++ == 0) {
			b->st->plant_error_tick = k;
			b->st->plant_error_code = rc < 0 ? -rc : rc;
			event(b, k, EV_PLANT_ERROR, b->st->plant_error_code);
		}
	}
	publish(b, k + 1);
	return rc;
}

/* The wall clock's offset from the monotonic one, for the frames' stamps:
 * read once a second rather than once a frame (a system call each, and
 * under user-mode-linux a costly one). */
static void clock_offset(bridge *b)
{
	int64_t m0 = now_ns(CLOCK_MONOTONIC), r = now_ns(CLOCK_REALTIME), m1 = now_ns(CLOCK_MONOTONIC);
	b->rt_off_ns = r - (m0 + (m1 - m0) / 2);
}

/* Two clock reads a tick: at the wake-up (lockstep: the tick's start) and
 * at the end of its work, which gives the compute time and the overrun. */
static void run_loop(bridge *b, atomic_llong *progress)
{
	int64_t t0 = now_ns(CLOCK_MONOTONIC) + 2 * b->period_ns, next = t0;
	int64_t ticks_per_s = b->period_ns > 0 ? 1000000000 / b->period_ns : 1000;
	hil_config *c = b->c;
	clock_offset(b);   /* for the stamps of what comes before the first tick */
	if (c->mode == HIL_LOCKSTEP)
		wait_lockstep(b, 0);
	int64_t spin_ns = c->mode == HIL_REALTIME ? (int64_t)(c->wake_spin_us * 1e3) : 0;
	for (int64_t k = 0; k < b->n_ticks && !g_stop; k++) {
		int64_t c0;
		if (c->mode == HIL_REALTIME) {
			c0 = wait_tick(next, spin_ns);
			hil_histo_add(&b->st->wake, c0 - next);
			receive(b);
		} else {
			c0 = now_ns(CLOCK_MONOTONIC);
		}
		if (k % (ticks_per_s > 0 ? ticks_per_s : 1) == 0)
			clock_offset(b);
		b->tick_rt_ns = c0 + b->rt_off_ns;
		one_tick(b, k);
		if (b->faults.next_event) {
			int64_t et;
			int arg;
			while (b->faults.next_event(b->faults.ctx, &et, &arg)) {
				b->st->fault_events++;
				event(b, et, EV_FAULT, arg);
			}
		}
		int64_t end = now_ns(CLOCK_MONOTONIC);
		hil_histo_add(&b->st->compute, end - c0);
		b->st->ticks++;
		if (b->o->sink.stats && (k + 1) % 100 == 0) {
			b->st->sock = b->sock.st; /* the socket's counters, live */
			b->o->sink.stats(b->o->sink.ctx, b->st);
		}
		if ((k + 1) % 50 == 0)
			snap_publish(b, k + 1);
		atomic_store(progress, k + 1);
		if (c->mode == HIL_LOCKSTEP && (k + 1) % c->sync_period_ticks == 0)
			wait_lockstep(b, k + 1);
		if (c->mode == HIL_REALTIME) {
			next += b->period_ns;
			if (end > next) {
				b->st->overruns++;
				event(b, k + 1, EV_OVERRUN, 0);
				if (c->overrun == HIL_OVERRUN_SKIP) {
					int64_t behind = (end - next) / b->period_ns + 1;
					b->st->skipped_ticks += (uint64_t)behind;
					next += behind * b->period_ns; /* resume on the grid */
				}
			}
		}
	}
}

/* ------------------------------------------------------------ progress */

typedef struct progress_ctx {
	bridge *b;
	atomic_llong done;
	atomic_int stop;
} progress_ctx;

static void *progress_thread(void *arg)
{
	progress_ctx *p = arg;
	int64_t t0 = now_ns(CLOCK_MONOTONIC);
	uint64_t rx0 = 0, tx0 = 0;
	double w0 = 0;
	while (!atomic_load(&p->stop)) {
		struct timespec ts = {0, 500000000};
		nanosleep(&ts, NULL);
		snapshot s;
		snap_read(p->b, &s);
		double w = (double)(now_ns(CLOCK_MONOTONIC) - t0) * 1e-9, dw = w - w0 > 0 ? w - w0 : 1;
		/* only what the robot has: a fish has no depth, roll or pitch */
		const bridge *b = p->b;
		char line[320];
		int k = snprintf(line, sizeof line, "\rhil run: t %6.2f s", s.t_s);
		if (b->port_speed >= 0)
			k += snprintf(line + k, sizeof line - (size_t)k, " | speed %6.3f m/s", s.speed_mps);
		if (b->port_depth >= 0)
			k += snprintf(line + k, sizeof line - (size_t)k, " | depth %6.3f m", s.depth_m);
		if (b->port_att[0] >= 0 && b->port_att[1] >= 0)
			k += snprintf(line + k, sizeof line - (size_t)k, " | roll %6.1f pitch %6.1f yaw %6.1f deg",
				      s.att_rad[0] * 57.29578, s.att_rad[1] * 57.29578, s.att_rad[2] * 57.29578);
		else if (b->port_att[2] >= 0)
			k += snprintf(line + k, sizeof line - (size_t)k, " | heading %6.1f deg",
				      s.att_rad[2] * 57.29578);
		fprintf(stderr, "%s | rx %5.0f/s tx %5.0f/s | rejects %llu stale %llu | wake max %.2f ms ",
			line, (double)(s.rx - rx0) / dw, (double)(s.tx - tx0) / dw, (unsigned long long)s.rejects,
			(unsigned long long)s.stale, s.wake_max_ns / 1e6);
		rx0 = s.rx;
		tx0 = s.tx;
		w0 = w;
	}
	fprintf(stderr, "\n");
	return NULL;
}

static int setup(bridge *b, hil_config *c, const hil_run_opts *o, hil_stats *st)
{
	char err[256] = "";
	const char *names[HIL_MAX_PARAMS];
	memset(b, 0, sizeof *b);
	memset(st, 0, sizeof *st);
	st->plant_error_tick = -1;
	if (c->ops->n_in > HIL_MAX_PORTS || c->ops->n_out > HIL_MAX_PORTS) {
		fprintf(stderr, "hil run: plant %s has %zu inputs and %zu outputs; the bridge holds %d of each\n",
			c->ops->name, c->ops->n_in, c->ops->n_out, HIL_MAX_PORTS);
		return -E2BIG;
	}
	b->c = c;
	b->o = o;
	b->st = st;
	b->ops = c->ops;
	b->period_ns = (int64_t)llround(1e9 / c->rate_hz);
	double dur = o->duration_s > 0 ? o->duration_s : c->duration_s;
	b->n_ticks = (int64_t)llround(dur * c->rate_hz);
	b->port_speed = hil_port_index(b->ops->out, b->ops->n_out, "vel.u");
	b->port_depth = hil_port_index(b->ops->out, b->ops->n_out, "depth");
	b->port_att[0] = hil_port_index(b->ops->out, b->ops->n_out, "att.roll");
	b->port_att[1] = hil_port_index(b->ops->out, b->ops->n_out, "att.pitch");
	b->port_att[2] = hil_port_index(b->ops->out, b->ops->n_out, "att.yaw");
	if (b->port_att[2] < 0)
		b->port_att[2] = hil_port_index(b->ops->out, b->ops->n_out, "heading");
	b->state_every = (int)lround(c->rate_hz / c->state_rate_hz);
	if (b->state_every < 1)
		b->state_every = 1;
	for (size_t i = 0; i < c->n_params; i++)
		names[i] = c->param_name[i];
	int rc = b->ops->create(&b->plant, c->variant, c->seed, c->n_params, names, c->param_value, err,
				sizeof err);
	if (rc) {
		fprintf(stderr, "%s: %s\n", c->path, err);
		return rc;
	}
	b->ops->inputs0(b->plant, b->u);
	if (o->faults)
		b->faults = *o->faults;
	const char *iface = o->iface ? o->iface : c->iface;
	/* a catalog with frames longer than 8 bytes is CAN FD: the socket must
	 * send and take them (an FD-less socket refuses them) */
	int fd = c->sync_msg->dlc > 8;
	for (size_t i = 0; i < c->n_rx; i++)
		fd |= c->rx[i].msg->dlc > 8;
	for (size_t i = 0; i < c->n_tx; i++)
		fd |= c->tx[i].msg->dlc > 8;
	if (c->mode != HIL_REPLAY && o->bus_fd > 0) {
		memset(&b->sock, 0, sizeof b->sock);
		b->sock.fd = o->bus_fd;
		b->sock.link_up = 1;
		snprintf(b->sock.ifname, sizeof b->sock.ifname, "pair");
		can_sock_opts_default(&b->sock.opts);
		b->sock.opts.tx_policy = CAN_TX_QUEUE;
		b->sock.opts.fd_frames = fd;
	} else if (c->mode != HIL_REPLAY) {
		can_sock_opts so;
		can_sock_opts_default(&so);
		so.tx_policy = CAN_TX_QUEUE;
		so.rcvbuf = 1 << 20;
		so.fd_frames = fd;
		rc = can_sock_open(&b->sock, iface, &so);
		if (rc) {
			fprintf(stderr, "hil run: cannot open CAN interface %s: %s\n", iface, strerror(-rc));
			return rc;
		}
	} else {
		b->sock.fd = -1;
		struct stat si, so_;
		if (o->replay_dir && stat(o->replay_dir, &si) == 0 && stat(o->out_dir, &so_) == 0 &&
		    si.st_dev == so_.st_dev && si.st_ino == so_.st_ino) {
			fprintf(stderr, "hil run: --out %s is the recording being replayed: it would be "
				"overwritten as it is read; give another --out\n", o->out_dir);
			return -EINVAL;
		}
		if (!o->replay_dir || open_replay(b, o->replay_dir)) {
			fprintf(stderr, "hil run: replay needs a recording (--replay DIR with can.log and "
				"applied.csv)\n");
			return -ENOENT;
		}
	}
	rc = rec_open(&b->rec, o->out_dir, b->ops, iface, 1.0 / c->rate_hz);
	for (size_t i = 0; !rc && i < c->n_rx; i++)
		b->rec.rx_names[i] = c->rx[i].msg->name;
	b->rec.n_rx = c->n_rx;
	for (size_t i = 0; !rc && i < c->n_tx; i++)
		b->rec.tx_names[i] = c->tx[i].msg->name;
	b->rec.n_tx = c->n_tx;
	b->rec.fault_names = o->faults ? o->faults->names : NULL;
	b->rec.n_fault_names = o->faults ? o->faults->n_names : 0;
	if (rc) {
		fprintf(stderr, "hil run: cannot write the recording in %s: %s\n", o->out_dir, strerror(-rc));
		return rc;
	}
	return 0;
}

void hil_json_str(FILE *f, const char *s)
{
	fputc('"', f);
	for (; s && *s; s++) {
		unsigned char ch = (unsigned char)*s;
		if (ch == '"' || ch == '\\')
			fprintf(f, "\\%c", ch);
		else if (ch < 0x20)
			fprintf(f, "\\u%04x", ch);
		else
			fputc(ch, f);
	}
	fputc('"', f);
}

/* manifest.json; rec_err: why the recording is incomplete ("" when it is
 * whole).  A manifest that cannot be written says why in err. */
static void write_manifest(bridge *b, const char *dir, const char *rec_err, char *err, size_t n)
{
	char p[600];
	snprintf(p, sizeof p, "%s/manifest.json", dir);
	FILE *f = fopen(p, "w");
	if (!f) {
		snprintf(err, n, "%s: %s", p, strerror(errno));
		return;
	}
	const hil_stats *st = b->st;
	fprintf(f, "{\n  \"version\": \"%s\",\n  \"config\": \"%s\",\n  \"config_hash\": \"%016llx\",\n"
		   "  \"robot\": \"%s\",\n"
		   "  \"plant\": \"%s\",\n  \"variant\": \"%s\",\n  \"catalog\": \"%s\",\n"
		   "  \"catalog_hash\": \"%016llx\",\n  \"seed\": %llu,\n  \"mode\": \"%s\",\n"
		   "  \"rate_hz\": %.17g,\n  \"ticks\": %llu,\n",
		HIL_VERSION_STR, b->c->path, (unsigned long long)b->c->config_hash, b->c->robot, b->c->plant, b->c->variant, b->c->dbc_path,
		(unsigned long long)can_dbc_hash(b->c->dbc), (unsigned long long)b->c->seed,
		hil_mode_name(b->c->mode), b->c->rate_hz, (unsigned long long)st->ticks);
	fprintf(f, "  \"params\": {");
	for (size_t i = 0; i < b->c->n_params; i++)
		fprintf(f, "%s\"%s\": %.17g", i ? ", " : "", b->c->param_name[i], b->c->param_value[i]);
	fprintf(f, "},\n  \"rx_frames\": %llu,\n  \"rx_applied\": %llu,\n  \"rx_after_end\": %llu,\n"
		   "  \"tx_frames\": %llu,\n  \"rejects\": {", (unsigned long long)st->rx_frames,
		(unsigned long long)st->rx_applied, (unsigned long long)st->rx_after_end,
		(unsigned long long)st->tx_frames);
	for (int r = 0; r < HIL_REJ_N; r++)
		fprintf(f, "%s\"%s\": %llu", r ? ", " : "", hil_reject_name((hil_reject)r),
			(unsigned long long)st->rejects[r]);
	fprintf(f, "},\n  \"plant_errors\": %llu,\n  \"plant_error_tick\": %lld,\n"
		   "  \"plant_error\": ", (unsigned long long)st->plant_errors,
		(long long)st->plant_error_tick);
	hil_json_str(f, st->plant_errors ? strerror(st->plant_error_code) : "");
	fprintf(f, ",\n");
	const can_sock_stats *ss = &st->sock;
	fprintf(f, "  \"rx_fault_dropped\": %llu,\n", (unsigned long long)st->rx_fault_dropped);
	fprintf(f, "  \"rx_fault_added\": %llu,\n  \"tx_fault_dropped\": %llu,\n  \"tx_fault_added\": %llu,\n"
		   "  \"fault_events\": %llu,\n",
		(unsigned long long)st->rx_fault_added, (unsigned long long)st->tx_fault_dropped,
		(unsigned long long)st->tx_fault_added, (unsigned long long)st->fault_events);
	fprintf(f, "  \"tx_clamped\": %llu,\n  \"tx_encode_errors\": %llu,\n",
		(unsigned long long)st->tx_clamped, (unsigned long long)st->tx_encode_errors);
	fprintf(f, "  \"tx_unsent\": %llu,\n", (unsigned long long)st->tx_unsent);
	fprintf(f, "  \"tx_errors\": %llu,\n  \"tx_error\": ", (unsigned long long)st->tx_errors);
	hil_json_str(f, st->tx_errors ? strerror(st->tx_error_code) : "");
	fprintf(f, ",\n  \"socket\": {\"rx_dropped\": %llu, \"rx_bad_size\": %llu, \"rx_error_frames\": %llu, \"tx_enobufs\": %llu, "
		   "\"tx_dropped\": %llu, \"tx_queued\": %llu, \"link_down\": %llu, \"link_up\": %llu, "
		   "\"reopen\": %llu},\n", (unsigned long long)ss->rx_dropped,
		(unsigned long long)ss->rx_bad_size, (unsigned long long)ss->rx_errors, (unsigned long long)ss->tx_enobufs,
		(unsigned long long)ss->tx_dropped, (unsigned long long)ss->tx_queued,
		(unsigned long long)ss->link_down, (unsigned long long)ss->link_up,
		(unsigned long long)ss->reopen);
	char why[400];
	int valid = hil_realtime_valid(b->c, st, why, sizeof why);
	fprintf(f, "  \"realtime_valid\": %s,\n  \"realtime_invalid_why\": ", valid ? "true" : "false");
	hil_json_str(f, why);
	fprintf(f, ",\n  \"miss_budget\": %g,\n", b->c->miss_budget);
	fprintf(f, "  \"recording_error\": ");
	hil_json_str(f, rec_err);
	fprintf(f, ",\n  \"replay_error\": ");
	hil_json_str(f, b->replay_err);
	fprintf(f, ",\n");
	fprintf(f, "  \"stale_events\": %llu,\n  \"lockstep_timeouts\": %llu,\n"
		   "  \"overruns\": %llu,\n  \"skipped_ticks\": %llu,\n  \"recording_dropped\": %llu,\n"
		   "  \"pending_overflow\": %llu,\n"
		   "  \"wake_p50_us\": %.1f,\n  \"wake_p99_us\": %.1f,\n  \"wake_max_us\": %.1f,\n"
		   "  \"compute_p99_us\": %.1f,\n  \"response_p50_us\": %.1f\n}\n",
		(unsigned long long)st->stale_events, (unsigned long long)st->lockstep_timeouts,
		(unsigned long long)st->overruns, (unsigned long long)st->skipped_ticks,
		(unsigned long long)atomic_load(&b->rec.dropped),
		(unsigned long long)b->pend_overflow, hil_histo_pct(&st->wake, 0.5) / 1e3,
		hil_histo_pct(&st->wake, 0.99) / 1e3, st->wake.max_ns / 1e3,
		hil_histo_pct(&st->compute, 0.99) / 1e3, hil_histo_pct(&st->response, 0.5) / 1e3);
	int bad = ferror(f);
	if (fclose(f) || bad)
		snprintf(err, n, "%s: %s", p, strerror(errno ? errno : EIO));
}

/* The latency histograms, 1 us buckets, as cyclictest -h writes them. */
static void write_histograms(const hil_stats *st, const char *dir)
{
	char p[600];
	snprintf(p, sizeof p, "%s/latency.csv", dir);
	FILE *f = fopen(p, "w");
	if (!f)
		return;
	fprintf(f, "us,wake,compute,response\n");
	for (int i = 0; i < HIL_LAT_BUCKETS; i++)
		if (st->wake.b[i] || st->compute.b[i] || st->response.b[i])
			fprintf(f, "%d,%u,%u,%u\n", i, st->wake.b[i], st->compute.b[i], st->response.b[i]);
	fprintf(f, "over,%llu,%llu,%llu\n", (unsigned long long)st->wake.over,
		(unsigned long long)st->compute.over, (unsigned long long)st->response.over);
	fclose(f);
}

int hil_run(hil_config *c, const hil_run_opts *o, hil_stats *st)
{
	static bridge b; /* large: not on the loop's stack */
	if (o->mode_set)
		c->mode = o->mode;
	int rc = setup(&b, c, o, st);
	if (rc)
		goto out;
	char warn[512] = "";
	if (c->mode == HIL_REALTIME)
		realtime_setup(&b, warn, sizeof warn);
	if (warn[0] && !o->quiet)
		fprintf(stderr, "hil run: warning: %s\n", warn);
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	g_stop = 0;
	static progress_ctx pc;
	pthread_t pth;
	int have_progress = 0;
	pc.b = &b;
	atomic_store(&pc.done, 0);
	atomic_store(&pc.stop, 0);
	if (o->progress)
		have_progress = pthread_create(&pth, NULL, progress_thread, &pc) == 0;
	clock_offset(&b);
	b.tick_rt_ns = now_ns(CLOCK_REALTIME);
	publish(&b, 0);
	run_loop(&b, &pc.done);
	/* frames still in the socket's backlog (the bus was full) are in can.log
	 * already: give them 200 ms to go out, and count those that did not */
	if (c->mode != HIL_REPLAY && b.sock.fd >= 0) {
		int64_t end = now_ns(CLOCK_MONOTONIC) + 200000000;
		while (can_sock_flush(&b.sock) > 0 && now_ns(CLOCK_MONOTONIC) < end) {
			struct timespec ts = {0, 1000000};
			nanosleep(&ts, NULL);
		}
		st->tx_unsent = b.sock.q_len;
	}
	if (have_progress) {
		atomic_store(&pc.stop, 1);
		pthread_join(pth, NULL);
	}
	/* frames still pending came after the last tick (in lockstep the
	 * controller's answer to the last PlantSync), and so did all that the
	 * socket holds now (a realtime board keeps sending while the bridge
	 * stops): in the recording, as after_end at the tick that did not run,
	 * and counted, not applied */
	st->rx_after_end = 0;
	for (int pass = 0; pass < 1000; pass++) {
		for (size_t i = 0; i < b.n_pend; i++) {
			rec_item it = {.kind = REC_RX, .tick = (int64_t)st->ticks, .code = REC_RX_AFTER_END,
				       .f = b.pend[i]};
			rec_push(&b.rec, &it);
		}
		st->rx_after_end += b.n_pend;
		b.n_pend = 0;
		if (c->mode == HIL_REPLAY || b.sock.fd < 0)
			break;
		uint64_t before = st->rx_frames;
		receive_some(&b, 1);
		if (st->rx_frames == before)
			break;
	}
	st->sock = b.sock.st;
	char rerr[700] = "", merr[700] = "";
	rec_close(&b.rec, rerr, sizeof rerr);
	write_manifest(&b, o->out_dir, rerr, merr, sizeof merr);
	write_histograms(st, o->out_dir);
	if (rerr[0] || merr[0]) {
		fprintf(stderr, "hil run: the recording is incomplete: %s\n", rerr[0] ? rerr : merr);
		rc = -EIO;
	}
	if (b.replay_err[0]) {
		fprintf(stderr, "hil run: replay stopped: %s\n", b.replay_err);
		rc = -EBADMSG;
	}
out:
	if (b.plant)
		b.ops->destroy(b.plant);
	b.plant = NULL;
	if (b.sock.fd > 0 && o->bus_fd <= 0)
		can_sock_close(&b.sock);
	if (b.replay_log)
		fclose(b.replay_log);
	if (b.replay_applied)
		fclose(b.replay_applied);
	b.replay_log = b.replay_applied = NULL;
	return rc;
}
