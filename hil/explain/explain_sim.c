/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_sim.c - the discrepancy engine's replay (explain_internal.h).
 * Takes the record's commands (ex_replay_setup: the commands in force at
 * each tick, NAN where the controller closes the loop) and a model (the
 * config's parameters with some set on top); gives the model's expected
 * reading at every observation: one simulation within the context's slots
 * (at most opts.threads at once, whoever asks), a batch of them on
 * threads, the weighted residual and its sums of squares by block.
 */
#include "explain_internal.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hil_replay.h"

void ex_ctx_init(ctx *x, const hil_config *c, const hil_explain_opts *o)
{
	*x = (ctx){.c = c, .ops = c->ops, .dt = 1.0 / c->rate_hz, .n_in = c->ops->n_in,
		   .n_blocks = (size_t)o->n_blocks, .threads = o->threads < 1 ? 1 : o->threads,
		   .slots_free = o->threads < 1 ? 1 : o->threads};
	pthread_mutex_init(&x->mu, NULL);
	pthread_cond_init(&x->slot_cv, NULL);
}

void ex_ctx_free(ctx *x)
{
	free(x->u), free(x->ub), free(x->rev_tick), free(x->rev_i), free(x->rev_v), free(x->tick);
	free(x->port), free(x->chan), free(x->block), free(x->y), free(x->w);
	if (x->plant0)
		x->ops->destroy(x->plant0);
	pthread_mutex_destroy(&x->mu);
	pthread_cond_destroy(&x->slot_cv);
}

void ex_model_set(model *m, const char *name, double v)
{
	for (size_t i = 0; i < m->n; i++)
		if (!strcmp(m->name[i], name)) {
			m->v[i] = v;
			return;
		}
	if (m->n == MAX_SET)
		return;
	snprintf(m->name[m->n], sizeof m->name[0], "%s", name);
	m->v[m->n++] = v;
}

/* A parameter's value in model m: set there, else in the config, else the
 * plant's own default (neutral when the plant cannot say). */
double ex_current(const ctx *x, const model *m, const char *name, double neutral)
{
	for (size_t i = 0; m && i < m->n; i++)
		if (!strcmp(m->name[i], name))
			return m->v[i];
	for (size_t i = 0; i < x->c->n_params; i++)
		if (!strcmp(x->c->param_name[i], name))
			return x->c->param_value[i];
	double v;
	if (x->plant0 && x->ops->get_param && !x->ops->get_param(x->plant0, name, &v))
		return v;
	return neutral;
}

int ex_simulate(ctx *x, const model *m, double *pred)
{
	return ex_simulate_u(x, m, pred, NULL);
}

static int simulate_slot(ctx *x, const model *m, double *pred, double *u_applied);

/* As ex_simulate; u_applied (n_ticks x n_in, or NULL) gets the inputs applied.
 * It waits for one of the context's slots: however many threads ask (the
 * workers of a batch, candidates fitted side by side), at most x->threads
 * simulations run at once. */
int ex_simulate_u(ctx *x, const model *m, double *pred, double *u_applied)
{
	pthread_mutex_lock(&x->mu);
	while (x->slots_free <= 0)
		pthread_cond_wait(&x->slot_cv, &x->mu);
	x->slots_free--;
	pthread_mutex_unlock(&x->mu);
	int rc = simulate_slot(x, m, pred, u_applied);
	pthread_mutex_lock(&x->mu);
	x->slots_free++;
	pthread_cond_signal(&x->slot_cv);
	pthread_mutex_unlock(&x->mu);
	return rc;
}

static int simulate_slot(ctx *x, const model *m, double *pred, double *u_applied)
{
	const hil_config *c = x->c;
	const char *names[MAX_SET + HIL_MAX_PARAMS];
	double vals[MAX_SET + HIL_MAX_PARAMS];
	size_t n = 0;
	for (size_t i = 0; i < c->n_params; i++) {
		int over = 0;
		for (size_t k = 0; k < m->n; k++)
			over |= !strcmp(m->name[k], c->param_name[i]);
		if (!over)
			names[n] = c->param_name[i], vals[n++] = c->param_value[i];
	}
	const plant_ext_desc *hd = x->ops->hidden_state;
	size_t hl = hd ? strlen(hd->name) : 0;
	double hv[HIL_EXPLAIN_MAX_PARAMS];
	int hset[HIL_EXPLAIN_MAX_PARAMS] = {0};
	for (size_t k = 0; k < m->n; k++) {
		if (hd && !strncmp(m->name[k], hd->name, hl) && m->name[k][hl] == '.') {
			for (size_t q = 0; q < hd->n_params && q < HIL_EXPLAIN_MAX_PARAMS; q++)
				if (!strcmp(m->name[k] + hl + 1, hd->params[q].name))
					hv[q] = m->v[k], hset[q] = 1;
			continue;   /* a state at the start, not a parameter */
		}
		names[n] = m->name[k], vals[n++] = m->v[k];
	}
	void *plant = NULL;
	char err[256];
	pthread_mutex_lock(&x->mu);
	x->n_sims++;
	pthread_mutex_unlock(&x->mu);
	if (x->ops->create(&plant, c->variant[0] ? c->variant : NULL, c->seed + (uint64_t)m->noisy, n, names,
			   vals, err, sizeof err)) {
		for (size_t i = 0; i < x->n_obs; i++)
			pred[i] = NAN;
		return -1;
	}
	if (x->ops->noise_off && !m->noisy)
		x->ops->noise_off(plant);
	for (size_t i = 0; i < x->n_init; i++)
		x->ops->set_output(plant, x->init_port[i], x->init_v[i]);
	for (size_t q = 0; hd && q < hd->n_params && q < HIL_EXPLAIN_MAX_PARAMS; q++)
		if (hset[q])
			x->ops->set_hidden(plant, q, hv[q]);
	double yv[128], ucl[128], umix[128];
	size_t j = 0, ev = 0;
	unsigned long ev_seen = x->ev_tick && x->ops->events ? x->ops->events(plant) : 0;
	int rc = 0;
	void *ci = NULL;
	if (x->closed) {
		if (!(ci = x->ctrl->create(x->ctrl->arg))) {
			x->ops->destroy(plant);
			for (size_t i = 0; i < x->n_obs; i++)
				pred[i] = NAN;
			return -1;
		}
		x->ops->inputs0(plant, ucl);
	}
	for (size_t k = 0; k <= x->n_ticks && (j < x->n_obs || ci); k++) {
		if (ci || x->tick[j] == k) {
			x->ops->outputs(plant, yv);
			while (j < x->n_obs && x->tick[j] == k) {
				double v = yv[x->port[j]], per = x->ops->out_wrap ? x->ops->out_wrap[x->port[j]] : 0;
				/* a wrapping reading: the model's, taken to the measured one's turn */
				pred[j] = per > 0 && isfinite(x->y[j]) ? x->y[j] - remainder(x->y[j] - v, per) : v;
				j++;
			}
		}
		if (k == x->n_ticks)
			break;
		if (ev < x->n_rev && x->rev_tick[ev] == k) {
			/* a restart: the readings sampled at this tick set again; a
			 * quantized one only when the model has left the reading's
			 * cell, and then just inside it, on the model's side (the
			 * model's readings taken here: a tick need not be observed) */
			x->ops->outputs(plant, yv);
			for (; ev < x->n_rev && x->rev_tick[ev] == k; ev++) {
				uint32_t i = x->rev_i[ev], p = x->rs_port[i];
				double per = x->ops->out_wrap ? x->ops->out_wrap[p] : 0, v = x->rev_v[ev];
				if (per > 0)   /* to the model's turn */
					v = yv[p] + remainder(v - yv[p], per);
				double h = x->rs_half[i], dv = yv[p] - v;
				if (h > 0) {
					if (!(fabs(dv) > h))
						continue;
					v += copysign(0.9 * h, dv);
				}
				x->ops->set_output(plant, p, v);
			}
			x->ops->outputs(plant, yv);
		}
		const double *uk = x->u + k * x->n_in;
		if (ci) {
			x->ctrl->tick(ci, x->tick0 + (int64_t)k, yv, ucl);
			for (size_t i = 0; i < x->n_in; i++)
				umix[i] = isnan(uk[i]) ? ucl[i] : uk[i];
			uk = umix;
		}
		if (u_applied)
			memcpy(u_applied + k * x->n_in, uk, x->n_in * sizeof *uk);
		if (x->ops->step(plant, uk, x->dt)) {
			rc = -1;
			break;
		}
		if (x->ev_tick && x->ops->events) {
			unsigned long e = x->ops->events(plant);
			if (e != ev_seen && x->n_ev < x->n_ticks)
				x->ev_tick[x->n_ev++] = (uint32_t)k;
			ev_seen = e;
		}
	}
	if (ci)
		x->ctrl->destroy(ci);
	for (; j < x->n_obs; j++)
		pred[j] = NAN;
	x->ops->destroy(plant);
	for (size_t i = 0; !rc && i < x->n_obs; i++)
		if (!isfinite(pred[i]))
			rc = -1;
	return rc;
}
/* ------------------------------------------------ parallel batches */

typedef struct batch {
	ctx *x;
	const model *m;
	double **pred;
	int *rc;
	size_t n, next;
	pthread_mutex_t mu;
} batch;

static void *batch_worker(void *arg)
{
	batch *b = arg;
	for (;;) {
		pthread_mutex_lock(&b->mu);
		size_t i = b->next++;
		pthread_mutex_unlock(&b->mu);
		if (i >= b->n)
			return NULL;
		b->rc[i] = ex_simulate(b->x, &b->m[i], b->pred[i]);
	}
}

void ex_run_batch(ctx *x, const model *m, size_t n, double **pred, int *rc)
{
	batch b = {.x = x, .m = m, .pred = pred, .rc = rc, .n = n};
	pthread_mutex_init(&b.mu, NULL);
	pthread_t th[8];
	int nt = 8, started = 0;   /* the slots bound how many simulate at once */
	if ((size_t)nt > n)
		nt = (int)n;
	for (int i = 1; i < nt; i++)
		started += !pthread_create(&th[started], NULL, batch_worker, &b);
	batch_worker(&b);
	for (int i = 0; i < started; i++)
		pthread_join(th[i], NULL);
	pthread_mutex_destroy(&b.mu);
}

/* Weighted residual r = (y - pred) w; its sum of squares over mask (NULL: all). */
double ex_resid(const ctx *x, const double *pred, double *r, const unsigned char *mask)
{
	double ss = 0;
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		if (!isfinite(e))
			e = 1e6;
		if (mask && !mask[x->block[i]])
			e = 0;
		if (r)
			r[i] = e;
		ss += e * e;
	}
	return ss;
}

void ex_block_sse(const ctx *x, const double *pred, double *sse)
{
	for (size_t b = 0; b < x->n_blocks; b++)
		sse[b] = 0;
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		sse[x->block[i]] += isfinite(e) ? e * e : 1e12;
	}
}

/* The monotonic clock [s], for the progress lines' times. */
double ex_now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The commands at each tick (x->u), and where they are missing and a
 * controller is given, the closed loop set up. */
int ex_replay_setup(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
		    char *err, size_t errn)
{
	const hil_config *c = x->c;
	hil_replay_in_opts io = {.duration_s = o->duration_s, .bridge_stale = o->bridge_stale};
	if (!o->ctrl)
		return hil_replay_inputs_with(c, d, &io, &x->t0, &x->n_ticks, &x->u, &r->n_inputs_found,
					      err, errn);
	size_t miss = 0;
	int rc = hil_replay_inputs_mask(c, d, &io, &x->t0, &x->n_ticks, &x->u, &r->n_inputs_found, &miss,
					err, errn);
	if (rc)
		return rc;
	x->ctrl = o->ctrl, x->closed = miss > 0;
	x->tick0 = (int64_t)llround(x->t0 * c->rate_hz);
	r->closed_loop = x->closed, r->n_missing = miss;
	snprintf(r->ctrl_name, sizeof r->ctrl_name, "%s", x->closed ? o->ctrl->name : "");
	for (size_t i = 0; i < x->n_in; i++) {
		int filled = 0;
		for (size_t k = 0; k < x->n_ticks && !filled; k++)
			filled = isnan(x->u[k * x->n_in + i]);
		r->n_ports_filled += filled;
	}
	if (x->closed && !(x->ub = calloc(x->n_ticks * x->n_in, sizeof *x->ub))) {
		snprintf(err, errn, "out of memory");
		return -ENOMEM;
	}
	return 0;
}
