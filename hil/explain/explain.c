/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain.c - the discrepancy engine (explain.h): weighted open-loop
 * residuals, diagnosis, score statistics over the plant's extension table,
 * GSL fits, blocked cross-validation and the sign-flip null.
 */
#include "explain.h"

#include <errno.h>
#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hil_replay.h"

#define MAX_SET (HIL_MAX_PARAMS + 4 * HIL_EXPLAIN_MAX_PARAMS)
#define GRID_N 9
#define GRID_L 6   /* points about a configured value off the neutral */
#define GRID_T (GRID_N + GRID_L)
#define RG_MAX 96   /* evaluated points of a non-smooth parameter kept */
#define MAX_BLOCKS 20

/* A model: the config's parameters with these set on top. */
typedef struct model {
	size_t n;
	char name[MAX_SET][96];
	double v[MAX_SET];
	int noisy;               /* the plant's noise on, seed + noisy (the loop's floor) */
} model;

static void model_set(model *m, const char *name, double v)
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

/* What every simulation shares (read-only while simulating). */
typedef struct ctx {
	const hil_config *c;
	const hil_plant_ops *ops;
	double t0, dt;
	size_t n_ticks, n_in;
	double *u;               /* n_ticks x n_in; NAN: the controller's */
	const hil_explain_ctrl *ctrl;
	int closed;              /* some command is the controller's */
	int64_t tick0;           /* absolute tick of replay tick 0 */
	double *ub;              /* closed: the inputs the base model applied */
	size_t n_obs;            /* sorted by tick */
	uint32_t *tick, *port, *chan, *block;
	double *y, *w;           /* measured (port units), 1 / sigma */
	size_t n_blocks;
	int threads;
	size_t n_sims;
	pthread_mutex_t mu;
	pthread_cond_t slot_cv;  /* at most threads simulations at once, whichever */
	int slots_free;          /* thread asks (a batch, fits side by side) */
	void *plant0;            /* the config's plant as created: its parameter values */
	size_t n_init;           /* the measured initial state, applied to every run */
	uint32_t init_port[HIL_EXPLAIN_MAX_INIT];
	double init_v[HIL_EXPLAIN_MAX_INIT];
	size_t rs_every;         /* restarts every this many ticks (0: none) */
	size_t n_rsp;            /* ports a restart sets */
	uint32_t rs_port[128];
	double rs_half[128];     /* half the reading's quantum, port units (0: exact) */
	size_t n_rev;            /* restart events, sorted by tick: each port at its own */
	uint32_t *rev_tick, *rev_i; /* sample nearest each restart time */
	double *rev_v;
	uint32_t *ev_tick;       /* non-NULL: simulate_u appends the steps the state jumped in */
	size_t n_ev;
} ctx;

/* A parameter's value in model m: set there, else in the config, else the
 * plant's own default (neutral when the plant cannot say). */
static double current(const ctx *x, const model *m, const char *name, double neutral)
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

/* Simulate m; pred gets the expected reading at every observation.
 * 0, or -1 when the plant failed (pred then NAN). */
static int simulate_u(ctx *x, const model *m, double *pred, double *u_applied);

static int simulate(ctx *x, const model *m, double *pred)
{
	return simulate_u(x, m, pred, NULL);
}

static int simulate_slot(ctx *x, const model *m, double *pred, double *u_applied);

/* As simulate; u_applied (n_ticks x n_in, or NULL) gets the inputs applied.
 * It waits for one of the context's slots: however many threads ask (the
 * workers of a batch, candidates fitted side by side), at most x->threads
 * simulations run at once. */
static int simulate_u(ctx *x, const model *m, double *pred, double *u_applied)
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
		b->rc[i] = simulate(b->x, &b->m[i], b->pred[i]);
	}
}

static void run_batch(ctx *x, const model *m, size_t n, double **pred, int *rc)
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
static double resid(const ctx *x, const double *pred, double *r, const unsigned char *mask)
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

static void block_sse(const ctx *x, const double *pred, double *sse)
{
	for (size_t b = 0; b < x->n_blocks; b++)
		sse[b] = 0;
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		sse[x->block[i]] += isfinite(e) ? e * e : 1e12;
	}
}

/* -------------------------------------------------------- candidates */

typedef struct term {
	const plant_ext_desc *d;
	size_t np;                     /* parameters fitted */
	int pi[HIL_EXPLAIN_MAX_PARAMS];  /* their index in d->params */
	double start[HIL_EXPLAIN_MAX_PARAMS];
	double value0[HIL_EXPLAIN_MAX_PARAMS];  /* in the current model */
	double score;
	/* the non-smooth parameter's points evaluated while scoring, with their
	 * per-block errors: the grid fit starts from them */
	size_t ng;
	double gv[RG_MAX], gbs[RG_MAX][MAX_BLOCKS];
	int confirm;   /* start is a screen's fit: a local search about it */
} term;

static void pname(const plant_ext_desc *d, size_t k, char *buf, size_t n)
{
	snprintf(buf, n, "%s.%s", d->name, d->params[k].name);
}

/* The sensitivity step of a smooth parameter from its value v. */
static double fd_step(const plant_ext_param *p, double v)
{
	double h = 0.02 * (p->hi - p->lo);
	return v + h <= p->hi ? h : -h;
}

/* A geometric grid over a non-smooth parameter's range (the neutral left out). */
static size_t grid(const plant_ext_param *p, double *g)
{
	double lo = p->lo > 0 ? p->lo : 1e-3 * p->hi, hi = p->hi;
	size_t n = 0;
	if (!(hi > lo) || lo <= 0) {
		for (size_t i = 0; i < GRID_N; i++)
			g[n++] = p->lo + (p->hi - p->lo) * (double)(i + 1) / GRID_N;
		return n;
	}
	for (size_t i = 0; i < GRID_N; i++)
		g[n++] = lo * pow(hi / lo, (double)i / (GRID_N - 1));
	return n;
}

/* The grid of a non-smooth parameter, and where the model sets it off its
 * neutral (a configured time constant), points 2, 6 and 20 % either side of
 * that value: an effect is a departure from the model, often too small for
 * the range's grid to land near. */
static size_t grid_about(const plant_ext_param *p, double v0, double *g)
{
	size_t n = grid(p, g);
	static const double f[GRID_L] = {0.8, 0.94, 0.98, 1.02, 1.06, 1.2};
	if (!(v0 != p->neutral) || !(v0 > p->lo && v0 < p->hi) || v0 == 0)
		return n;
	for (size_t i = 0; i < GRID_L; i++)
		g[n++] = fmin(p->hi, fmax(p->lo, v0 * f[i]));
	return n;
}

/* Gauss-Newton reduction of sum r^2 by the columns sel of J (n_obs each):
 * g' (J'J)^-1 g with g = J'r.  Small Cholesky; -1 when singular. */
static double gn_reduction(const ctx *x, double *const *J, const int *sel, size_t k, const double *r,
			   double *delta)
{
	double A[HIL_EXPLAIN_MAX_PARAMS][HIL_EXPLAIN_MAX_PARAMS], g[HIL_EXPLAIN_MAX_PARAMS];
	for (size_t a = 0; a < k; a++) {
		g[a] = 0;
		for (size_t i = 0; i < x->n_obs; i++)
			g[a] += J[sel[a]][i] * r[i];
		for (size_t b = 0; b <= a; b++) {
			double s = 0;
			for (size_t i = 0; i < x->n_obs; i++)
				s += J[sel[a]][i] * J[sel[b]][i];
			A[a][b] = A[b][a] = s;
		}
	}
	/* Cholesky A = L L' in place (lower) */
	for (size_t a = 0; a < k; a++) {
		for (size_t b = 0; b <= a; b++) {
			double s = A[a][b];
			for (size_t q = 0; q < b; q++)
				s -= A[a][q] * A[b][q];
			if (a == b) {
				if (!(s > 1e-12 * (A[a][a] + 1e-300)))
					return -1;
				A[a][a] = sqrt(s);
			} else {
				A[a][b] = s / A[b][b];
			}
		}
	}
	double red = 0, z[HIL_EXPLAIN_MAX_PARAMS];
	for (size_t a = 0; a < k; a++) {
		double s = g[a];
		for (size_t q = 0; q < a; q++)
			s -= A[a][q] * z[q];
		z[a] = s / A[a][a];
		red += z[a] * z[a];
	}
	/* the step delta = -(J'J)^-1 J'r: back-substitute L' delta = -z */
	for (size_t a = k; a-- > 0;) {
		double s = -z[a];
		for (size_t q = a + 1; q < k; q++)
			s -= A[q][a] * delta[q];
		delta[a] = s / A[a][a];
	}
	return red;
}

/* Is the step feasible for a parameter whose value v sits on a bound (an
 * added mass cannot be negative)? */
static int feasible(const plant_ext_param *p, double v, double delta)
{
	if (v <= p->lo && delta < 0)
		return 0;
	if (v >= p->hi && delta > 0)
		return 0;
	return 1;
}

/* --------------------------------------------------------------- fit */

typedef struct fitp {
	ctx *x;
	const model *base;
	const term *t;
	const unsigned char *mask;
	double *pred;             /* at last_z when have_last */
	double *predj[HIL_EXPLAIN_MAX_PARAMS];
	int have_last;
	double last_z[HIL_EXPLAIN_MAX_PARAMS];
} fitp;

static double clamp01(double z)
{
	return z < 0 ? 0 : z > 1 ? 1 : z;
}

static void term_model(const fitp *f, const double *z, model *m)
{
	*m = *f->base;
	for (size_t k = 0; k < f->t->np; k++) {
		const plant_ext_param *p = &f->t->d->params[f->t->pi[k]];
		char nm[96];
		pname(f->t->d, (size_t)f->t->pi[k], nm, sizeof nm);
		model_set(m, nm, p->lo + (p->hi - p->lo) * clamp01(z[k]));
	}
}

static int fit_f(const gsl_vector *zv, void *arg, gsl_vector *fv)
{
	fitp *f = arg;
	model m;
	term_model(f, zv->data, &m);
	simulate(f->x, &m, f->pred);
	resid(f->x, f->pred, fv->data, f->mask);
	f->have_last = 1;
	memcpy(f->last_z, zv->data, f->t->np * sizeof *f->last_z);
	return GSL_SUCCESS;
}

static int fit_df(const gsl_vector *zv, void *arg, gsl_matrix *J)
{
	fitp *f = arg;
	size_t np = f->t->np;
	static __thread model ms[HIL_EXPLAIN_MAX_PARAMS + 1];
	double h[HIL_EXPLAIN_MAX_PARAMS], z[HIL_EXPLAIN_MAX_PARAMS];
	int rc[HIL_EXPLAIN_MAX_PARAMS + 1];
	double *preds[HIL_EXPLAIN_MAX_PARAMS + 1];
	for (size_t k = 0; k < np; k++) {
		memcpy(z, zv->data, np * sizeof *z);
		/* a step on the scale of the value's distance from neutral (a 4 ms
		 * delay in a 0.2 s range), never below 1e-4 of the range; in closed
		 * loop never below 1 % of it: the controller reads whole encoder
		 * counts, so a tiny step moves the model in steps, not smoothly */
		const plant_ext_param *p = &f->t->d->params[f->t->pi[k]];
		double zn = (f->t->value0[k] - p->lo) / (p->hi - p->lo);
		double hk = fmax(f->x->closed ? 0.01 : 1e-4, 0.03 * fabs(clamp01(z[k]) - zn));
		h[k] = clamp01(z[k]) + hk <= 1 ? hk : -hk;
		z[k] = clamp01(z[k]) + h[k];
		term_model(f, z, &ms[k]);
		preds[k] = f->predj[k];
	}
	/* the centre: GSL evaluated f there just before (else simulate it) */
	int fresh = f->have_last && !memcmp(f->last_z, zv->data, np * sizeof *z);
	term_model(f, zv->data, &ms[np]);
	preds[np] = f->pred;
	run_batch(f->x, ms, np + !fresh, preds, rc);
	for (size_t i = 0; i < f->x->n_obs; i++) {
		int on = !f->mask || f->mask[f->x->block[i]];
		for (size_t k = 0; k < np; k++) {
			double d = on ? -(preds[k][i] - f->pred[i]) * f->x->w[i] / h[k] : 0;
			gsl_matrix_set(J, i, k, isfinite(d) ? d : 0);
		}
	}
	return GSL_SUCCESS;
}

/* Fit t's parameters over the blocks in mask from z (in/out, unit scale);
 * sd (may be NULL) gets standard errors in unit scale. */
static void fit(ctx *x, const model *base, const term *t, const unsigned char *mask, double *z,
		int maxiter, double *sd, double infl)
{
	size_t n = x->n_obs, p = t->np;
	fitp f = {.x = x, .base = base, .t = t, .mask = mask};
	f.pred = malloc(n * sizeof *f.pred);
	for (size_t k = 0; k < p; k++)
		f.predj[k] = malloc(n * sizeof *f.predj[k]);
	gsl_multifit_nlinear_fdf fdf = {.f = fit_f, .df = fit_df, .n = n, .p = p, .params = &f};
	gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
	par.trs = gsl_multifit_nlinear_trs_lm;
	gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, n, p);
	gsl_vector_view zv = gsl_vector_view_array(z, p);
	int info;
	if (w && !gsl_multifit_nlinear_init(&zv.vector, &fdf, w)) {
		gsl_multifit_nlinear_driver((size_t)maxiter, 1e-3, 1e-8, 1e-8, NULL, NULL, &info, w);
		gsl_vector *zr = gsl_multifit_nlinear_position(w);
		for (size_t k = 0; k < p; k++)
			z[k] = clamp01(gsl_vector_get(zr, k));
		if (sd) {
			gsl_matrix *cov = gsl_matrix_alloc(p, p);
			gsl_matrix *J = gsl_multifit_nlinear_jac(w);
			gsl_vector *fr = gsl_multifit_nlinear_residual(w);
			double chi2, dof = 0;
			gsl_blas_ddot(fr, fr, &chi2);
			for (size_t i = 0; i < n; i++)
				dof += !mask || mask[x->block[i]];
			int crc = gsl_multifit_nlinear_covar(J, 0.0, cov);
			double s2 = chi2 / fmax(1, dof - (double)p) * infl;
			for (size_t k = 0; k < p; k++)   /* a Jacobian of rank 0: no standard error */
				sd[k] = crc ? NAN : sqrt(fmax(0, gsl_matrix_get(cov, k, k) * s2));
			gsl_matrix_free(cov);
		}
	}
	if (w)
		gsl_multifit_nlinear_free(w);
	free(f.pred);
	for (size_t k = 0; k < p; k++)
		free(f.predj[k]);
}

/* One-sided p-value of sum d_b under the sign-flip null, exactly. */
static double signflip_p(const double *d, size_t nb)
{
	double obs = 0;
	for (size_t b = 0; b < nb; b++)
		obs += d[b];
	size_t ge = 0, total = (size_t)1 << nb;
	for (size_t s = 0; s < total; s++) {
		double v = 0;
		for (size_t b = 0; b < nb; b++)
			v += (s >> b & 1) ? -d[b] : d[b];
		ge += v >= obs - 1e-12 * fabs(obs);
	}
	return (double)ge / (double)total;
}

/* --------------------------------------------------------- diagnosis */

static double lag1(const double *r, size_t n)
{
	double s0 = 0, s1 = 0, m = 0;
	for (size_t i = 0; i < n; i++)
		m += r[i];
	m = n ? m / (double)n : 0;
	for (size_t i = 0; i < n; i++) {
		s0 += (r[i] - m) * (r[i] - m);
		if (i)
			s1 += (r[i] - m) * (r[i - 1] - m);
	}
	return s0 > 0 ? s1 / s0 : 0;
}

/* The frequency whose sinusoid (least squares) removes most of r's variance. */
static void dominant(const double *t, const double *r, size_t n, double span, double fmax, double *f,
		     double *share)
{
	double var = 0, m = 0;
	for (size_t i = 0; i < n; i++)
		m += r[i];
	m = n ? m / (double)n : 0;
	for (size_t i = 0; i < n; i++)
		var += (r[i] - m) * (r[i] - m);
	*f = 0, *share = 0;
	if (!(var > 0) || span <= 0)
		return;
	double df = 0.5 / span;
	for (double fr = df * 2; fr <= fmax; fr += df) {
		double cc = 0, ss = 0, cs = 0, rc = 0, rs = 0;
		for (size_t i = 0; i < n; i++) {
			double c = cos(2 * M_PI * fr * t[i]), s = sin(2 * M_PI * fr * t[i]), e = r[i] - m;
			cc += c * c, ss += s * s, cs += c * s, rc += e * c, rs += e * s;
		}
		double det = cc * ss - cs * cs;
		if (!(det > 0))
			continue;
		double a = (rc * ss - rs * cs) / det, b = (rs * cc - rc * cs) / det;
		double red = a * rc + b * rs;
		if (red / var > *share)
			*share = red / var, *f = fr;
	}
}

static void diagnose(ctx *x, hil_explain_result *r, const double *pred)
{
	double *rr = malloc(x->n_obs * sizeof *rr), *tt = malloc(x->n_obs * sizeof *tt);
	if (!rr || !tt)
		goto out;
	for (size_t c = 0; c < r->n_ch; c++) {
		hil_explain_chan *ch = &r->ch[c];
		size_t n = 0;
		double sse[MAX_BLOCKS] = {0};
		size_t cnt[MAX_BLOCKS] = {0};
		double sum = 0;
		for (size_t i = 0; i < x->n_obs; i++) {
			if (x->chan[i] != c)
				continue;
			double e = (x->y[i] - pred[i]) * x->w[i];
			rr[n] = e, tt[n] = x->t0 + x->tick[i] * x->dt;
			sse[x->block[i]] += e * e, cnt[x->block[i]]++;
			sum += e;
			n++;
		}
		ch->mean_base = n ? sum / (double)n * ch->sigma : 0;
		ch->lag1 = lag1(rr, n);
		double span = (double)x->n_ticks * x->dt;
		double fs = n > 1 ? (double)(n - 1) / (tt[n - 1] - tt[0]) : 1;
		dominant(tt, rr, n, span, fmin(10.0, 0.45 * fs), &ch->f_dom_hz, &ch->f_share);
		for (size_t b = 0; b < x->n_blocks; b++) {
			double ratio = cnt[b] ? sqrt(sse[b] / (double)cnt[b]) : 0;
			if (ratio > ch->worst_ratio) {
				ch->worst_ratio = ratio;
				ch->worst_t0 = r->t0_s + span * (double)b / (double)x->n_blocks;
				ch->worst_t1 = r->t0_s + span * (double)(b + 1) / (double)x->n_blocks;
			}
		}
		/* residual-input cross-correlation over lags of -0.2 .. 0.2 s */
		int maxlag = (int)lround(0.2 / x->dt), step = maxlag / 20 > 0 ? maxlag / 20 : 1;
		ch->xc = 0;
		for (size_t in = 0; in < x->n_in; in++) {
			for (int lag = -maxlag; lag <= maxlag; lag += step) {
				double su = 0, suu = 0, sru = 0, srr = 0, sr = 0;
				size_t m = 0;
				size_t k = 0;
				for (size_t i = 0; i < x->n_obs; i++) {
					if (x->chan[i] != c)
						continue;
					long tk = (long)x->tick[i] - lag;
					double e = rr[k++];
					if (tk < 0 || (size_t)tk >= x->n_ticks)
						continue;
					double u = (x->ub ? x->ub : x->u)[(size_t)tk * x->n_in + in];
					su += u, suu += u * u, sru += e * u, srr += e * e, sr += e;
					m++;
				}
				if (m < 10)
					continue;
				double cu = suu - su * su / (double)m, cr = srr - sr * sr / (double)m;
				if (!(cu > 1e-12 * (suu + 1e-300)) || !(cr > 0))
					continue;
				double cor = (sru - sr * su / (double)m) / sqrt(cu * cr);
				if (fabs(cor) > fabs(ch->xc)) {
					ch->xc = cor, ch->xc_lag_s = lag * x->dt;
					snprintf(ch->xc_input, sizeof ch->xc_input, "%s", x->ops->in[in].name);
				}
			}
		}
	}
out:
	free(rr), free(tt);
}

/* ------------------------------------------------------------ engine */

const char *hil_explain_verdict_name(hil_explain_verdict v)
{
	return v == HIL_EXPLAIN_EFFECT ? "effect" : v == HIL_EXPLAIN_UNEXPLAINED ? "unexplained" : "none";
}

void hil_explain_opts_default(hil_explain_opts *o)
{
	*o = (hil_explain_opts){
		.analysis_hz = 100,
		.n_blocks = 16,
		.alpha = 0.01,
		.min_gain = 0.005,
		.unexplained = 0,
		.settled = 1.2,
		.min_score = 40,
		.top_k = 3,
		.initial_state = 1,
		.restart_s = -1,
		.max_effects = 3,
		.threads = 2,
		.screen_s = 10,
	};
}

static void progress(const hil_explain_opts *o, const char *fmt, const char *a, double v)
{
	if (o->progress) {
		fprintf(o->progress, fmt, a, v);
		fflush(o->progress);
	}
}

/* Where the record starts: each output port the plant can start from (its
 * own channel or a bound frame signal) whose sample at the first tick differs
 * from the plant's own start by more than 5 noise SDs (1e-6 for a reading
 * without noise).  One sample, not a mean: a motor current or a crank rate
 * moves within milliseconds.  A record that starts where the plant starts
 * leaves the plant as it is. */
static void initial_state(ctx *x, const hil_data *d, const double *sd, hil_explain_result *r)
{
	const hil_plant_ops *ops = x->ops;
	double y0[128];
	double ys[128];
	ops->noise_off(x->plant0);
	ops->outputs(x->plant0, y0);
	memcpy(ys, y0, ops->n_out * sizeof *ys);
	for (size_t p = 0; p < ops->n_out && x->n_init < HIL_EXPLAIN_MAX_INIT; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		if (ch < 0)
			continue;
		const hil_data_chan *dc = &d->ch[ch];
		size_t j = 0;
		while (j < dc->n && dc->t_s[j] < x->t0 - 1e-9)
			j++;
		if (j == dc->n || dc->t_s[j] > x->t0 + 0.5 * x->dt)
			continue;   /* no sample at the start: the plant's own start stands */
		double v = dc->v[j] * sc + of, sigma = sd[p];
		double tol = sigma > 0 ? 5 * sigma : 1e-6 * (1 + fabs(v));
		if (!(fabs(v - y0[p]) > tol) || ops->set_output(x->plant0, p, v))
			continue;
		x->init_port[x->n_init] = (uint32_t)p, x->init_v[x->n_init++] = v;
		ops->outputs(x->plant0, y0);
	}
	/* settings that cancel (a biased reading set a rate the true state then
	 * set back) leave the plant where it starts: the record starts there */
	int moved = 0;
	for (size_t p = 0; p < ops->n_out; p++)
		moved |= !(fabs(y0[p] - ys[p]) <= 1e-9 * (1 + fabs(ys[p])));
	if (!moved)
		x->n_init = 0;
	r->n_init = x->n_init;
	for (size_t i = 0; i < x->n_init; i++) {
		snprintf(r->init_port[i], sizeof r->init_port[i], "%s", ops->out[x->init_port[i]].name);
		r->init_v[i] = x->init_v[i];
	}
}

/* The quantum of a channel whose values lie on a lattice (a CAN signal's
 * factor, encoder counts), in the channel's units; 0 for a reading that is
 * not quantized.  The quantum starts as the smallest step between
 * successive samples and is taken down to the common divisor of it and each
 * sample (Euclid's, to a tolerance); a lattice that collapses to the
 * tolerance is no lattice. */
static double fgcd(double a, double b, double tol)
{
	while (b > tol) {
		double t = fmod(a, b);
		a = b, b = t;
	}
	return a;
}

static double quantum(const hil_data_chan *dc)
{
	double q = INFINITY, big = 0;
	for (size_t j = 0; j < dc->n; j++) {
		if (!isfinite(dc->v[j]))
			continue;
		big = fmax(big, fabs(dc->v[j]));
		double dv = j ? fabs(dc->v[j] - dc->v[j - 1]) : 0;
		if (dv > 0 && dv < q)
			q = dv;
	}
	if (!isfinite(q))
		return 0;   /* constant: as exact as it gets */
	double tol = 1e-9 * (big + q);
	for (size_t j = 0; j < dc->n; j++) {
		if (!isfinite(dc->v[j]))
			continue;
		double r = fmod(fabs(dc->v[j]), q);
		r = fmin(r, q - r);
		if (r > tol)
			q = fgcd(q, r, tol);
		if (q < 1e3 * tol)
			return 0;
	}
	return q;
}

static int rev_cmp(const void *a, const void *b, void *arg)
{
	const uint32_t *t = arg, i = *(const uint32_t *)a, j = *(const uint32_t *)b;
	return t[i] < t[j] ? -1 : t[i] > t[j] ? 1 : (i > j) - (i < j);
}

/* Multiple shooting: every restart interval, each port the plant can be set
 * from and whose reading has no declared noise is set again from its sample
 * nearest that time, at the sample's own tick (a CAN log sends its frames on
 * ticks of their own).  A noisy reading is never used: set into a free
 * hinge, a gyro's noise, even smoothed (a local parabola over 30 ms either
 * side, which also fails at the stops), left 18 and 39 x the noise on a
 * right model's two tail gyros (robot D, restarts every 0.5 s).  A quantized
 * reading (a CAN log's hinge angles at 0.01 deg) says only which cell of its
 * lattice the state is in: set to the reading itself, a rounding at a stop
 * starts a contact the record never had, and a tail gyro was left 261 x its
 * noise; so it is applied as a bound: the model is moved only when it has
 * left the cell, and then just inside it (simulate_u). */
static int restarts(ctx *x, const hil_data *d, const hil_explain_opts *o, const double *sd,
		    hil_explain_result *r)
{
	const hil_plant_ops *ops = x->ops;
	double rs = o->restart_s;
	if (rs < 0)
		rs = ops->horizon_s ? ops->horizon_s(x->plant0) : 0;
	if (!(rs > 0) || !ops->set_output)
		return 0;
	size_t every = (size_t)llround(rs / x->dt);
	if (every < 1)
		every = 1;
	if (every >= x->n_ticks)
		return 0;   /* the record is within the horizon */
	r->horizon_s = rs;
	int ch[128];
	double sc[128], of[128], yv[128];
	ops->outputs(x->plant0, yv);
	x->n_rsp = 0;
	unsigned char avail[128] = {0};
	for (size_t p = 0; p < ops->n_out && p < 128; p++) {
		double s1, o1;
		avail[p] = sd[p] == 0 && hil_replay_source(x->c, d, ops->out[p].name, 0, &s1, &o1) >= 0;
	}
	for (size_t p = 0; p < ops->n_out && p < 128; p++) {
		double s1, o1;
		int c = hil_replay_source(x->c, d, ops->out[p].name, 0, &s1, &o1);
		/* noisy, one the plant would not be restarted from, or a port no
		 * state can be set from (asked of the config's plant with its
		 * own reading): left to the model */
		if (c < 0 || sd[p] > 0 || (ops->restart_port && !ops->restart_port(x->plant0, p, avail)) ||
		    ops->set_output(x->plant0, p, yv[p]) == -ENOTSUP)
			continue;
		ch[x->n_rsp] = c, sc[x->n_rsp] = s1, of[x->n_rsp] = o1;
		x->rs_half[x->n_rsp] = 0.5 * quantum(&d->ch[c]) * fabs(s1);
		x->rs_port[x->n_rsp++] = (uint32_t)p;
	}
	size_t n_rs = (x->n_ticks - 1) / every, cap = n_rs * x->n_rsp;
	if (!x->n_rsp || !n_rs) {
		x->n_rsp = 0;
		return 0;
	}
	uint32_t *perm = malloc(cap * sizeof *perm), *tk = malloc(cap * sizeof *tk);
	uint32_t *ri = malloc(cap * sizeof *ri);
	double *rv = malloc(cap * sizeof *rv);
	x->rev_tick = malloc(cap * sizeof *x->rev_tick), x->rev_i = malloc(cap * sizeof *x->rev_i);
	x->rev_v = malloc(cap * sizeof *x->rev_v);
	if (!perm || !tk || !ri || !rv || !x->rev_tick || !x->rev_i || !x->rev_v) {
		free(perm), free(tk), free(ri), free(rv);
		return -ENOMEM;
	}
	size_t n = 0;
	for (size_t i = 0; i < x->n_rsp; i++) {
		const hil_data_chan *dc = &d->ch[ch[i]];
		size_t j = 0;
		long last = -1;
		for (size_t q = 1; q <= n_rs; q++) {
			double t = x->t0 + (double)(q * every) * x->dt;
			while (j + 1 < dc->n && fabs(dc->t_s[j + 1] - t) <= fabs(dc->t_s[j] - t))
				j++;
			if (j >= dc->n || !isfinite(dc->v[j]) ||
			    fabs(dc->t_s[j] - t) > 0.5 * (double)every * x->dt)
				continue;
			long k = lround((dc->t_s[j] - x->t0) / x->dt);
			if (k < 1 || k >= (long)x->n_ticks || k == last)
				continue;   /* a sample used once, none at the start or the end */
			last = k;
			tk[n] = (uint32_t)k, ri[n] = (uint32_t)i, rv[n] = dc->v[j] * sc[i] + of[i];
			perm[n] = (uint32_t)n;
			n++;
		}
	}
	qsort_r(perm, n, sizeof *perm, rev_cmp, tk);
	for (size_t e = 0; e < n; e++)
		x->rev_tick[e] = tk[perm[e]], x->rev_i[e] = ri[perm[e]], x->rev_v[e] = rv[perm[e]];
	free(perm), free(tk), free(ri), free(rv);
	x->n_rev = n;
	if (!n) {
		x->n_rsp = 0;
		return 0;
	}
	x->rs_every = every;
	r->restart_s = (double)every * x->dt;
	for (size_t i = 0; i < x->n_rsp && r->n_restart < 16; i++) {
		r->restart_step[r->n_restart] = 2 * x->rs_half[i];
		snprintf(r->restart_port[r->n_restart++], sizeof r->restart_port[0], "%s",
			 ops->out[x->rs_port[i]].name);
	}
	return 0;
}

/* The observations: every weighed output channel, thinned, sorted by tick. */
static int observe(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
		   char *err, size_t errn)
{
	const hil_plant_ops *ops = x->ops;
	void *plant = NULL;
	const char *names[HIL_MAX_PARAMS];
	for (size_t i = 0; i < x->c->n_params; i++)
		names[i] = x->c->param_name[i];
	if (ops->create(&plant, x->c->variant[0] ? x->c->variant : NULL, x->c->seed, x->c->n_params,
			names, x->c->param_value, err, errn))
		return -EINVAL;
	size_t cap = 0;
	for (size_t p = 0; p < ops->n_out; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		if (ch >= 0)
			cap += d->ch[ch].n;
	}
	r->ch = calloc(ops->n_out, sizeof *r->ch);
	x->tick = malloc((cap + 1) * sizeof *x->tick), x->port = malloc((cap + 1) * sizeof *x->port);
	x->chan = malloc((cap + 1) * sizeof *x->chan), x->block = malloc((cap + 1) * sizeof *x->block);
	x->y = malloc((cap + 1) * sizeof *x->y), x->w = malloc((cap + 1) * sizeof *x->w);
	x->plant0 = plant;   /* destroyed with the context */
	if (!r->ch || !x->tick || !x->port || !x->chan || !x->block || !x->y || !x->w)
		return -ENOMEM;
	double sd[128];   /* the declared noise, before the initial state turns it off */
	for (size_t p = 0; p < ops->n_out; p++)
		sd[p] = ops->noise_sd ? ops->noise_sd(plant, p, x->dt) : 0;
	double min_dt = o->analysis_hz > 0 ? 1.0 / o->analysis_hz : 0;
	double span = (double)x->n_ticks * x->dt;
	size_t n = 0;
	for (size_t p = 0; p < ops->n_out; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		double sigma = sd[p];
		if (ch < 0 || !(sigma > 0))
			continue;
		hil_explain_chan *ec = &r->ch[r->n_ch];
		snprintf(ec->port, sizeof ec->port, "%s", ops->out[p].name);
		snprintf(ec->unit, sizeof ec->unit, "%s", ops->out[p].unit);
		snprintf(ec->source, sizeof ec->source, "%s", d->ch[ch].name);
		ec->sigma = sigma;
		double last = -INFINITY;
		const hil_data_chan *dc = &d->ch[ch];
		for (size_t j = 0; j < dc->n; j++) {
			double kf = (dc->t_s[j] - x->t0) / x->dt;
			if (kf < -1e-6 || kf > (double)x->n_ticks + 1e-6 || dc->t_s[j] < last + min_dt - 1e-9)
				continue;
			last = dc->t_s[j];
			long k = lround(kf);
			x->tick[n] = (uint32_t)k, x->port[n] = (uint32_t)p, x->chan[n] = (uint32_t)r->n_ch;
			size_t b = (size_t)((double)k * x->dt / span * (double)x->n_blocks);
			x->block[n] = (uint32_t)(b >= x->n_blocks ? x->n_blocks - 1 : b);
			x->y[n] = dc->v[j] * sc + of, x->w[n] = 1.0 / sigma;
			n++, ec->n++;
		}
		if (ec->n)
			r->n_ch++;
	}
	x->plant0 = plant;
	x->n_obs = n;
	if (o->initial_state && ops->set_output)
		initial_state(x, d, sd, r);
	if (restarts(x, d, o, sd, r))
		return -ENOMEM;
	if (!n) {
		snprintf(err, errn, "no measured output of plant %s with a known noise level in the data "
			 "(`hil run --ports %s` lists the ports)", ops->name, ops->name);
		return -EINVAL;
	}
	/* sort by tick (stable: a counting sort over ticks) */
	size_t *cnt = calloc(x->n_ticks + 2, sizeof *cnt);
	uint32_t *perm = malloc(n * sizeof *perm);
	if (!cnt || !perm) {
		free(cnt), free(perm);
		return -ENOMEM;
	}
	for (size_t i = 0; i < n; i++)
		cnt[x->tick[i] + 1]++;
	for (size_t k = 1; k <= x->n_ticks + 1; k++)
		cnt[k] += cnt[k - 1];
	for (size_t i = 0; i < n; i++)
		perm[cnt[x->tick[i]]++] = (uint32_t)i;
	free(cnt);
	uint32_t *a = malloc(n * sizeof *a);
	double *v = malloc(n * sizeof *v);
	if (!a || !v) {
		free(perm), free(a), free(v);
		return -ENOMEM;
	}
#define PERMUTE(arr, tmp)                         \
	do {                                      \
		for (size_t i = 0; i < n; i++)    \
			tmp[i] = arr[perm[i]];    \
		memcpy(arr, tmp, n * sizeof *tmp); \
	} while (0)
	PERMUTE(x->tick, a);
	PERMUTE(x->port, a);
	PERMUTE(x->chan, a);
	PERMUTE(x->block, a);
	PERMUTE(x->y, v);
	PERMUTE(x->w, v);
#undef PERMUTE
	free(perm), free(a), free(v);
	return 0;
}

/* The table, in its order or shuffled by seed (the answer must not depend on it). */
static size_t table(const ctx *x, const hil_explain_opts *o, const plant_ext_desc **t)
{
	size_t n = 0, m = 0;
	const plant_ext_desc *e = x->ops->extensions ? x->ops->extensions(&n) : NULL;
	for (size_t i = 0; i < n && m < HIL_EXPLAIN_MAX_CANDS; i++)
		if (!e[i].noise_only && e[i].n_params <= HIL_EXPLAIN_MAX_PARAMS)
			t[m++] = &e[i];
	if (o->order_seed) {
		plant_rng g;
		plant_rng_seed(&g, (uint64_t)o->order_seed);
		for (size_t i = m; i > 1; i--) {
			size_t j = (size_t)(plant_rng_uniform(&g) * (double)i);
			const plant_ext_desc *s = t[i - 1];
			t[i - 1] = t[j], t[j] = s;
		}
	}
	return m;
}

/* Does pred differ from the current model's prediction (by more than 1e-6 of
 * the noise anywhere)? */
static int moved(const ctx *x, const double *pred, const double *r0)
{
	for (size_t i = 0; i < x->n_obs; i++) {
		/* in noise units, against the residual itself: r0 - r = (pred - cur) w */
		double d = r0[i] - (x->y[i] - pred[i]) * x->w[i];
		if (!(fabs(d) <= 1e-6))
			return 1;
	}
	return 0;
}

/* Refine a non-smooth parameter's coarse grid three times, six points a time:
 * around the best point, or, when no point reduced the residual, across the
 * onset (between a value that leaves the model as it is and one that moves
 * it: a saturation that only just bites sits there). */
static void refine(ctx *x, const model *cur, const double *r0, double ss0, const plant_ext_desc *d, size_t k,
		   double *gv, double *gr, int *gm, size_t ng, double *best, int *best_par, double *best_val,
		   double *rtmp, term *t)
{
	const plant_ext_param *p = &d->params[k];
	char nm[96];
	pname(d, k, nm, sizeof nm);
	model ms[6];
	double *pred[6];
	int rc[6];
	for (int q = 0; q < 6; q++)
		pred[q] = malloc(x->n_obs * sizeof(double));
	for (int pass = 0; pass < 3 && pred[5]; pass++) {
		/* sort by value */
		for (size_t a = 1; a < ng; a++)
			for (size_t b = a; b > 0 && gv[b] < gv[b - 1]; b--) {
				double tv = gv[b]; gv[b] = gv[b - 1]; gv[b - 1] = tv;
				double tr = gr[b]; gr[b] = gr[b - 1]; gr[b - 1] = tr;
				int tm = gm[b]; gm[b] = gm[b - 1]; gm[b - 1] = tm;
			}
		size_t b = 0;
		for (size_t a = 1; a < ng; a++)
			if (gr[a] > gr[b])
				b = a;
		double lo, hi;
		if (gr[b] > 0) {
			lo = b > 0 ? gv[b - 1] : p->lo, hi = b + 1 < ng ? gv[b + 1] : p->hi;
		} else {
			size_t a = 0;
			while (a + 1 < ng && gm[a] == gm[a + 1])
				a++;
			if (a + 1 >= ng)
				break;   /* no onset in range: nothing to refine */
			/* bisect the onset itself (on "does it move the model"), then
			 * sample the side where the term acts, close to the onset:
			 * an effect just large enough to see lives there */
			double on = gv[a], off = gv[a + 1];
			int acts_low = gm[a];
			for (int it = 0; it < 5; it++) {   /* thirds, two points at a time */
				double m3[2];
				for (int q = 0; q < 2; q++) {
					double f = (q + 1) / 3.0;
					m3[q] = on > 0 && off > 0 ? on * pow(off / on, f) : on + (off - on) * f;
					ms[q] = *cur;
					model_set(&ms[q], nm, m3[q]);
				}
				run_batch(x, ms, 2, pred, rc);
				int mv0 = !rc[0] && moved(x, pred[0], r0), mv1 = !rc[1] && moved(x, pred[1], r0);
				if (!mv0)
					off = m3[0];
				else if (!mv1)
					on = m3[0], off = m3[1];
				else
					on = m3[1];
			}
			double w = 0.15 * fabs(off);
			lo = acts_low ? fmax(p->lo, off - w) : off, hi = acts_low ? off : fmin(p->hi, off + w);
		}
		int geo = lo > 0 && hi / lo > 3;
		for (int q = 0; q < 6; q++) {
			double f = (q + 1) / 7.0;
			ms[q] = *cur;
			model_set(&ms[q], nm, geo ? lo * pow(hi / lo, f) : lo + (hi - lo) * f);
		}
		run_batch(x, ms, 6, pred, rc);
		for (int q = 0; q < 6 && ng < GRID_T + 24; q++) {
			double v = ms[q].v[ms[q].n - 1];
			for (size_t m = 0; m < ms[q].n; m++)
				if (!strcmp(ms[q].name[m], nm))
					v = ms[q].v[m];
			double red = rc[q] ? -INFINITY : ss0 - resid(x, pred[q], rtmp, NULL);
			if (!rc[q] && t->ng < RG_MAX) {
				t->gv[t->ng] = v;
				block_sse(x, pred[q], t->gbs[t->ng++]);
			}
			gv[ng] = v, gr[ng] = red, gm[ng++] = rc[q] ? 1 : moved(x, pred[q], r0);
			if (red > *best)
				*best = red, *best_par = (int)k, *best_val = v;
		}
	}
	for (int q = 0; q < 6; q++)
		free(pred[q]);
}

/* Score every candidate against the residual r0 of the current model. */
static void score_all(ctx *x, const model *cur, const double *r0, const plant_ext_desc **tab, size_t nt,
		      const int *used, term *out, double min_col)
{
	size_t per = HIL_EXPLAIN_MAX_PARAMS * GRID_T;
	model *ms = calloc((size_t)nt * per, sizeof *ms);
	size_t *owner = calloc((size_t)nt * per, sizeof *owner);
	size_t *par = calloc((size_t)nt * per, sizeof *par);
	double *val = calloc((size_t)nt * per, sizeof *val);
	if (!ms || !owner || !par || !val)
		goto out;
	size_t nm = 0;
	for (size_t i = 0; i < nt; i++) {
		out[i] = (term){.d = tab[i]};
		if (used[i])
			continue;
		for (size_t k = 0; k < tab[i]->n_params; k++) {
			const plant_ext_param *p = &tab[i]->params[k];
			char nmb[96];
			pname(tab[i], k, nmb, sizeof nmb);
			if (p->smooth == PLANT_EXT_SMOOTH) {
				ms[nm] = *cur;
				double v0 = current(x, cur, nmb, p->neutral);
				model_set(&ms[nm], nmb, v0 + fd_step(p, v0));
				owner[nm] = i, par[nm] = k, val[nm] = fd_step(p, v0);
				nm++;
			} else {
				double g[GRID_T];
				size_t ng = grid_about(p, current(x, cur, nmb, p->neutral), g);
				for (size_t q = 0; q < ng; q++) {
					ms[nm] = *cur;
					model_set(&ms[nm], nmb, g[q]);
					owner[nm] = i, par[nm] = k, val[nm] = g[q];
					nm++;
				}
			}
		}
	}
	double **pred = calloc(nm + 1, sizeof *pred);
	int *rc = calloc(nm + 1, sizeof *rc);
	for (size_t j = 0; pred && j < nm; j++)
		pred[j] = malloc(x->n_obs * sizeof **pred);
	if (!pred || !rc)
		goto out2;
	run_batch(x, ms, nm, pred, rc);
	double ss0 = 0;
	for (size_t i = 0; i < x->n_obs; i++)
		ss0 += r0[i] * r0[i];
	double *rtmp = malloc(x->n_obs * sizeof *rtmp);
	for (size_t i = 0; i < nt; i++) {
		if (used[i])
			continue;
		term *t = &out[i];
		double *J[HIL_EXPLAIN_MAX_PARAMS] = {0};
		int cand[HIL_EXPLAIN_MAX_PARAMS];
		size_t nc = 0;
		double best_grid = 0;
		int grid_par = -1, ns_par = -1;
		double grid_val = 0;
		double gv[GRID_T + 24], gr[GRID_T + 24];
		int gm[GRID_T + 24];
		size_t ng = 0;
		for (size_t j = 0; j < nm; j++) {
			if (owner[j] != i)
				continue;
			const plant_ext_param *p = &tab[i]->params[par[j]];
			if (p->smooth == PLANT_EXT_SMOOTH) {
				double *col = malloc(x->n_obs * sizeof *col), nrm = 0;
				for (size_t q = 0; q < x->n_obs; q++) {
					double v = rc[j] ? 0 : -(pred[j][q] - (x->y[q] - r0[q] / x->w[q])) * x->w[q] / val[j];
					col[q] = isfinite(v) ? v : 0;
					nrm += col[q] * col[q];
				}
				if (nrm > 1e-9) {
					J[par[j]] = col;
					cand[nc++] = (int)par[j];
				} else {
					free(col);
				}
			} else if (!rc[j] && rtmp) {
				double red = ss0 - resid(x, pred[j], rtmp, NULL);
				if (ns_par < 0 || ns_par == (int)par[j]) {
					ns_par = (int)par[j];
					gv[ng] = val[j], gr[ng] = red, gm[ng++] = moved(x, pred[j], r0);
					if (t->ng < RG_MAX) {
						t->gv[t->ng] = val[j];
						block_sse(x, pred[j], t->gbs[t->ng++]);
					}
				}
				if (red > best_grid)
					best_grid = red, grid_par = (int)par[j], grid_val = val[j];
			}
		}
		if (ns_par >= 0 && rtmp)
			refine(x, cur, r0, ss0, tab[i], (size_t)ns_par, gv, gr, gm, ng, &best_grid, &grid_par,
			       &grid_val, rtmp, t);
		/* forward selection of the smooth parameters */
		int sel[HIL_EXPLAIN_MAX_PARAMS];
		size_t ns = 0;
		double red = 0;
		double first = 0;
		while (ns < 3) {
			double best = red + fmax(min_col, 0.05 * first);
			int pick = -1;
			for (size_t a = 0; a < nc; a++) {
				int taken = 0;
				for (size_t b = 0; b < ns; b++)
					taken |= sel[b] == cand[a];
				if (taken)
					continue;
				sel[ns] = cand[a];
				double dl[HIL_EXPLAIN_MAX_PARAMS] = {0};
				double v = gn_reduction(x, J, sel, ns + 1, r0, dl);
				int ok = 1;
				for (size_t b = 0; b <= ns; b++)
				{
					char nb2[96];
					pname(tab[i], (size_t)sel[b], nb2, sizeof nb2);
					ok &= feasible(&tab[i]->params[sel[b]],
						       current(x, cur, nb2, tab[i]->params[sel[b]].neutral), dl[b]);
				}
				if (ok && v > best)
					best = v, pick = cand[a];
			}
			if (pick < 0)
				break;
			sel[ns++] = pick, red = best;
			if (ns == 1)
				first = best;
		}
		/* start the fit at the Gauss-Newton step (clamped to the range), not
		 * at the current value: a term can be singular at its neutral (a
		 * wake memory of time constant 0 is no wake at all) */
		double step[HIL_EXPLAIN_MAX_PARAMS] = {0};
		if (ns)
			gn_reduction(x, J, sel, ns, r0, step);
		for (size_t b = 0; b < ns; b++) {
			const plant_ext_param *p = &tab[i]->params[sel[b]];
			t->pi[t->np] = sel[b];
			char nb2[96];
			pname(tab[i], (size_t)sel[b], nb2, sizeof nb2);
			t->value0[t->np] = current(x, cur, nb2, p->neutral);
			double st = t->value0[t->np] + step[b];
			t->start[t->np] = isfinite(st) ? fmin(p->hi, fmax(p->lo, st)) : t->value0[t->np];
			t->np++;
		}
		if (grid_par >= 0) {
			char nb2[96];
			pname(tab[i], (size_t)grid_par, nb2, sizeof nb2);
			t->pi[t->np] = grid_par;
			t->value0[t->np] = current(x, cur, nb2, tab[i]->params[grid_par].neutral);
			t->start[t->np++] = grid_val;
		}
		t->score = red + best_grid;
		for (size_t k = 0; k < HIL_EXPLAIN_MAX_PARAMS; k++)
			free(J[k]);
	}
	free(rtmp);
out2:
	for (size_t j = 0; pred && j < nm; j++)
		free(pred[j]);
	free(pred), free(rc);
out:
	free(ms), free(owner), free(par), free(val);
}

static double to_unit(const plant_ext_param *p, double v)
{
	return (v - p->lo) / (p->hi - p->lo);
}

static double from_unit(const plant_ext_param *p, double z)
{
	return p->lo + (p->hi - p->lo) * clamp01(z);
}

/* The point of least total SSE among n (per-block SSE in bs). */
static size_t best_point(double (*bs)[MAX_BLOCKS], size_t n, size_t nb)
{
	size_t best = 0;
	double bsum = INFINITY;
	for (size_t i = 0; i < n; i++) {
		double s = 0;
		for (size_t b = 0; b < nb; b++)
			s += bs[i][b];
		if (s < bsum)
			bsum = s, best = i;
	}
	return best;
}

/* A term of one non-smooth parameter: refined grids instead of derivatives.
 * Every point's per-block SSE is kept, so the fold fits (the best point on
 * the training blocks) cost no further simulation. */
static void grid_fit(ctx *x, const model *cur, const term *t, double *z, double *sdz, double *sse_ext,
		     double infl)
{
	const plant_ext_param *p = &t->d->params[t->pi[0]];
	char nm[96];
	pname(t->d, (size_t)t->pi[0], nm, sizeof nm);
	static __thread double v[RG_MAX], bs[RG_MAX][MAX_BLOCKS];
	size_t n = 0, nb = x->n_blocks;
	int passes = 3;
	if (t->ng) {   /* the points the score evaluated: refine once more */
		n = t->ng, passes = 1;
		memcpy(v, t->gv, n * sizeof *v);
		memcpy(bs, t->gbs, n * sizeof bs[0]);
	}
	model *ms = malloc(8 * sizeof *ms);
	double *pred[8];
	int rc[8];
	for (int i = 0; i < 8; i++)
		pred[i] = malloc(x->n_obs * sizeof(double));
	/* the coarse grid, when the score left none; a screen's value
	 * confirmed: that point and its neighbours (10 and 25 % either side),
	 * refined once (a delay: its lattice alone, below) */
	if (t->confirm) {
		static const double f[4] = {0.75, 0.9, 1.1, 1.25};
		v[n++] = t->start[0];
		for (int i = 0; p->smooth != PLANT_EXT_DELAY && i < 4; i++) {
			double vv = fmin(p->hi, fmax(p->lo, t->start[0] * f[i]));
			if (vv != t->start[0])
				v[n++] = vv;
		}
		passes = p->smooth == PLANT_EXT_DELAY ? 0 : 1;
	} else if (!n) {
		n = grid(p, v);
		v[n++] = t->start[0];
	}
	for (size_t done = t->ng ? n : 0; done < n;) {
		size_t k = n - done < 8 ? n - done : 8;   /* batches of up to 8 */
		for (size_t i = 0; i < k; i++) {
			ms[i] = *cur;
			model_set(&ms[i], nm, v[done + i]);
		}
		run_batch(x, ms, k, pred, rc);
		for (size_t i = 0; i < k; i++)
			block_sse(x, pred[i], bs[done + i]);
		done += k;
	}
	/* refine around the best point */
	for (int it = 0; it < passes && n + 6 <= RG_MAX; it++) {
		size_t best = best_point(bs, n, nb);
		double lo = p->lo, hi = p->hi;
		for (size_t i = 0; i < n; i++) {
			if (v[i] < v[best] && v[i] > lo)
				lo = v[i];
			if (v[i] > v[best] && v[i] < hi)
				hi = v[i];
		}
		for (size_t i = 0; i < 6; i++) {
			ms[i] = *cur;
			v[n + i] = lo + (hi - lo) * (double)(i + 1) / 7.0;
			model_set(&ms[i], nm, v[n + i]);
		}
		run_batch(x, ms, 6, pred, rc);
		for (size_t i = 0; i < 6; i++)
			block_sse(x, pred[i], bs[n + i]);
		n += 6;
	}
	/* a transport delay: its cost has narrow wells (a shift by whole ticks
	 * moves the inputs as one, a fraction of a tick blends two commands), so
	 * a quarter-tick lattice over 3 ticks either side of the best point, then
	 * an eighth and a sixteenth of a tick around the best of it */
	if (p->smooth == PLANT_EXT_DELAY && x->dt > 0) {
		double off[2][24];
		int n_off[2] = {24, 4};
		for (int j = 0; j < 12; j++)
			off[0][j] = (j - 12) / 4.0, off[0][12 + j] = (j + 1) / 4.0;
		if (t->confirm) {   /* a screen's delay: half a tick either side */
			off[0][0] = -0.5, off[0][1] = -0.25, off[0][2] = 0.25, off[0][3] = 0.5;
			n_off[0] = 4;
		}
		off[1][0] = -0.125, off[1][1] = -0.0625, off[1][2] = 0.0625, off[1][3] = 0.125;
		for (int pass = 0; pass < 2; pass++) {
			double c = v[best_point(bs, n, nb)];
			for (int j0 = 0; j0 < n_off[pass]; j0 += 8) {   /* batches of up to 8 */
				size_t k = 0;
				for (int j = j0; j < n_off[pass] && j < j0 + 8 && n + k < RG_MAX; j++) {
					double vv = c + off[pass][j] * x->dt;
					if (vv <= p->lo || vv > p->hi)
						continue;
					ms[k] = *cur;
					v[n + k] = vv;
					model_set(&ms[k], nm, vv);
					k++;
				}
				run_batch(x, ms, k, pred, rc);
				for (size_t i = 0; i < k; i++)
					block_sse(x, pred[i], bs[n + i]);
				n += k;
			}
		}
	}
	size_t bf = 0, ba = 0, bb = 0;
	double sf = INFINITY, sa = INFINITY, sb = INFINITY;
	for (size_t i = 0; i < n; i++) {
		double f = 0, a = 0, b2 = 0;
		for (size_t b = 0; b < nb; b++) {
			f += bs[i][b];
			if (b % 2 == 0)
				a += bs[i][b];
			else
				b2 += bs[i][b];
		}
		if (f < sf)
			sf = f, bf = i;
		if (a < sa)
			sa = a, ba = i;   /* fold A: trained on the even blocks */
		if (b2 < sb)
			sb = b2, bb = i;  /* fold B: on the odd ones */
	}
	for (size_t b = 0; b < nb; b++)
		sse_ext[b] = b % 2 == 0 ? bs[bb][b] : bs[ba][b];
	z[0] = to_unit(p, v[bf]);
	/* standard error from the nearest points on either side (Delta SSE = 1) */
	double sd = INFINITY;
	for (size_t i = 0; i < n; i++) {
		double f = 0;
		for (size_t b = 0; b < nb; b++)
			f += bs[i][b];
		double d = fabs(v[i] - v[bf]), rise = f - sf;
		if (d > 0 && rise > 0) {
			double s = d / sqrt(rise) * sqrt(infl);
			if (s < sd)
				sd = s;
		}
	}
	sdz[0] = isfinite(sd) ? sd / (p->hi - p->lo) : NAN;
	for (int i = 0; i < 8; i++)
		free(pred[i]);
	free(ms);
}

/* A fold's fit on a thread of its own. */
typedef struct foldjob {
	ctx *x;
	const model *cur;
	const term *t;
	const unsigned char *mask;
	double *z;
} foldjob;

static void *fold_thread(void *arg)
{
	foldjob *j = arg;
	fit(j->x, j->cur, j->t, j->mask, j->z, 5, NULL, 1);
	return NULL;
}

/* Fit t on all data and by fold; held-out per-block SSE of the extended model.
 * z gets the all-data fit, sdz its standard errors. */
static void cross_validate(ctx *x, const model *cur, const term *t, double *z, double *sdz,
			   double *sse_ext, double infl)
{
	if (t->np == 1 && t->d->params[t->pi[0]].smooth != PLANT_EXT_SMOOTH) {
		grid_fit(x, cur, t, z, sdz, sse_ext, infl);
		return;
	}
	size_t nb = x->n_blocks;
	unsigned char even[MAX_BLOCKS], odd[MAX_BLOCKS];
	for (size_t b = 0; b < nb; b++)
		even[b] = (b % 2) == 0, odd[b] = (b % 2) == 1;
	for (size_t k = 0; k < t->np; k++)
		z[k] = to_unit(&t->d->params[t->pi[k]], t->start[k]);
	fit(x, cur, t, NULL, z, 20, sdz, infl);
	/* A non-smooth parameter's start comes from a grid with the others held
	 * where the current model has them, so a change of a smooth one can be
	 * taken up by it (robot B's wake entrainment at 0.73 against the
	 * configured 0.95, from a CAN log: the fit ended at a time constant of
	 * 4.25 s with the entrainment unchanged, 1.10 x the noise on all the
	 * data, where the truth leaves 0.99 x).  A second fit starts at the
	 * current model (there: 0.767 and 3.40 s, 0.99 x); the better of the
	 * two on all the data is kept. */
	int ns = 0;
	for (size_t k = 0; k < t->np; k++)
		ns |= t->d->params[t->pi[k]].smooth != PLANT_EXT_SMOOTH;
	if (ns && t->np > 1 && !t->confirm) {   /* a screen's fit made that choice */
		double z2[HIL_EXPLAIN_MAX_PARAMS], sd2[HIL_EXPLAIN_MAX_PARAMS];
		for (size_t k = 0; k < t->np; k++)
			z2[k] = to_unit(&t->d->params[t->pi[k]], t->value0[k]);
		fit(x, cur, t, NULL, z2, 20, sd2, infl);
		model m2[2];
		fitp f2 = {.x = x, .base = cur, .t = t};
		term_model(&f2, z, &m2[0]);
		term_model(&f2, z2, &m2[1]);
		double *p2[2] = {malloc(x->n_obs * sizeof(double)), malloc(x->n_obs * sizeof(double))};
		int rc2[2] = {1, 1};
		if (p2[0] && p2[1])
			run_batch(x, m2, 2, p2, rc2);
		if (!rc2[0] && !rc2[1] && resid(x, p2[1], NULL, NULL) < resid(x, p2[0], NULL, NULL)) {
			memcpy(z, z2, t->np * sizeof *z);
			memcpy(sdz, sd2, t->np * sizeof *sdz);
		}
		free(p2[0]), free(p2[1]);
	}
	double za[HIL_EXPLAIN_MAX_PARAMS], zb[HIL_EXPLAIN_MAX_PARAMS];
	memcpy(za, z, t->np * sizeof *z);
	memcpy(zb, z, t->np * sizeof *z);
	/* the two folds' fits side by side (each its own alone) */
	foldjob fj = {.x = x, .cur = cur, .t = t, .mask = odd, .z = zb};
	pthread_t fth;
	int fon = !pthread_create(&fth, NULL, fold_thread, &fj);
	fit(x, cur, t, even, za, 5, NULL, 1);
	if (fon)
		pthread_join(fth, NULL);
	else
		fold_thread(&fj);
	model m[2];
	fitp f = {.x = x, .base = cur, .t = t};
	term_model(&f, za, &m[0]);
	term_model(&f, zb, &m[1]);
	double *pred[2] = {malloc(x->n_obs * sizeof(double)), malloc(x->n_obs * sizeof(double))};
	int rc[2];
	run_batch(x, m, 2, pred, rc);
	double sa[MAX_BLOCKS], sb[MAX_BLOCKS];
	block_sse(x, pred[0], sa);
	block_sse(x, pred[1], sb);
	for (size_t b = 0; b < nb; b++)
		sse_ext[b] = even[b] ? sb[b] : sa[b];   /* each block from the fold that did not see it */
	free(pred[0]), free(pred[1]);
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void per_channel(const ctx *x, const double *pred, double *ss, size_t *cnt, size_t nch)
{
	for (size_t c = 0; c < nch; c++)
		ss[c] = 0, cnt[c] = 0;
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		ss[x->chan[i]] += isfinite(e) ? e * e : 1e12;
		cnt[x->chan[i]]++;
	}
}

/* Each channel's RMS / noise under pred and the limit above which its
 * residual is more than noise: fixed when limit_fixed > 0, else
 * 1 + max(0.15, 5 SE), SE the standard error of an RMS ratio of n samples
 * of AR(1) noise with the residual's own lag-1 correlation rho,
 * sqrt((1 + rho^2) / (2 n (1 - rho^2))). */
static void channel_limits(const ctx *x, const double *pred, size_t nch, double limit_fixed, double *ratio,
			   double *limit)
{
	double sum[128] = {0}, ss[128] = {0}, s1[128] = {0}, prev[128] = {0};
	size_t cnt[128] = {0};
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		sum[x->chan[i]] += isfinite(e) ? e : 1e6;
		cnt[x->chan[i]]++;
	}
	for (size_t c = 0; c < nch; c++)
		sum[c] = cnt[c] ? sum[c] / (double)cnt[c] : 0, cnt[c] = 0;
	double s0[128] = {0};
	for (size_t i = 0; i < x->n_obs; i++) {
		size_t c = x->chan[i];
		double e = (x->y[i] - pred[i]) * x->w[i];
		if (!isfinite(e))
			e = 1e6;
		ss[c] += e * e;
		double d = e - sum[c];
		s0[c] += d * d;
		if (cnt[c])
			s1[c] += d * prev[c];
		prev[c] = d;
		cnt[c]++;
	}
	for (size_t c = 0; c < nch; c++) {
		ratio[c] = cnt[c] ? sqrt(ss[c] / (double)cnt[c]) : 0;
		double rho = s0[c] > 0 ? s1[c] / s0[c] : 0;
		rho = fmin(0.95, fmax(0, rho));
		double se = cnt[c] ? sqrt((1 + rho * rho) / (2.0 * (double)cnt[c] * (1 - rho * rho))) : 1;
		limit[c] = limit_fixed > 0 ? limit_fixed : 1 + fmax(0.15, 5 * se);
	}
}

/* In closed loop the controller answers the sensor noise it sees, so even a
 * right model leaves more than the sensor noise on the channels the loop
 * drives (a motor's current follows the voltage the noisy encoder asked
 * for).  That floor is measured: the base model in closed loop with the
 * plant's noise on, LOOP_MC seeds, against the same without noise; a
 * channel whose expected residual exceeds its sensor noise is weighed by
 * the larger figure (r->ch[].loop_floor, the ratio). */
#define LOOP_MC 4
static int loop_floor(ctx *x, hil_explain_result *r)
{
	model *m = calloc(LOOP_MC + 1, sizeof *m);
	double *pred[LOOP_MC + 1] = {0};
	int rc[LOOP_MC + 1], ok = m != NULL;
	for (int i = 0; ok && i <= LOOP_MC; i++)
		ok = (pred[i] = malloc(x->n_obs * sizeof(double))) != NULL;
	if (ok) {
		for (int i = 0; i < LOOP_MC; i++)
			m[i].noisy = i + 1;
		run_batch(x, m, LOOP_MC + 1, pred, rc);
		for (int i = 0; i <= LOOP_MC; i++)
			ok &= !rc[i];
	}
	if (ok) {
		double ss[128] = {0};
		size_t cnt[128] = {0};
		for (int k = 0; k < LOOP_MC; k++)
			for (size_t i = 0; i < x->n_obs; i++) {
				double e = (pred[k][i] - pred[LOOP_MC][i]) * x->w[i];
				ss[x->chan[i]] += e * e, cnt[x->chan[i]]++;
			}
		for (size_t c = 0; c < r->n_ch; c++) {
			double rho = cnt[c] ? sqrt(ss[c] / (double)cnt[c]) : 1;
			r->ch[c].loop_floor = rho;
			if (rho > 1)
				r->ch[c].sigma *= rho;
		}
		for (size_t i = 0; i < x->n_obs; i++)
			if (r->ch[x->chan[i]].loop_floor > 1)
				x->w[i] /= r->ch[x->chan[i]].loop_floor;
	}
	for (int i = 0; i <= LOOP_MC; i++)
		free(pred[i]);
	free(m);
	return ok ? 0 : -1;
}

/* A record that starts mid-run carries states no port measures (the fish's
 * near wake).  They are fitted on the base model (GSL LM, all data) as part
 * of the initial state, before anything is scored, and listed with it; and
 * fitted again from there each time a term joins the model (`again`): a
 * gyro's bias first taken for a fluid already turning must not leave that
 * fluid turning once the bias is in. */
static void fit_hidden(ctx *x, model *cur, hil_explain_result *r, const hil_explain_opts *o, int again)
{
	const plant_ext_desc *hd = x->ops->hidden_state;
	term t;
	memset(&t, 0, sizeof t);
	t.d = hd;
	t.np = hd->n_params < HIL_EXPLAIN_MAX_PARAMS ? hd->n_params : HIL_EXPLAIN_MAX_PARAMS;
	double z[HIL_EXPLAIN_MAX_PARAMS], sd[HIL_EXPLAIN_MAX_PARAMS];
	size_t first = r->n_init;   /* where this state's entries are listed */
	for (size_t k = 0; k < t.np; k++) {
		char nm[96];
		double v0 = hd->params[k].neutral;
		pname(hd, k, nm, sizeof nm);
		for (size_t i = 0; again && i < r->n_init; i++)
			if (!strcmp(r->init_port[i], nm)) {
				v0 = r->init_v[i];
				if (i < first)
					first = i;
			}
		t.pi[k] = (int)k;
		t.start[k] = t.value0[k] = v0;
		z[k] = to_unit(&hd->params[k], v0);
	}
	fit(x, cur, &t, NULL, z, 20, sd, 1);
	for (size_t k = 0; k < t.np; k++) {
		char nm[96];
		double v = from_unit(&hd->params[k], z[k]);
		pname(hd, k, nm, sizeof nm);
		model_set(cur, nm, v);
		if (again) {
			for (size_t i = first; i < r->n_init; i++)
				if (!strcmp(r->init_port[i], nm))
					r->init_v[i] = v;
			if (o->progress)
				fprintf(o->progress, "explain: the unmeasured initial state %s = %.4g %s (fitted "
						    "again with the accepted terms)\n", nm, v, hd->params[k].unit);
			continue;
		}
		if (r->n_init < HIL_EXPLAIN_MAX_INIT) {
			snprintf(r->init_port[r->n_init], sizeof r->init_port[0], "%.63s", nm);
			r->init_v[r->n_init++] = v;
		}
		if (o->progress)
			fprintf(o->progress, "explain: the unmeasured initial state %s = %.4g %s (fitted)\n", nm, v,
				hd->params[k].unit);
	}
}

/* A plant whose state jumps (the fish's hinges arriving at their stops: the
 * rates change within a step) makes a reading sampled next to the jump say
 * mostly on which side of the sample's tick the jump fell.  A replay whose
 * impact comes a tick before or after the record's leaves the whole jump in
 * that one sample: on a 4 s record of robot C, one sample of 0.3 rad/s
 * against a tail gyro's noise of 0.004 rad/s doubled the channel's RMS and
 * left a right fit unexplained.  The samples within IMPACT_S of a jump are
 * left out of every comparison, the jumps those of the models in m: for an
 * analysis the base model's, and each model's that accepts a term (the
 * samples left so far compared again under the new set; along, a per-sample
 * array such as the base model's prediction, is compacted with them); for a
 * visibility the base and the extended model's.  Counted in r.  0, or -1
 * when a model failed or the jumps would leave less than half the samples
 * (nothing left out then: such a record is compared whole). */
#define IMPACT_S 0.002
static int leave_out_impacts(ctx *x, const model *m, size_t nm, hil_explain_result *r, double *along)
{
	if (!x->ops->events || !x->n_obs)
		return 0;
	unsigned char *mark = calloc(x->n_ticks + 2, 1);
	double *pred = malloc(x->n_obs * sizeof *pred);
	x->ev_tick = malloc((x->n_ticks + 1) * sizeof *x->ev_tick);
	int rc = mark && pred && x->ev_tick ? 0 : -1;
	long w = lround(IMPACT_S / x->dt);
	if (w < 1)
		w = 1;
	for (size_t q = 0; !rc && q < nm; q++) {
		x->n_ev = 0;
		if (simulate(x, &m[q], pred)) {
			rc = -1;
			break;
		}
		/* a jump in step k shows from tick k + 1 on: a replay up to w
		 * steps off it differs at ticks k + 1 - w .. k + w */
		for (size_t e = 0; e < x->n_ev; e++) {
			long k = (long)x->ev_tick[e];
			for (long t = k + 1 - w; t <= k + w; t++)
				if (t >= 0 && (size_t)t <= x->n_ticks)
					mark[t] = 1;
		}
		if (q == 0 && !r->n_impacts)
			r->n_impacts = x->n_ev;
	}
	size_t n = 0;
	for (size_t i = 0; !rc && i < x->n_obs; i++)
		n += !mark[x->tick[i]];
	if (!rc && 2 * n < x->n_obs)
		rc = -1;
	n = 0;
	for (size_t i = 0; !rc && i < x->n_obs; i++) {
		if (mark[x->tick[i]]) {
			r->ch[x->chan[i]].n--, r->n_left_out++;
			continue;
		}
		x->tick[n] = x->tick[i], x->port[n] = x->port[i], x->chan[n] = x->chan[i];
		x->block[n] = x->block[i], x->y[n] = x->y[i], x->w[n] = x->w[i];
		if (along)
			along[n] = along[i];
		n++;
	}
	if (!rc) {
		x->n_obs = n;
		r->impact_window_s = (double)w * x->dt;
	}
	free(mark), free(pred), free(x->ev_tick);
	x->ev_tick = NULL, x->n_ev = 0;
	return rc;
}

/* The commands at each tick (x->u), and where they are missing and a
 * controller is given, the closed loop set up. */
static int replay_setup(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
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

/* Fit candidate t (cross-validated) and fill cd: its held-out error against
 * the current model's per-block error bse_base, the sign-flip p-value, the
 * fitted values (z, sdz: unit scale). */
static void fit_candidate(ctx *x, const model *cur, const term *t, double infl, const double *bse_base,
			  int round, const hil_explain_opts *o, hil_explain_cand *cd, double *z, double *sdz)
{
	double sse_ext[MAX_BLOCKS];
	double tf0 = now_s();
	size_t nf0 = x->n_sims;
	snprintf(cd->term, sizeof cd->term, "%s", t->d->name);
	cd->round = round, cd->score = t->score, cd->p_value = 1;
	cross_validate(x, cur, t, z, sdz, sse_ext, infl);
	if (o->progress)
		fprintf(o->progress, "explain: round %d: fitted %s: %zu simulations in %.1f s\n", round,
			t->d->name, x->n_sims - nf0, now_s() - tf0);
	double dlt[MAX_BLOCKS], sb = 0, se = 0;
	for (size_t b = 0; b < x->n_blocks; b++)
		dlt[b] = bse_base[b] - sse_ext[b], sb += bse_base[b], se += sse_ext[b];
	cd->fitted = 1;
	cd->sse_base = sb, cd->sse_ext = se;
	cd->gain = sb > 0 ? 1 - se / sb : 0;
	cd->p_value = signflip_p(dlt, x->n_blocks);
	cd->n_params = t->np;
	for (size_t k = 0; k < t->np; k++) {
		const plant_ext_param *p = &t->d->params[t->pi[k]];
		pname(t->d, (size_t)t->pi[k], cd->p[k].name, sizeof cd->p[k].name);
		snprintf(cd->p[k].unit, sizeof cd->p[k].unit, "%s", p->unit);
		cd->p[k].value = from_unit(p, z[k]);
		cd->p[k].sd = sdz[k] * (p->hi - p->lo);
	}
}

/* One candidate's fit, run on a thread of its own. */
typedef struct fitjob {
	ctx *x;
	const model *cur;
	const term *t;
	double infl;
	const double *bse_base;
	int round;
	const hil_explain_opts *o;
	hil_explain_cand *cd;
	size_t term_i, cand_i;
	double z[HIL_EXPLAIN_MAX_PARAMS], sdz[HIL_EXPLAIN_MAX_PARAMS];
} fitjob;

static void *fit_thread(void *arg)
{
	fitjob *j = arg;
	fit_candidate(j->x, j->cur, j->t, j->infl, j->bse_base, j->round, j->o, j->cd, j->z, j->sdz);
	return NULL;
}

/* The jobs side by side; each one's answer is its own alone. */
static void run_fits(fitjob *jobs, size_t n)
{
	pthread_t th[HIL_EXPLAIN_MAX_CANDS];
	int on[HIL_EXPLAIN_MAX_CANDS] = {0};
	for (size_t j = 1; j < n; j++)
		on[j] = !pthread_create(&th[j], NULL, fit_thread, &jobs[j]);
	if (n)
		fit_thread(&jobs[0]);
	for (size_t j = 1; j < n; j++) {
		if (on[j])
			pthread_join(th[j], NULL);
		else
			fit_thread(&jobs[j]);   /* no thread to be had: here, after the others */
	}
}

/* The screen of a long record: the whole analysis on its first screen_s
 * seconds (NULL when it failed); r notes the window and its cost. */
static hil_explain_result *screen(const hil_config *c, const hil_data *d, const hil_explain_opts *o,
				  hil_explain_result *r)
{
	hil_explain_opts so = *o;
	so.screen_s = 0, so.duration_s = o->screen_s, so.progress = NULL;
	hil_explain_result *pre = calloc(1, sizeof *pre);
	char err[256];
	if (o->progress)
		fprintf(o->progress, "explain: screening the first %g s of %.1f s\n", o->screen_s, r->span_s);
	if (!pre || hil_explain_run(c, d, &so, pre, err, sizeof err)) {
		free(pre);
		if (o->progress)
			fprintf(o->progress, "explain: the screen failed: the record is searched whole\n");
		return NULL;
	}
	r->screen_s = o->screen_s, r->screen_sims = pre->n_sims, r->screen_seconds = pre->seconds;
	for (size_t i = 0; i < pre->n_eff && r->n_screened < HIL_EXPLAIN_MAX_EFFECTS; i++)
		snprintf(r->screened[r->n_screened++], sizeof r->screened[0], "%s", pre->eff[i].term);
	if (o->progress) {
		fprintf(o->progress, "explain: the first %g s: %s", o->screen_s,
			pre->n_eff ? "" : "no term accepted");
		for (size_t i = 0; i < pre->n_eff; i++)
			fprintf(o->progress, "%s%s", i ? ", " : "", pre->eff[i].term);
		fprintf(o->progress, " (%zu simulations in %.1f s)\n", pre->n_sims, pre->seconds);
	}
	return pre;
}

int hil_explain_run(const hil_config *c, const hil_data *d, const hil_explain_opts *oin,
		    hil_explain_result *r, char *err, size_t errn)
{
	hil_explain_opts o;
	if (oin)
		o = *oin;
	else
		hil_explain_opts_default(&o);
	double t_start = now_s();
	memset(r, 0, sizeof *r);
	gsl_set_error_handler_off();   /* every GSL status is checked here: never abort */
	if (o.n_blocks < 4 || o.n_blocks > MAX_BLOCKS || o.n_blocks % 2) {
		snprintf(err, errn, "blocks: %d: expected an even number from 4 to %d", o.n_blocks, MAX_BLOCKS);
		return -EINVAL;
	}
	if (!c->ops->noise_sd || c->ops->n_out > 128 || c->ops->n_in > 128) {
		snprintf(err, errn, "plant %s declares no measurement noise", c->ops->name);
		return -EINVAL;
	}
	ctx x = {.c = c, .ops = c->ops, .dt = 1.0 / c->rate_hz, .n_in = c->ops->n_in,
		 .n_blocks = (size_t)o.n_blocks, .threads = o.threads < 1 ? 1 : o.threads,
		 .slots_free = o.threads < 1 ? 1 : o.threads};
	pthread_mutex_init(&x.mu, NULL);
	pthread_cond_init(&x.slot_cv, NULL);
	int rc = replay_setup(&x, d, &o, r, err, errn);
	double *pred0 = NULL, *predc = NULL, *r0 = NULL;
	hil_explain_result *pre = NULL;   /* a long record's screen */
	size_t n_conf = 0;                /* its effects tried here */
	if (rc)
		goto out;
	r->t0_s = x.t0, r->dt_s = x.dt, r->n_ticks = x.n_ticks, r->span_s = (double)x.n_ticks * x.dt;
	if ((rc = observe(&x, d, &o, r, err, errn)))
		goto out;
	{
		model base = {0};
		leave_out_impacts(&x, &base, 1, r, NULL);   /* a failing base model is reported below */
	}
	r->n_obs = x.n_obs;
	progress(&o, "explain: %s", "", 0);
	if (o.progress)
		fprintf(o.progress, "%zu samples on %zu channels, %.1f s at %.0f Hz\n", x.n_obs, r->n_ch,
			r->span_s, c->rate_hz);
	rc = -ENOMEM;
	pred0 = malloc(x.n_obs * sizeof *pred0), predc = malloc(x.n_obs * sizeof *predc);
	r0 = malloc(x.n_obs * sizeof *r0);
	if (!pred0 || !predc || !r0)
		goto out;
	model cur = {0};
	if (x.closed && o.progress)
		fprintf(o.progress, "explain: commands missing on %zu input ports (%zu port-ticks): "
			"the loop closed through %s\n", r->n_ports_filled, r->n_missing, r->ctrl_name);
	if (x.closed && loop_floor(&x, r)) {
		snprintf(err, errn, "the base model failed in closed loop with the plant's noise on");
		rc = -EINVAL;
		goto out;
	}
	if (x.n_init && c->ops->hidden_state && c->ops->set_hidden)
		fit_hidden(&x, &cur, r, &o, 0);
	if (simulate_u(&x, &cur, pred0, x.ub)) {
		snprintf(err, errn, "the base model failed on the recorded commands");
		rc = -EINVAL;
		goto out;
	}
	memcpy(predc, pred0, x.n_obs * sizeof *predc);
	diagnose(&x, r, pred0);
	const plant_ext_desc *tab[HIL_EXPLAIN_MAX_CANDS];
	size_t nt = table(&x, &o, tab);
	int used[HIL_EXPLAIN_MAX_CANDS] = {0};
	term terms[HIL_EXPLAIN_MAX_CANDS];
	for (int round = 1; round <= o.max_effects && r->n_eff < HIL_EXPLAIN_MAX_EFFECTS; round++) {
		double ss_cur = resid(&x, predc, r0, NULL);
		double bse_base[MAX_BLOCKS];
		block_sse(&x, predc, bse_base);
		double rho = lag1(r0, x.n_obs);
		double infl = rho > 0 ? (1 + rho) / (1 - rho) : 1;
		{   /* every channel at its noise: nothing (left) to explain; in round 1
		     * the base model already fits, and a term that would still pass
		     * the null there is the null's own alpha, not an effect */
			double rat[128], lim[128];
			channel_limits(&x, predc, r->n_ch, o.unexplained, rat, lim);
			int settled = 1;
			for (size_t ch = 0; ch < r->n_ch; ch++)
				settled &= rat[ch] <= fmin(lim[ch], o.settled);
			if (settled) {
				if (o.progress)
					fprintf(o.progress, "explain: round %d: every channel at its noise%s: done\n", round,
						round == 1 ? " under the base model" : "");
				break;
			}
		}
		int best = -1;
		double best_gain = 0, best_z[HIL_EXPLAIN_MAX_PARAMS], best_sd[HIL_EXPLAIN_MAX_PARAMS];
		size_t best_cand = 0;
		/* a long record: its first screen_s seconds analysed first, and what
		 * that accepted confirmed here, one term a round, before any term is
		 * scored on the whole record */
		if (round == 1 && o.screen_s > 0 && r->span_s > 2 * o.screen_s)
			pre = screen(c, d, &o, r);
		while (best < 0 && pre && n_conf < pre->n_eff && r->n_cand < HIL_EXPLAIN_MAX_CANDS) {
			const hil_explain_effect *se = &pre->eff[n_conf++];
			size_t i = 0;
			while (i < nt && (used[i] || strcmp(tab[i]->name, se->term)))
				i++;
			if (i == nt)
				continue;
			term *t = &terms[i];
			memset(t, 0, sizeof *t);
			t->d = tab[i], t->confirm = 1;
			for (size_t k = 0; k < se->n_params && t->np < HIL_EXPLAIN_MAX_PARAMS; k++)
				for (size_t q = 0; q < tab[i]->n_params; q++) {
					char nb[96];
					pname(tab[i], q, nb, sizeof nb);
					if (strcmp(nb, se->p[k].name))
						continue;
					t->pi[t->np] = (int)q;
					t->value0[t->np] = current(&x, &cur, nb, tab[i]->params[q].neutral);
					t->start[t->np++] = se->p[k].value;
				}
			for (size_t a = 0; a < pre->n_cand; a++)
				if (pre->cand[a].accepted && !strcmp(pre->cand[a].term, se->term))
					t->score = pre->cand[a].score;
			if (!t->np)
				continue;
			if (o.progress)
				fprintf(o.progress, "explain: round %d: confirming %s (the first %g s' fit) on the "
						    "whole record\n", round, se->term, o.screen_s);
			hil_explain_cand *cd = &r->cand[r->n_cand++];
			double z[HIL_EXPLAIN_MAX_PARAMS], sdz[HIL_EXPLAIN_MAX_PARAMS];
			fit_candidate(&x, &cur, t, infl, bse_base, round, &o, cd, z, sdz);
			if (cd->p_value < o.alpha && cd->gain > o.min_gain) {
				best = (int)i, best_gain = cd->gain, best_cand = r->n_cand - 1;
				memcpy(best_z, z, sizeof z);
				memcpy(best_sd, sdz, sizeof sdz);
				r->n_confirmed++;
			} else {
				n_conf = pre->n_eff;   /* the record is searched whole from here */
				if (o.progress)
					fprintf(o.progress, "explain: round %d: %s not confirmed (held-out gain %.1f %%, "
							    "p = %.2g): the whole record is searched\n",
						round, se->term, 100 * cd->gain, cd->p_value);
			}
		}
		if (best < 0) {
		if (o.progress)
			fprintf(o.progress, "explain: round %d: residual RMS %.3f x noise; scoring %zu terms\n",
				round, sqrt(ss_cur / (double)x.n_obs), nt);
		double ts0 = now_s();
		size_t ns0 = x.n_sims;
		score_all(&x, &cur, r0, tab, nt, used, terms, o.min_score / 4);
		if (o.progress)
			fprintf(o.progress, "explain: round %d: scored: %zu simulations in %.1f s\n", round,
				x.n_sims - ns0, now_s() - ts0);
		/* rank: score, then name (so the table's order never decides a tie) */
		size_t idx[HIL_EXPLAIN_MAX_CANDS], ni = 0;
		for (size_t i = 0; i < nt; i++)
			if (!used[i])
				idx[ni++] = i;
		for (size_t a = 1; a < ni; a++)
			for (size_t b = a; b > 0; b--) {
				const term *p = &terms[idx[b - 1]], *q = &terms[idx[b]];
				if (q->score > p->score || (q->score == p->score && strcmp(q->d->name, p->d->name) < 0)) {
					size_t s = idx[b];
					idx[b] = idx[b - 1], idx[b - 1] = s;
				}
			}
		/* the top candidates' fits are independent of one another: they run
		 * side by side (their simulations share the context's slots), and
		 * are then compared in the ranking's order */
		fitjob jobs[HIL_EXPLAIN_MAX_CANDS];
		size_t nj = 0;
		for (size_t a = 0; a < ni && r->n_cand < HIL_EXPLAIN_MAX_CANDS; a++) {
			term *t = &terms[idx[a]];
			hil_explain_cand *cd = &r->cand[r->n_cand++];
			snprintf(cd->term, sizeof cd->term, "%s", t->d->name);
			cd->round = round, cd->score = t->score, cd->p_value = 1;
			if ((int)a >= o.top_k || t->score < o.min_score || !t->np)
				continue;
			if (o.progress)
				fprintf(o.progress, "explain: round %d: fitting %s (score %.0f)\n", round, t->d->name,
					t->score);
			jobs[nj++] = (fitjob){.x = &x, .cur = &cur, .t = t, .infl = infl, .bse_base = bse_base,
					      .round = round, .o = &o, .cd = cd, .term_i = idx[a],
					      .cand_i = r->n_cand - 1};
		}
		run_fits(jobs, nj);
		for (size_t j = 0; j < nj; j++) {
			const hil_explain_cand *cd = jobs[j].cd;
			if (cd->p_value < o.alpha && cd->gain > o.min_gain && cd->gain > best_gain) {
				best = (int)jobs[j].term_i, best_gain = cd->gain, best_cand = jobs[j].cand_i;
				memcpy(best_z, jobs[j].z, sizeof best_z);
				memcpy(best_sd, jobs[j].sdz, sizeof best_sd);
			}
		}
		}
		if (best < 0)
			break;
		hil_explain_cand *cd = &r->cand[best_cand];
		cd->accepted = 1;
		used[best] = 1;
		hil_explain_effect *e = &r->eff[r->n_eff++];
		memcpy(e->term, cd->term, sizeof e->term);
		snprintf(e->doc, sizeof e->doc, "%s", terms[best].d->doc);
		e->n_params = cd->n_params;
		memcpy(e->p, cd->p, sizeof e->p);
		e->rms_before = sqrt(cd->sse_base / (double)x.n_obs);
		e->rms_after = sqrt(cd->sse_ext / (double)x.n_obs);
		e->gain_pct = 100 * cd->gain;
		e->p_value = cd->p_value;
		for (size_t k = 0; k < e->n_params; k++)
			model_set(&cur, e->p[k].name, e->p[k].value);
		if (x.n_init && c->ops->hidden_state && c->ops->set_hidden)
			fit_hidden(&x, &cur, r, &o, 1);
		/* the new model's own impacts: compared from here on without them */
		leave_out_impacts(&x, &cur, 1, r, pred0);
		r->n_obs = x.n_obs;
		if (simulate(&x, &cur, predc))
			break;
		if (o.progress)
			fprintf(o.progress, "explain: round %d: accepted %s (held-out error -%.1f %%, p = %.2g)\n",
				round, e->term, e->gain_pct, e->p_value);
	}
	/* the verdict: is every channel back at its noise? */
	double ssb[128], ssf[128];
	size_t cnt[128];
	per_channel(&x, pred0, ssb, cnt, r->n_ch);
	per_channel(&x, predc, ssf, cnt, r->n_ch);
	double worst = 0, allb = 0, allf = 0, rat[128], lim[128];
	size_t worst_c = 0;
	channel_limits(&x, predc, r->n_ch, o.unexplained, rat, lim);
	for (size_t ch = 0; ch < r->n_ch; ch++) {
		hil_explain_chan *h = &r->ch[ch];
		h->ratio_base = cnt[ch] ? sqrt(ssb[ch] / (double)cnt[ch]) : 0;
		h->ratio_final = cnt[ch] ? sqrt(ssf[ch] / (double)cnt[ch]) : 0;
		h->limit = lim[ch];
		h->rms_base = h->ratio_base * h->sigma, h->rms_final = h->ratio_final * h->sigma;
		allb += ssb[ch], allf += ssf[ch];
		if (h->ratio_final / h->limit > worst)
			worst = h->ratio_final / h->limit, worst_c = ch;
	}
	r->rms_base = sqrt(allb / (double)x.n_obs), r->rms_final = sqrt(allf / (double)x.n_obs);
	if (worst > 1) {
		const hil_explain_chan *h = &r->ch[worst_c];
		r->verdict = HIL_EXPLAIN_UNEXPLAINED;
		snprintf(r->reason, sizeof r->reason,
			 "%s stays at %.2f x its noise after %s (its limit %.2f)", h->port, h->ratio_final,
			 r->n_eff ? "the accepted terms" : "the base model (no term of the library fits)",
			 h->limit);
	} else if (r->n_eff) {
		r->verdict = HIL_EXPLAIN_EFFECT;
		snprintf(r->reason, sizeof r->reason, "every channel back within its noise limit with %zu term(s)",
			 r->n_eff);
	} else {
		r->verdict = HIL_EXPLAIN_NONE;
		snprintf(r->reason, sizeof r->reason, "%s",
			 r->n_cand ? "no term's held-out gain is significant and every channel is within its noise limit"
				   : "the base model leaves every channel at its noise: nothing to explain");
	}
	/* the series for plots */
	r->t_s = malloc(x.n_obs * sizeof *r->t_s), r->meas = malloc(x.n_obs * sizeof *r->meas);
	r->base = malloc(x.n_obs * sizeof *r->base), r->final = malloc(x.n_obs * sizeof *r->final);
	if (!r->t_s || !r->meas || !r->base || !r->final)
		goto out;
	size_t off = 0;
	for (size_t ch = 0; ch < r->n_ch; ch++) {
		r->ch[ch].off = off;
		for (size_t i = 0; i < x.n_obs; i++) {
			if (x.chan[i] != ch)
				continue;
			r->t_s[off] = x.t0 + x.tick[i] * x.dt, r->meas[off] = x.y[i];
			r->base[off] = pred0[i], r->final[off] = predc[i];
			off++;
		}
	}
	rc = 0;
out:
	r->n_sims = x.n_sims;
	r->seconds = now_s() - t_start;
	if (pre) {
		hil_explain_free(pre);
		free(pre);
	}
	free(pred0), free(predc), free(r0);
	free(x.u), free(x.ub), free(x.rev_tick), free(x.rev_i), free(x.rev_v), free(x.tick), free(x.port), free(x.chan), free(x.block), free(x.y), free(x.w);
	if (x.plant0)
		x.ops->destroy(x.plant0);
	pthread_mutex_destroy(&x.mu);
	pthread_cond_destroy(&x.slot_cv);
	if (rc)
		hil_explain_free(r);
	return rc;
}

int hil_explain_visibility(const hil_config *c, const hil_data *d, const hil_explain_opts *oin, size_t n,
			   const char *const *names, const double *values, double *snr, char *chan,
			   size_t chann, char *err, size_t errn)
{
	hil_explain_opts o;
	if (oin)
		o = *oin;
	else
		hil_explain_opts_default(&o);
	hil_explain_result r;
	memset(&r, 0, sizeof r);
	*snr = 0;
	if (!c->ops->noise_sd || c->ops->n_out > 128 || n > MAX_SET) {
		snprintf(err, errn, "plant %s: no noise levels, or too many parameters", c->ops->name);
		return -EINVAL;
	}
	ctx x = {.c = c, .ops = c->ops, .dt = 1.0 / c->rate_hz, .n_in = c->ops->n_in,
		 .n_blocks = (size_t)o.n_blocks, .threads = o.threads < 1 ? 1 : o.threads,
		 .slots_free = o.threads < 1 ? 1 : o.threads};
	pthread_mutex_init(&x.mu, NULL);
	pthread_cond_init(&x.slot_cv, NULL);
	double *pred[2] = {NULL, NULL};
	int rc = replay_setup(&x, d, &o, &r, err, errn);
	if (!rc)
		rc = observe(&x, d, &o, &r, err, errn);
	if (!rc) {
		rc = -ENOMEM;
		pred[0] = malloc(x.n_obs * sizeof(double)), pred[1] = malloc(x.n_obs * sizeof(double));
	}
	if (pred[0] && pred[1]) {
		model m[2] = {{0}, {0}};
		for (size_t i = 0; i < n; i++)
			model_set(&m[1], names[i], values[i]);
		leave_out_impacts(&x, m, 2, &r, NULL);
		int rcs[2];
		run_batch(&x, m, 2, pred, rcs);
		rc = rcs[0] || rcs[1] ? -EINVAL : 0;
		if (rc)
			snprintf(err, errn, "the plant failed on the recorded commands");
		double ss[128] = {0};
		size_t cnt[128] = {0};
		for (size_t i = 0; !rc && i < x.n_obs; i++) {
			double e = (pred[1][i] - pred[0][i]) * x.w[i];
			ss[x.chan[i]] += e * e, cnt[x.chan[i]]++;
		}
		for (size_t k = 0; !rc && k < r.n_ch; k++) {
			double v = cnt[k] ? sqrt(ss[k] / (double)cnt[k]) : 0;
			if (v > *snr) {
				*snr = v;
				if (chan)
					snprintf(chan, chann, "%s", r.ch[k].port);
			}
		}
	}
	free(pred[0]), free(pred[1]);
	free(x.u), free(x.ub), free(x.rev_tick), free(x.rev_i), free(x.rev_v), free(x.tick), free(x.port), free(x.chan), free(x.block), free(x.y), free(x.w);
	if (x.plant0)
		x.ops->destroy(x.plant0);
	pthread_mutex_destroy(&x.mu);
	pthread_cond_destroy(&x.slot_cv);
	free(r.ch);
	return rc;
}

void hil_explain_free(hil_explain_result *r)
{
	free(r->ch), free(r->t_s), free(r->meas), free(r->base), free(r->final);
	r->ch = NULL, r->t_s = r->meas = r->base = r->final = NULL;
	r->n_ch = 0;
}
