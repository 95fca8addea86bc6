/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * closed_loop.c - the reference controller law in-process, over decoded
 * frames (closed_loop.h).
 */
#include "closed_loop.h"

#include "ctrl.h"
#include "hil_cmd.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct hil_cl {
	const hil_config *c;
	double dt_s;
	int64_t tick;
	const double *y;           /* this tick's plant outputs */
	double *u;                 /* where commands land */
	double vals[CAN_MAX_SIGS];
	uint8_t tx_alive[HIL_MAX_MSGS], sync_alive;
	FILE *can;
	uint64_t frames;
	uint64_t clamped, not_encoded; /* feedback signals at a range limit; frames with a NaN */
	double t_now_s;            /* controller time */
	/* the controller */
	int fish, owns_sched;
	ctrl_key gkeys[CTRL_MAX_KEYS];
	ctrl_sched sched;
	size_t hint;
	int have_prev;
	double t_prev_s, elapsed_s;
	ctrl_msg hb;
	double hb_run;
	mlaw_board manta;
	flaw_board fish_b;
};

/* ------------------------------------------------------------ the bus */

static void put_frame(hil_cl *s, can_msg *f)
{
	char line[256];
	f->t_ns = s->tick * (int64_t)llround(s->dt_s * 1e9);
	s->frames++;
	if (s->can && can_log_format(f, s->c->iface, line, sizeof line) > 0)
		fprintf(s->can, "%s\n", line);
}

/* A feedback frame reaches the controller: decode it where it listens
 * (the encoders, and the manta's depth). */
static void to_controller(hil_cl *s, const can_msg *f)
{
	uint8_t act[CTRL_MAX_SIGS];
	ctrl_msg *rx[MLAW_N_MOTORS + 1];
	size_t n = 0;
	if (s->fish) {
		rx[n++] = &s->fish_b.enc;
	} else {
		for (int j = 0; j < MLAW_N_MOTORS; j++)
			rx[n++] = &s->manta.enc[j];
		rx[n++] = &s->manta.depth;
	}
	for (size_t i = 0; i < n; i++) {
		ctrl_msg *b = rx[i];
		if (!b->m || b->m->id != f->id || b->m->n_sigs > CTRL_MAX_SIGS)
			continue;
		if (can_msg_decode(b->m, f, b->phys, act) >= 0) {
			b->n_rx++;
			b->rx_s = s->t_now_s;
		}
	}
}

/* A command frame reaches the bridge side: decode and bind to the inputs. */
static void to_plant(hil_cl *s, const can_msg *f)
{
	uint8_t act[CAN_MAX_SIGS];
	for (size_t i = 0; i < s->c->n_rx; i++) {
		const hil_rx_msg *r = &s->c->rx[i];
		if (r->msg->id != f->id || r->msg->n_sigs > CAN_MAX_SIGS)
			continue;
		if (can_msg_decode(r->msg, f, s->vals, act) < 0)
			return;
		for (size_t k = 0; k < r->n; k++)
			if (act[r->b[k].sig] && isfinite(s->vals[r->b[k].sig]))
				s->u[r->b[k].port] = s->vals[r->b[k].sig] * r->b[k].scale + r->b[k].offset;
	}
}

/* ctrl_node_send's part in this process: alive, tick, encode, the bus. */
static int ctrl_send(hil_cl *s, ctrl_msg *b, uint32_t tick)
{
	can_msg f;
	unsigned mod;
	if (ctrl_msg_frame(b, tick, &f, &mod) < 0)
		return -ERANGE;
	put_frame(s, &f);
	to_plant(s, &f);
	ctrl_msg_sent(b, mod, s->t_now_s);
	return 0;
}

/* The feedback frames due at the current tick. */
static void plant_frames(hil_cl *s)
{
	const hil_config *c = s->c;
	for (size_t i = 0; i < c->n_tx; i++) {
		const hil_tx_msg *t = &c->tx[i];
		if (t->msg->n_sigs > 256 || s->tick % t->period_ticks != t->phase_ticks)
			continue;
		/* the plant's outputs, and the bridge's own figures at 0: a
		 * simulation rejects nothing and misses no deadline */
		double y[HIL_MAX_PORTS + HIL_BP_N] = {0};
		memcpy(y, s->y, c->ops->n_out * sizeof *y);
		hil_tx_values(t, y, &s->tx_alive[i], s->vals);
		can_msg f;
		memset(&f, 0, sizeof f);
		int nc = can_msg_encode(t->msg, s->vals, CAN_RANGE_CLAMP, &f, NULL);
		if (nc < 0) {
			s->not_encoded++;
			continue;
		}
		s->clamped += (uint64_t)nc;
		put_frame(s, &f);
		to_controller(s, &f);
	}
}

static void sync_frame(hil_cl *s)
{
	const hil_config *c = s->c;
	const can_msgdef *m = c->sync_msg;
	if (!m || m->n_sigs > 256)
		return;
	for (size_t k = 0; k < m->n_sigs; k++)
		s->vals[k] = 0;
	s->vals[c->sync_tick_sig] = (double)(s->tick & 0xffffffff);
	if (c->sync_period_sig >= 0)
		s->vals[c->sync_period_sig] = 1e6 / c->rate_hz * c->sync_period_ticks;
	if (c->sync_alive_sig >= 0)
		s->vals[c->sync_alive_sig] = s->sync_alive++ & 15;
	can_msg f;
	memset(&f, 0, sizeof f);
	if (can_msg_encode(m, s->vals, CAN_RANGE_CLAMP, &f, NULL) >= 0)
		put_frame(s, &f);
}

/* ------------------------------------------------------ the controllers */

static int send(void *arg, ctrl_msg *b, uint32_t tick)
{
	return ctrl_send(arg, b, tick);
}

/* One controller cycle on PlantSync(tick), as ctrl_node's lockstep. */
static void ctl_cycle(hil_cl *k)
{
	double t = (double)k->tick * k->dt_s;
	ctrl_cycle cy = {.t_s = t, .tick = (uint32_t)k->tick, .state = CTRL_ST_RUN};
	cy.dt_s = k->have_prev ? t - k->t_prev_s : 0;
	k->elapsed_s += cy.dt_s;
	k->have_prev = 1, k->t_prev_s = t;
	cy.sp = ctrl_sched_at(&k->sched, t, &k->hint);
	cy.sp_t0_s = cy.sp ? cy.sp->t_s : 0;
	k->t_now_s = t;
	if (k->hb.m && ctrl_msg_due(&k->hb, t, 5e-3)) {
		ctrl_msg_set(&k->hb, 0, k->hb_run);
		ctrl_msg_set(&k->hb, 1, 0);
		ctrl_msg_set(&k->hb, 2, fmin(4294967.295, k->elapsed_s));
		ctrl_send(k, &k->hb, cy.tick);
	}
	if (k->fish)
		flaw_board_step(&k->fish_b, cy.sp, cy.sp_t0_s, cy.t_s, 1, cy.dt_s, cy.tick, send, k);
	else
		mlaw_board_step(&k->manta, cy.sp, 1, cy.dt_s, k->t_now_s, 5e-3, cy.tick, send, k);
}

/* ------------------------------------------------------------ the API */

int hil_cl_open(hil_cl **out, const hil_config *c, const char *sched, char *err, size_t errn)
{
	static const char *const hb_f[] = {"State", "Faults", "Uptime"};
	hil_cl *k = calloc(1, sizeof *k);
	*out = NULL;
	if (!k) {
		snprintf(err, errn, "out of memory");
		return HIL_EXIT_RUNTIME;
	}
	k->c = c, k->dt_s = 1.0 / c->rate_hz, k->owns_sched = 1;
	k->fish = strcmp(c->plant, "fish") == 0;
	if (k->fish) {
		flaw_gkeys(k->gkeys);
		ctrl_sched_init(&k->sched, flaw_keys, FLAW_K_N, k->gkeys, FLAW_G_N);
	} else {
		mlaw_gkeys(k->gkeys);
		ctrl_sched_init(&k->sched, mlaw_keys, MLAW_K_N, k->gkeys, MLAW_G_N);
	}
	can_diag d;
	memset(&d, 0, sizeof d);
	if (ctrl_sched_load(&k->sched, sched, &d)) {
		if (d.line == 0)
			snprintf(err, errn, "%s: error: %s", d.file[0] ? d.file : sched, d.msg);
		else
			snprintf(err, errn, "%s:%d:%d: error: %s", d.file[0] ? d.file : sched, d.line, d.col, d.msg);
		hil_cl_close(k);
		return HIL_EXIT_BADINPUT;
	}
	char e2[256];
	int rc = ctrl_msg_bind(&k->hb, c->dbc, "CtrlHeartbeat", "Ctrl_", hb_f, 3, e2, sizeof e2);
	if (rc == 0)
		rc = ctrl_msg_enum(&k->hb, 0, "RUN", &k->hb_run, e2, sizeof e2);
	if (rc)
		k->hb.m = NULL; /* a catalog without a heartbeat: none sent */
	k->hb.last_tx_s = -INFINITY;
	/* configs/manta.dbc: 13-line Hall x4, 90:1 gearbox; fish.dbc: 4096 */
	rc = k->fish ? flaw_board_bind(&k->fish_b, c->dbc, k->sched.gains, 4096, e2, sizeof e2)
		     : mlaw_board_bind(&k->manta, c->dbc, k->sched.gains, 4680, e2, sizeof e2);
	if (rc) {
		snprintf(err, errn, "%s: %s", c->dbc_path, e2);
		hil_cl_close(k);
		return HIL_EXIT_BADINPUT;
	}
	*out = k;
	return 0;
}

hil_cl *hil_cl_clone(const hil_cl *p)
{
	hil_cl *k = malloc(sizeof *k);
	if (!k)
		return NULL;
	memcpy(k, p, sizeof *k);
	k->owns_sched = 0;          /* the lines stay p's; read only */
	k->sched.gkeys = k->gkeys;
	k->can = NULL;
	return k;
}

void hil_cl_close(hil_cl *k)
{
	if (!k)
		return;
	if (k->owns_sched)
		ctrl_sched_free(&k->sched);
	free(k);
}

void hil_cl_log(hil_cl *k, FILE *f)
{
	k->can = f;
}

void hil_cl_tick(hil_cl *k, int64_t tick, const double *y, double *u)
{
	int sync_every = k->c->sync_period_ticks > 0 ? k->c->sync_period_ticks : 1;
	k->tick = tick, k->y = y, k->u = u;
	plant_frames(k);
	if (tick % sync_every == 0) {
		sync_frame(k);
		ctl_cycle(k);
	}
	k->y = NULL, k->u = NULL;
}

void hil_cl_feedback_losses(const hil_cl *k, uint64_t *clamped, uint64_t *not_encoded)
{
	*clamped = k->clamped;
	*not_encoded = k->not_encoded;
}

uint64_t hil_cl_frames(const hil_cl *k)
{
	return k->frames;
}

void hil_cl_default_schedule(const hil_config *c, char *buf, size_t n)
{
	const char *slash = strrchr(c->path, '/');
	int dl = slash ? (int)(slash - c->path) : 1;
	const char *dir = slash ? c->path : ".";
	snprintf(buf, n, "%.*s/../controllers/schedules/%s", dl, dir,
		 strcmp(c->plant, "fish") == 0 ? "fish_swim.sched" : "manta_forward.sched");
}
