/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * ctrl_node.c - the controller process: options, catalog, schedule, binding,
 * and the two cycles.
 *
 * realtime: an own cycle on CLOCK_MONOTONIC (absolute clock_nanosleep); each
 *   wake-up drains the socket, runs the step, sends the commands with the
 *   latest Sync_Tick seen.  Plant frames older than the stale window -> SAFE.
 * lockstep: nothing happens until a PlantSync with tick N arrives; the
 *   feedback frames that came before it are tick N's, the step runs at
 *   t = N x Sync_Period, and the commands go out at once with Tick = N.
 */
#include "ctrl.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
	(void)sig;
	g_stop = 1;
}

static double ts_s(const struct timespec *ts)
{
	return (double)ts->tv_sec + 1e-9 * (double)ts->tv_nsec;
}


/* -------------------------------------------------------------- frames */

int ctrl_node_rx(ctrl_node *n, ctrl_msg *b)
{
	if (n->n_rx == CTRL_MAX_MSGS)
		return -E2BIG;
	n->rx[n->n_rx++] = b;
	return 0;
}

int ctrl_msg_due(const ctrl_msg *b, double t_s, double period_s)
{
	double cyc = b->m->cycle_ms * 1e-3;
	return t_s - b->last_tx_s >= cyc - 0.5 * period_s;
}

int ctrl_msg_frame(ctrl_msg *b, uint32_t tick, can_msg *f, unsigned *mod)
{
	int bad = -1;
	*mod = 16;
	if (b->alive_idx >= 0) {
		const can_sigdef *s = &b->m->sigs[b->alive_idx];
		if (s->max > 0)
			*mod = (unsigned)s->max + 1;
		b->phys[b->alive_idx] = b->alive % *mod;
	}
	if (b->tick_idx >= 0)
		b->phys[b->tick_idx] = tick;
	memset(f, 0, sizeof *f);
	return can_msg_encode(b->m, b->phys, CAN_RANGE_CLAMP, f, &bad);
}

void ctrl_msg_sent(ctrl_msg *b, unsigned mod, double t_s)
{
	b->alive = (b->alive + 1) % mod;
	b->last_tx_s = t_s;
}

static void tx_failed(ctrl_node *n)
{
	n->tx_err++;
	n->faults |= CTRL_FAULT_TX;
}

/* The frames a cycle staged, in one system call where the bus takes them. */
static void uncork(ctrl_node *n)
{
	int rc[CTRL_MAX_MSGS + 1];
	n->corked = 0;
	if (!n->n_out)
		return;
	can_sock_send_many(&n->sock, n->out, n->n_out, rc);
	for (size_t i = 0; i < n->n_out; i++) {
		if (rc[i] < 0)
			tx_failed(n);
		else
			ctrl_msg_sent(n->out_msg[i], n->out_mod[i], n->t_now_s);
	}
	n->n_out = 0;
}

static int staged(const ctrl_node *n, const ctrl_msg *b)
{
	for (size_t i = 0; i < n->n_out; i++)
		if (n->out_msg[i] == b)
			return 1;
	return 0;
}

int ctrl_node_send(ctrl_node *n, ctrl_msg *b, uint32_t tick)
{
	can_msg f;
	unsigned mod;
	if (n->corked && (staged(n, b) || n->n_out == sizeof n->out / sizeof n->out[0])) {
		/* a message twice in a cycle: the first goes out now, so that the
		 * alive counter of the second has advanced */
		uncork(n);
		n->corked = 1;
	}
	int rc = ctrl_msg_frame(b, tick, &f, &mod);
	if (rc >= 0 && n->corked) { /* staged: sent at the cycle's end */
		n->out[n->n_out] = f;
		n->out_msg[n->n_out] = b;
		n->out_mod[n->n_out++] = mod;
		return 0;
	}
	if (rc >= 0)
		rc = can_sock_send(&n->sock, &f);
	if (rc < 0) {
		tx_failed(n);
		return rc;
	}
	ctrl_msg_sent(b, mod, n->t_now_s);
	return 0;
}

/* Decode f into the bound message it belongs to.  Returns 2 for PlantSync,
 * 1 for another bound plant frame, 0 for anything else. */
static int dispatch(ctrl_node *n, const can_msg *f, double now)
{
	double phys[CTRL_MAX_SIGS];
	uint8_t active[CTRL_MAX_SIGS];
	if (f->flags & (CAN_MSG_ERR | CAN_MSG_RTR))
		return 0;
	const can_msgdef *m = can_dbc_find_id(n->dbc, f->id, !!(f->flags & CAN_MSG_EFF));
	if (!m)
		return 0;
	ctrl_msg *b = NULL;
	if (m == n->sync.m)
		b = &n->sync;
	for (size_t i = 0; !b && i < n->n_rx; i++)
		if (n->rx[i]->m == m)
			b = n->rx[i];
	if (!b || can_msg_decode(m, f, phys, active) < 0)
		return 0;
	/* a frame whose alive counter repeats the last one's is not fresh (a
	 * frozen sender repeats its last frame): it does not refresh the
	 * message, which is lost when that lasts (feedback_lost) */
	int ai = b->alive_idx;
	int same = ai >= 0 && (size_t)ai < m->n_sigs && active[ai] && b->n_rx && phys[ai] == b->phys[ai];
	b->alive_same = same ? b->alive_same + 1 : 0;
	for (size_t i = 0; i < m->n_sigs; i++)
		if (active[i])
			b->phys[i] = phys[i];
	b->n_rx++;
	if (!same)
		b->rx_s = now;
	n->last_plant_s = now;
	return b == &n->sync ? 2 : 1;
}

/* ------------------------------------------------------------- options */

typedef struct args {
	ctrl_opts o;
	const char *gains[CTRL_MAX_KEYS * 2];
	size_t n_gains;
	int check;
	int bus_fd;   /* > 0: --bus-fd */
} args;

static void usage(const ctrl_robot *r, FILE *f)
{
	fprintf(f,
		"usage: %s --iface IF --dbc FILE.dbc --schedule FILE [OPTION...]\n"
		"\n%s\n\n"
		"It is one controller board on a CAN bus: it reads the plant's feedback\n"
		"frames and sends commands, every frame looked up by name in the DBC file.\n"
		"\n"
		"  --iface IF          CAN interface (vcan0, can0)\n"
		"  --bus-fd N          instead of an interface: inherited descriptor N, a\n"
		"                      datagram socket carrying CAN frames (hil test opens one\n"
		"                      with the bridge on hosts without CAN)\n"
		"  --dbc FILE          the robot's catalog (configs/*.dbc)\n"
		"  --schedule FILE     setpoint schedule (format: controllers/README.md)\n"
		"  --mode M            realtime (default): own cycle every --period-ms,\n"
		"                      commands echo the latest Sync_Tick;\n"
		"                      lockstep: answer each PlantSync tick N with Tick=N\n"
		"                      at once; simulated time is N x the tick duration\n"
		"                      (Sync_Period / ticks between syncs), not the wall clock\n"
		"  --period-ms P       realtime cycle [ms] (default 5; lockstep uses\n"
		"                      Sync_Period and falls back on this when it is 0)\n"
		"  --duration S        stop after S seconds (lockstep: simulated) (default: run\n"
		"                      until SIGINT/SIGTERM)\n"
		"  --tick-us US        lockstep: duration of one plant tick (default: Sync_Period\n"
		"                      over the tick spacing of consecutive syncs)\n"
		"  --spin-us US        lockstep: poll for the next PlantSync without sleeping\n"
		"                      for up to US first (0 to 100000; default 0: sleep at\n"
		"                      once); saves the wake-up when the board has a CPU of\n"
		"                      its own, keeps that CPU busy meanwhile, and delays\n"
		"                      each round trip where the two share one CPU\n"
		"  --log FILE          CSV, one row per cycle (references, measurements, outputs)\n"
		"  --cpr N             encoder counts per revolution (default %g)\n"
		"  --gain KEY=VALUE    override a gain (repeatable; also settable by a\n"
		"                      'gains' line at the head of the schedule)\n"
		"  --stale-ms MS       plant frames older than this -> SAFE (default 100); a\n"
		"                      feedback message seen before and then missing for this\n"
		"                      and three of its DBC cycles -> SAFE, in either mode\n"
		"                      (lockstep: simulated time), heartbeat fault bit 4\n"
		"  --stall-v V         a motor commanded |V| >= this that turns slower than\n"
		"                      --stall-radps (default 0.3) for --stall-ms (default 250)\n"
		"                      of the plant's time (realtime: by its PlantSync ticks,\n"
		"                      so a plant fallen behind the board's clock is no stall)\n"
		"                      -> SAFE, latched, heartbeat fault bit 5 (default 3 V; 0 off)\n"
		"  --i-trip A          a motor's current above this for --i-trip-ms (default\n"
		"                      100) -> SAFE, latched, bit 6 (default %g A; 0 off)\n"
		"  --servo-err-deg D   a servo's feedback (ServoFb_*) standing still more than\n"
		"                      this off its command for --servo-ms (default 500) ->\n"
		"                      SAFE, latched, bit 7 (default 5; 0 off)\n"
		"  --check             load catalog and schedule, bind, print the schedule, exit\n"
		"  -v, --verbose       a progress line per second on stderr\n"
		"  -h, --help          this text\n"
		"\n%s\n"
		"Gains (defaults):\n",
		r->prog, r->what, r->cpr_default, r->i_trip_default, r->help);
	for (size_t i = 0; i < r->n_gkeys; i++)
		fprintf(f, "  %-14s %-10g %-10s %s\n", r->gkeys[i].name, r->gkeys[i].def,
			r->gkeys[i].unit, r->gkeys[i].help);
	fprintf(f, "\nSchedule keys:\n");
	for (size_t i = 0; i < r->n_keys; i++)
		fprintf(f, "  %-8s %-8s %s\n", r->keys[i].name, r->keys[i].unit, r->keys[i].help);
	fprintf(f, "\nExit status: 0 done, 1 runtime failure, 2 bad input (file:line:col named).\n");
}

static int bad_opt(const ctrl_robot *r, const char *opt, const char *val, const char *want)
{
	fprintf(stderr, "%s: %s: expected %s, got '%s' (see --help)\n", r->prog, opt, want, val);
	return 2;
}

static int num_opt(const ctrl_robot *r, const char *opt, const char *val, double lo, double hi,
		   double *out, const char *want)
{
	char *end;
	errno = 0;
	double v = strtod(val, &end);
	if (end == val || *end || errno || !isfinite(v) || v < lo || v > hi)
		return bad_opt(r, opt, val, want);
	*out = v;
	return 0;
}

static int parse_args(int argc, char **argv, const ctrl_robot *r, args *a)
{
	static const struct option lo[] = {
		{"iface", required_argument, 0, 'i'},   {"dbc", required_argument, 0, 'd'},
		{"schedule", required_argument, 0, 's'}, {"mode", required_argument, 0, 'm'},
		{"period-ms", required_argument, 0, 'p'}, {"duration", required_argument, 0, 'D'},
		{"log", required_argument, 0, 'l'},     {"cpr", required_argument, 0, 'c'},
		{"gain", required_argument, 0, 'g'},    {"stale-ms", required_argument, 0, 'S'},
		{"check", no_argument, 0, 'C'},         {"verbose", no_argument, 0, 'v'},
		{"tick-us", required_argument, 0, 'T'}, {"bus-fd", required_argument, 0, 'B'},
		{"stall-v", required_argument, 0, 1},   {"stall-radps", required_argument, 0, 2},
		{"stall-ms", required_argument, 0, 3},  {"i-trip", required_argument, 0, 4},
		{"i-trip-ms", required_argument, 0, 5}, {"servo-err-deg", required_argument, 0, 6},
		{"servo-ms", required_argument, 0, 7},  {"spin-us", required_argument, 0, 8},
		{"help", no_argument, 0, 'h'},          {0, 0, 0, 0},
	};
	double v;
	int c, rc;
	memset(a, 0, sizeof *a);
	a->o.mode = CTRL_REALTIME;
	a->o.period_s = 5e-3;
	a->o.cpr = r->cpr_default;
	a->o.stale_s = 0.1;
	a->o.checks = (ctrl_checks){.stall_v = 3, .stall_radps = 0.3, .stall_s = 0.25,
				    .i_trip_a = r->i_trip_default, .i_trip_s = 0.1,
				    .servo_err_rad = 5 * CTRL_DEG, .servo_s = 0.5};
	opterr = 0;
	while ((c = getopt_long(argc, argv, ":vh", lo, NULL)) != -1) {
		switch (c) {
		case 'i': a->o.iface = optarg; break;
		case 'B':
			if ((rc = num_opt(r, "--bus-fd", optarg, 3, 1023, &v, "a descriptor number 3..1023")))
				return rc;
			a->bus_fd = (int)v;
			a->o.iface = "pair";
			break;
		case 'd': a->o.dbc_path = optarg; break;
		case 's': a->o.sched_path = optarg; break;
		case 'l': a->o.log_path = optarg; break;
		case 'C': a->check = 1; break;
		case 'v': a->o.verbose = 1; break;
		case 'h': usage(r, stdout); return 1;
		case 'm':
			if (strcmp(optarg, "realtime") == 0)
				a->o.mode = CTRL_REALTIME;
			else if (strcmp(optarg, "lockstep") == 0)
				a->o.mode = CTRL_LOCKSTEP;
			else
				return bad_opt(r, "--mode", optarg, "realtime or lockstep");
			break;
		case 'p':
			if ((rc = num_opt(r, "--period-ms", optarg, 0.1, 1000, &v, "a period in [0.1, 1000] ms")))
				return rc;
			a->o.period_s = v * 1e-3;
			break;
		case 'D':
			if ((rc = num_opt(r, "--duration", optarg, 0, 1e7, &v, "seconds >= 0")))
				return rc;
			a->o.duration_s = v;
			break;
		case 'c':
			if ((rc = num_opt(r, "--cpr", optarg, 1, 1e9, &v, "counts per revolution >= 1")))
				return rc;
			a->o.cpr = v;
			break;
		case 'T':
			if ((rc = num_opt(r, "--tick-us", optarg, 1, 1e7, &v, "microseconds >= 1")))
				return rc;
			a->o.tick_s = v * 1e-6;
			break;
		case 'S':
			if ((rc = num_opt(r, "--stale-ms", optarg, 1, 1e6, &v, "milliseconds >= 1")))
				return rc;
			a->o.stale_s = v * 1e-3;
			break;
		case 8:
			if ((rc = num_opt(r, "--spin-us", optarg, 0, 1e5, &v, "microseconds from 0 to 100000")))
				return rc;
			a->o.spin_ns = lround(v * 1e3);
			break;
		case 1: case 2: case 3: case 4: case 5: case 6: case 7: {
			static const char *const nm[] = {"", "--stall-v", "--stall-radps", "--stall-ms", "--i-trip",
							 "--i-trip-ms", "--servo-err-deg", "--servo-ms"};
			double hi = c == 1 ? 100 : c == 2 ? 1e3 : c == 4 ? 1e3 : c == 6 ? 180 : 1e6;
			if ((rc = num_opt(r, nm[c], optarg, 0, hi, &v, "a number >= 0")))
				return rc;
			ctrl_checks *k = &a->o.checks;
			if (c == 1) k->stall_v = v;
			else if (c == 2) k->stall_radps = v;
			else if (c == 3) k->stall_s = v * 1e-3;
			else if (c == 4) k->i_trip_a = v;
			else if (c == 5) k->i_trip_s = v * 1e-3;
			else if (c == 6) k->servo_err_rad = v * CTRL_DEG;
			else k->servo_s = v * 1e-3;
			break;
		}
		case 'g':
			if (a->n_gains == sizeof a->gains / sizeof a->gains[0])
				return bad_opt(r, "--gain", optarg, "fewer --gain options");
			a->gains[a->n_gains++] = optarg;
			break;
		case ':':
			fprintf(stderr, "%s: %s needs a value (see --help)\n", r->prog, argv[optind - 1]);
			return 2;
		default:
			fprintf(stderr, "%s: unknown option '%s' (see --help)\n", r->prog, argv[optind - 1]);
			return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", r->prog, argv[optind]);
		return 2;
	}
	const char *miss = !a->o.dbc_path ? "--dbc" : !a->o.sched_path ? "--schedule"
			 : (!a->o.iface && !a->check) ? "--iface" : NULL;
	if (miss) {
		fprintf(stderr, "%s: %s is required (see --help)\n", r->prog, miss);
		return 2;
	}
	return 0;
}

/* Final gains: defaults < schedule 'gains' line < --gain. */
static int resolve_gains(const ctrl_robot *r, const args *a, const ctrl_sched *s, double *g)
{
	char err[256];
	for (size_t i = 0; i < r->n_gkeys; i++)
		g[i] = s->gains[i];
	for (size_t i = 0; i < a->n_gains; i++) {
		size_t ki;
		double v;
		if (ctrl_key_parse(r->gkeys, r->n_gkeys, a->gains[i], &ki, &v, err, sizeof err)) {
			fprintf(stderr, "%s: --gain: %s\n", r->prog, err);
			return 2;
		}
		g[ki] = v;
	}
	return 0;
}

static void print_schedule(const ctrl_robot *r, const ctrl_sched *s, const double *g)
{
	printf("gains:");
	for (size_t i = 0; i < r->n_gkeys; i++)
		printf(" %s=%g", r->gkeys[i].name, g[i]);
	printf("\n");
	for (size_t l = 0; l < s->n; l++) {
		printf("%g", s->lines[l].t_s);
		for (size_t i = 0; i < r->n_keys; i++) {
			const ctrl_key *k = &r->keys[i];
			double v = s->lines[l].v[i];
			if (k->names)
				printf(" %s=%s", k->name, k->names[(int)v]);
			else if (isnan(v))
				printf(" %s=off", k->name);
			else
				printf(" %s=%g", k->name, v);
		}
		printf("\n");
	}
}

/* ------------------------------------------------------------- binding */

static int bind_node(ctrl_node *n, char *err, size_t errn)
{
	static const char *const sync_f[] = {"Tick", "Period"};
	static const char *const hb_f[] = {"State", "Faults", "Uptime"};
	static const char *const st_names[CTRL_ST_N] = {"INIT", "RUN", "SAFE"};
	int rc = ctrl_msg_bind(&n->sync, n->dbc, "PlantSync", "Sync_", sync_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_msg_bind(&n->hb, n->dbc, "CtrlHeartbeat", "Ctrl_", hb_f, 3, err, errn);
	for (int i = 0; rc == 0 && i < CTRL_ST_N; i++)
		rc = ctrl_msg_enum(&n->hb, 0, st_names[i], &n->hb_state[i], err, errn);
	return rc;
}

/* --------------------------------------------------------------- cycle */

typedef struct loop {
	ctrl_node *n;
	ctrl_robot *r;
	ctrl_sched *s;
	FILE *log;
	size_t hint;
	double t_first_s;     /* schedule time of the first cycle */
	double elapsed_s;     /* sum of the cycles' dt: uptime, --duration */
	double t_prev_s;
	int have_prev;
	uint64_t cycles;
	ctrl_state last_state;
	double next_progress_s;
	double plant_prev_s;  /* the plant's time at the previous cycle (realtime), or -1 */
} loop;

static const char *state_name(ctrl_state s)
{
	return s == CTRL_ST_RUN ? "RUN" : s == CTRL_ST_SAFE ? "SAFE" : "INIT";
}

static void heartbeat(loop *L, const ctrl_cycle *c)
{
	ctrl_node *n = L->n;
	if (!ctrl_msg_due(&n->hb, n->t_now_s, n->o.period_s))
		return;
	unsigned faults = n->faults;
	if (c->state == CTRL_ST_SAFE && !(faults & (CTRL_FAULT_FB_LOST | CTRL_FAULT_LATCHED)))
		faults |= CTRL_FAULT_STALE;
	ctrl_msg_set(&n->hb, 0, n->hb_state[c->state]);
	ctrl_msg_set(&n->hb, 1, faults);
	ctrl_msg_set(&n->hb, 2, fmin(4294967.295, L->elapsed_s));
	ctrl_node_send(n, &n->hb, c->tick);
	n->faults &= ~CTRL_FAULT_TX;
}

/* Is a feedback message that came before now missing?  Older than three of
 * its DBC cycles and the stale window (board time: in lockstep the
 * simulated time the syncs give). */
static int feedback_lost(ctrl_node *n, double t)
{
	for (size_t i = 0; i < n->n_rx; i++) {
		const ctrl_msg *b = n->rx[i];
		if (!b->n_rx || b->m->cycle_ms <= 0)
			continue;
		if (t - b->rx_s > fmax(3e-3 * b->m->cycle_ms, n->o.stale_s)) {
			if (b->alive_same)
				n->faults |= CTRL_FAULT_ALIVE;
			return 1;
		}
	}
	n->faults &= ~CTRL_FAULT_ALIVE;
	return 0;
}

/* One control cycle at schedule time t, dt_s after the previous (< 0: from t). */
static void run_cycle(loop *L, double t, double dt_s, uint32_t tick, ctrl_state st)
{
	ctrl_node *n = L->n;
	if (!L->have_prev)   /* what came before the first cycle came at its time (lockstep: the
				board's clock starts at the first sync's tick, not at 0) */
		for (size_t i = 0; i < n->n_rx; i++)
			if (n->rx[i]->n_rx)
				n->rx[i]->rx_s = t;
	if (st == CTRL_ST_RUN && (n->faults & CTRL_FAULT_LATCHED)) {
		st = CTRL_ST_SAFE;   /* an actuator fault: until the board is restarted */
	} else if (st == CTRL_ST_RUN && feedback_lost(n, t)) {
		st = CTRL_ST_SAFE;
		n->faults |= CTRL_FAULT_FB_LOST;
	} else if (st == CTRL_ST_RUN) {
		n->faults &= ~CTRL_FAULT_FB_LOST;
	}
	ctrl_cycle c = {.t_s = t, .tick = tick, .state = st};
	if (!L->have_prev) {
		L->t_first_s = t;
		L->next_progress_s = t + 1;
	}
	c.dt_s = !L->have_prev ? 0 : dt_s >= 0 ? dt_s : fmax(0, t - L->t_prev_s);
	/* lockstep: the cycle's time is the plant's; realtime: the plant's by its syncs */
	double pt = dt_s >= 0 ? -1 : n->plant_s;
	c.plant_dt_s = !(pt >= 0) ? c.dt_s : L->plant_prev_s >= 0 ? fmax(0, pt - L->plant_prev_s) : 0;
	L->plant_prev_s = pt;
	L->elapsed_s += c.dt_s;
	L->have_prev = 1;
	L->t_prev_s = t;
	c.sp = ctrl_sched_at(L->s, t, &L->hint);
	c.sp_t0_s = c.sp ? c.sp->t_s : 0;
	n->t_now_s = t;
	if (st != L->last_state && L->cycles)
		fprintf(stderr, "%s: t=%.3f s: %s -> %s\n", L->r->prog, t, state_name(L->last_state),
			state_name(st));
	L->last_state = st;
	n->corked = 1;
	heartbeat(L, &c);
	L->r->step(L->r->ctx, n, &c);
	uncork(n);
	if (L->log && L->r->log_row) {
		fprintf(L->log, "%.6f,%u,%s", t, tick, state_name(st));
		L->r->log_row(L->r->ctx, L->log, &c);
	}
	L->cycles++;
	if (n->o.verbose && t >= L->next_progress_s) {
		fprintf(stderr, "%s: t=%.1f s tick %u %s, %llu cycles, tx %llu (errors %llu), rx %llu\n",
			L->r->prog, t, tick, state_name(st), (unsigned long long)L->cycles,
			(unsigned long long)n->sock.st.tx_frames, (unsigned long long)n->tx_err,
			(unsigned long long)n->sock.st.rx_frames);
		L->next_progress_s += 1;
	}
}

static int drain(ctrl_node *n, double now, int *got_sync)
{
	can_msg f;
	int rc;
	while ((rc = can_sock_recv(&n->sock, &f)) == 1) {
		if (dispatch(n, &f, now) != 2)
			continue;
		*got_sync = 1;
		/* the plant's clock: its tick, times Sync_Period over the ticks
		 * between syncs (the smallest spacing seen; a lost sync doubles one) */
		uint32_t tick = (uint32_t)ctrl_msg_get(&n->sync, 0);
		double per = ctrl_msg_get(&n->sync, 1) * 1e-6;
		uint64_t d = n->sync_have && tick > n->sync_prev ? tick - n->sync_prev : 0;
		if (d && (!n->sync_spacing || d < n->sync_spacing))
			n->sync_spacing = d;
		n->sync_prev = tick, n->sync_have = 1;
		double tick_s = n->o.tick_s > 0 ? n->o.tick_s : per / (double)(n->sync_spacing ? n->sync_spacing : 1);
		if (tick_s > 0)
			n->plant_s = (double)tick * tick_s;
	}
	return rc;
}

static int realtime(loop *L)
{
	ctrl_node *n = L->n;
	struct timespec next;
	uint64_t overruns = 0;
	clock_gettime(CLOCK_MONOTONIC, &next);
	double t0 = ts_s(&next);
	long per_ns = lround(n->o.period_s * 1e9);
	while (!g_stop) {
		next.tv_nsec += per_ns;
		while (next.tv_nsec >= 1000000000L)
			next.tv_nsec -= 1000000000L, next.tv_sec++;
		int rc;
		while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL)) == EINTR &&
		       !g_stop)
			;
		if (g_stop)
			break;
		struct timespec woke;
		clock_gettime(CLOCK_MONOTONIC, &woke);
		double now = ts_s(&woke) - t0;
		/* woken more than a period late (an overrun, or the CPU was
		 * elsewhere): skip the missed cycles, don't burst */
		if (now > ts_s(&next) - t0 + n->o.period_s) {
			next = woke;
			overruns++;
		}
		int got_sync = 0;
		rc = drain(n, now, &got_sync);
		if (rc < 0 && rc != -ENETDOWN) {
			fprintf(stderr, "%s: receive on %s: %s\n", L->r->prog, n->o.iface, strerror(-rc));
			return 1;
		}
		if (rc == -ENETDOWN)
			can_sock_check_link(&n->sock);
		ctrl_state st = isinf(n->last_plant_s) ? CTRL_ST_INIT
				: now - n->last_plant_s > n->o.stale_s ? CTRL_ST_SAFE : CTRL_ST_RUN;
		double t = ts_s(&next) - t0;   /* the cycle's own time, not the wake-up's */
		run_cycle(L, t, -1, (uint32_t)ctrl_msg_get(&n->sync, 0), st);
		if (n->o.duration_s > 0 && t >= n->o.duration_s)
			break;
	}
	if (overruns)
		fprintf(stderr, "%s: %llu overruns (cycles skipped)\n", L->r->prog,
			(unsigned long long)overruns);
	/* a board going down leaves its motors coasting */
	run_cycle(L, L->t_prev_s + n->o.period_s, -1, (uint32_t)ctrl_msg_get(&n->sync, 0), CTRL_ST_SAFE);
	return 0;
}

static int lockstep(loop *L)
{
	ctrl_node *n = L->n;
	uint64_t prev_tick = 0, spacing = 0;
	int have_tick = 0;
	if (n->o.spin_ns > 0)   /* said once: what a run with it was given */
		fprintf(stderr, "%s: lockstep: polling %ld us for each sync before sleeping\n", L->r->prog,
			n->o.spin_ns / 1000);
	while (!g_stop) {
		int rc = can_sock_wait_spin(&n->sock, 200, n->o.spin_ns);
		if (rc < 0 && rc != -EINTR) {
			fprintf(stderr, "%s: poll on %s: %s\n", L->r->prog, n->o.iface, strerror(-rc));
			return 1;
		}
		can_msg f;
		while ((rc = can_sock_recv(&n->sock, &f)) == 1) {
			if (dispatch(n, &f, n->t_now_s) != 2)
				continue;
			uint32_t tick = (uint32_t)ctrl_msg_get(&n->sync, 0);
			double per = ctrl_msg_get(&n->sync, 1) * 1e-6;
			if (per <= 0)
				per = n->o.period_s;
			if (have_tick && tick < prev_tick)
				fprintf(stderr, "%s: tick went back %llu -> %u: plant restarted?\n",
					L->r->prog, (unsigned long long)prev_tick, tick);
			/* ticks per sync: the smallest spacing seen (a lost sync doubles one);
			 * until a second sync shows it, one tick per sync */
			uint64_t d = have_tick && tick > prev_tick ? tick - prev_tick : 0;
			if (d && (!spacing || d < spacing))
				spacing = d;
			prev_tick = tick, have_tick = 1;
			n->o.period_s = per;
			double tick_s = n->o.tick_s > 0 ? n->o.tick_s : per / (spacing ? spacing : 1);
			run_cycle(L, (double)tick * tick_s, (double)d * tick_s, tick, CTRL_ST_RUN);
			if (n->o.duration_s > 0 && L->elapsed_s >= n->o.duration_s - 1e-9)
				return 0;
		}
		if (rc == -ENETDOWN)
			can_sock_check_link(&n->sock);
		else if (rc < 0) {
			fprintf(stderr, "%s: receive on %s: %s\n", L->r->prog, n->o.iface, strerror(-rc));
			return 1;
		}
	}
	return 0;
}

/* ---------------------------------------------------------------- main */

static int setup(ctrl_robot *r, args *a, ctrl_node *n, ctrl_sched *s, double *g)
{
	can_diag d;
	char err[256];
	memset(&d, 0, sizeof d);
	int rc = can_dbc_load(a->o.dbc_path, &n->dbc, &d);
	if (rc) {
		fprintf(stderr, "%s: ", r->prog);
		can_diag_print(&d, stderr);
		return 2;
	}
	ctrl_sched_init(s, r->keys, r->n_keys, r->gkeys, r->n_gkeys);
	memset(&d, 0, sizeof d);
	if ((rc = ctrl_sched_load(s, a->o.sched_path, &d))) {
		if (d.line == 0)
			fprintf(stderr, "%s: %s: %s\n", r->prog, d.file, d.msg);
		else {
			fprintf(stderr, "%s: ", r->prog);
			can_diag_print(&d, stderr);
		}
		return 2;
	}
	if ((rc = resolve_gains(r, a, s, g)))
		return rc;
	if (bind_node(n, err, sizeof err) || r->bind(r->ctx, n, g, err, sizeof err)) {
		fprintf(stderr, "%s: %s: %s\n", r->prog, a->o.dbc_path, err);
		return 2;
	}
	return 0;
}

int ctrl_main(int argc, char **argv, ctrl_robot *r)
{
	static ctrl_node n;   /* large (the socket's backlog): not on the stack */
	ctrl_sched s;
	args a;
	loop L;
	double g[CTRL_MAX_KEYS];
	int rc = parse_args(argc, argv, r, &a);
	if (rc)
		return rc == 1 ? 0 : rc;
	memset(&n, 0, sizeof n);
	memset(&s, 0, sizeof s);
	L = (loop){.n = &n, .r = r, .s = &s, .last_state = CTRL_ST_INIT, .plant_prev_s = -1};
	n.o = a.o;
	n.last_plant_s = -INFINITY;
	n.plant_s = -1;
	if ((rc = setup(r, &a, &n, &s, g)))
		goto out;
	if (a.check) {
		print_schedule(r, &s, g);
		goto out;
	}
	if (a.o.log_path) {
		if (!(L.log = fopen(a.o.log_path, "w"))) {
			fprintf(stderr, "%s: %s: %s\n", r->prog, a.o.log_path, strerror(errno));
			rc = 1;
			goto out;
		}
		fprintf(L.log, "t_s,tick,state");
		if (r->log_header)
			r->log_header(r->ctx, L.log);
	}
	can_sock_opts so;
	can_sock_opts_default(&so);
	so.tx_policy = CAN_TX_QUEUE;
	if (a.bus_fd > 0) {   /* a socket pair's end: frames as the bridge's own bus_fd carries them */
		memset(&n.sock, 0, sizeof n.sock);
		n.sock.fd = a.bus_fd;
		n.sock.link_up = 1;
		snprintf(n.sock.ifname, sizeof n.sock.ifname, "pair");
		n.sock.opts = so;
		int fl = fcntl(a.bus_fd, F_GETFL);
		if (fl < 0 || fcntl(a.bus_fd, F_SETFL, fl | O_NONBLOCK) < 0) {
			fprintf(stderr, "%s: --bus-fd %d: %s\n", r->prog, a.bus_fd, strerror(errno));
			rc = 1;
			goto close_log;
		}
	} else if ((rc = can_sock_open(&n.sock, a.o.iface, &so)) < 0) {
		fprintf(stderr, "%s: can_sock_open %s: %s\n", r->prog, a.o.iface, strerror(-rc));
		rc = 1;
		goto close_log;
	}
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	fprintf(stderr, "%s: %s, %s, schedule %s (%zu lines), cpr %g\n", r->prog, a.o.iface,
		a.o.mode == CTRL_LOCKSTEP ? "lockstep" : "realtime", a.o.sched_path, s.n, a.o.cpr);
	rc = a.o.mode == CTRL_LOCKSTEP ? lockstep(&L) : realtime(&L);
	fprintf(stderr, "%s: %llu cycles, tx %llu frames (%llu errors), rx %llu frames\n", r->prog,
		(unsigned long long)L.cycles, (unsigned long long)n.sock.st.tx_frames,
		(unsigned long long)n.tx_err, (unsigned long long)n.sock.st.rx_frames);
	can_sock_close(&n.sock);
close_log:
	if (L.log && fclose(L.log)) {
		fprintf(stderr, "%s: %s: %s\n", r->prog, a.o.log_path, strerror(errno));
		rc = 1;
	}
out:
	ctrl_sched_free(&s);
	can_dbc_free(n.dbc);
	return rc;
}
