/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_fit.c - fits and the held-out test (explain_internal.h).  Takes a
 * scored term and the current model; gives its fit on all the data (GSL's
 * trust-region Levenberg-Marquardt, or refined grids and a delay's sub-tick
 * lattice for a non-smooth parameter) with standard errors, the two folds'
 * fits and each block's held-out error, the candidate's gain and p-value
 * (ex_fit_candidate), several candidates fitted side by side; and the
 * states no port measures fitted as part of the initial state.
 */
#include "explain_internal.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

typedef struct fitp {
	ctx *x;
	const model *base;
	const term *t;
	const unsigned char *mask;
	const unsigned char *omask;  /* observations weighed (NULL: all) */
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
		const plant_ext_param *p = ex_tpar(f->t, k);
		char nm[96];
		ex_pname(ex_tdesc(f->t, k), (size_t)f->t->pi[k], nm, sizeof nm);
		ex_model_set(m, nm, p->lo + (p->hi - p->lo) * clamp01(z[k]));
	}
}

static int fit_f(const gsl_vector *zv, void *arg, gsl_vector *fv)
{
	fitp *f = arg;
	model m;
	term_model(f, zv->data, &m);
	ex_simulate(f->x, &m, f->pred);
	ex_resid(f->x, f->pred, fv->data, f->mask);
	for (size_t i = 0; f->omask && i < f->x->n_obs; i++)
		if (!f->omask[i])
			fv->data[i] = 0;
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
		const plant_ext_param *p = ex_tpar(f->t, k);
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
	ex_run_batch(f->x, ms, np + !fresh, preds, rc);
	for (size_t i = 0; i < f->x->n_obs; i++) {
		int on = (!f->mask || f->mask[f->x->block[i]]) && (!f->omask || f->omask[i]);
		for (size_t k = 0; k < np; k++) {
			double d = on ? -(preds[k][i] - f->pred[i]) * f->x->w[i] / h[k] : 0;
			gsl_matrix_set(J, i, k, isfinite(d) ? d : 0);
		}
	}
	return GSL_SUCCESS;
}

/* Fit t's parameters over the blocks in mask from z (in/out, unit scale);
 * sd (may be NULL) gets standard errors in unit scale. */
static void fit_obs(ctx *x, const model *base, const term *t, const unsigned char *mask,
		    const unsigned char *omask, double *z, int maxiter, double *sd, double infl)
{
	size_t n = x->n_obs, p = t->np;
	fitp f = {.x = x, .base = base, .t = t, .mask = mask, .omask = omask};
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
				dof += (!mask || mask[x->block[i]]) && (!omask || omask[i]);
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

static void fit(ctx *x, const model *base, const term *t, const unsigned char *mask, double *z,
		int maxiter, double *sd, double infl)
{
	fit_obs(x, base, t, mask, NULL, z, maxiter, sd, infl);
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
	const plant_ext_param *p = ex_tpar(t, 0);
	char nm[96];
	ex_pname(ex_tdesc(t, 0), (size_t)t->pi[0], nm, sizeof nm);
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
		n = ex_grid(p, v);
		v[n++] = t->start[0];
	}
	for (size_t done = t->ng ? n : 0; done < n;) {
		size_t k = n - done < 8 ? n - done : 8;   /* batches of up to 8 */
		for (size_t i = 0; i < k; i++) {
			ms[i] = *cur;
			ex_model_set(&ms[i], nm, v[done + i]);
		}
		ex_run_batch(x, ms, k, pred, rc);
		for (size_t i = 0; i < k; i++)
			ex_block_sse(x, pred[i], bs[done + i]);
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
			ex_model_set(&ms[i], nm, v[n + i]);
		}
		ex_run_batch(x, ms, 6, pred, rc);
		for (size_t i = 0; i < 6; i++)
			ex_block_sse(x, pred[i], bs[n + i]);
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
					ex_model_set(&ms[k], nm, vv);
					k++;
				}
				ex_run_batch(x, ms, k, pred, rc);
				for (size_t i = 0; i < k; i++)
					ex_block_sse(x, pred[i], bs[n + i]);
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
	if (t->np == 1 && ex_tpar(t, 0)->smooth != PLANT_EXT_SMOOTH) {
		grid_fit(x, cur, t, z, sdz, sse_ext, infl);
		return;
	}
	size_t nb = x->n_blocks;
	unsigned char even[MAX_BLOCKS], odd[MAX_BLOCKS];
	for (size_t b = 0; b < nb; b++)
		even[b] = (b % 2) == 0, odd[b] = (b % 2) == 1;
	for (size_t k = 0; k < t->np; k++)
		z[k] = to_unit(ex_tpar(t, k), t->start[k]);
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
		ns |= ex_tpar(t, k)->smooth != PLANT_EXT_SMOOTH;
	if (ns && t->np > 1 && !t->confirm) {   /* a screen's fit made that choice */
		double z2[HIL_EXPLAIN_MAX_PARAMS], sd2[HIL_EXPLAIN_MAX_PARAMS];
		for (size_t k = 0; k < t->np; k++)
			z2[k] = to_unit(ex_tpar(t, k), t->value0[k]);
		fit(x, cur, t, NULL, z2, 20, sd2, infl);
		model m2[2];
		fitp f2 = {.x = x, .base = cur, .t = t};
		term_model(&f2, z, &m2[0]);
		term_model(&f2, z2, &m2[1]);
		double *p2[2] = {malloc(x->n_obs * sizeof(double)), malloc(x->n_obs * sizeof(double))};
		int rc2[2] = {1, 1};
		if (p2[0] && p2[1])
			ex_run_batch(x, m2, 2, p2, rc2);
		if (!rc2[0] && !rc2[1] && ex_resid(x, p2[1], NULL, NULL) < ex_resid(x, p2[0], NULL, NULL)) {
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
	ex_run_batch(x, m, 2, pred, rc);
	double sa[MAX_BLOCKS], sb[MAX_BLOCKS];
	ex_block_sse(x, pred[0], sa);
	ex_block_sse(x, pred[1], sb);
	for (size_t b = 0; b < nb; b++)
		sse_ext[b] = even[b] ? sb[b] : sa[b];   /* each block from the fold that did not see it */
	free(pred[0]), free(pred[1]);
}

/* A record that starts mid-run carries states no port measures (the fish's
 * near wake).  They are fitted on the base model (GSL LM, all data) as part
 * of the initial state, before anything is scored, and listed with it; and
 * fitted again from there each time a term joins the model (`again`): a
 * gyro's bias first taken for a fluid already turning must not leave that
 * fluid turning once the bias is in. */
void ex_fit_hidden(ctx *x, model *cur, hil_explain_result *r, const hil_explain_opts *o, int again)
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
		ex_pname(hd, k, nm, sizeof nm);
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
	/* states ports read: judged on those ports' readings alone, over the
	 * whole record, and fitted with every candidate from here on (hil.h) */
	unsigned char *om = NULL;
	int rp[HIL_EXPLAIN_MAX_PARAMS], by_port = x->ops->hidden_port != NULL;
	for (size_t k = 0; by_port && k < t.np; k++)
		by_port = (rp[k] = x->ops->hidden_port(x->plant0, k)) >= 0;
	if (by_port && (om = calloc(x->n_obs, 1))) {
		size_t n_on = 0;
		for (size_t i = 0; i < x->n_obs; i++) {
			for (size_t k = 0; k < t.np; k++)
				om[i] |= x->port[i] == (uint32_t)rp[k];
			n_on += om[i];
		}
		if (n_on < 4 * t.np) {   /* too few readings to say it: all of them */
			free(om);
			om = NULL;
		}
	}
	x->joint_hidden = om != NULL;
	fit_obs(x, cur, &t, NULL, om, z, 20, sd, 1);
	free(om);
	for (size_t k = 0; k < t.np; k++) {
		char nm[96];
		double v = from_unit(&hd->params[k], z[k]);
		ex_pname(hd, k, nm, sizeof nm);
		ex_model_set(cur, nm, v);
		if (again) {
			for (size_t i = first; i < r->n_init; i++)
				if (!strcmp(r->init_port[i], nm))
					r->init_v[i] = v;
			if (o->progress)
				fprintf(o->progress, "explain: the initial state %s = %.4g %s (fitted "
						    "again with the accepted terms)\n", nm, v, hd->params[k].unit);
			continue;
		}
		if (r->n_init < HIL_EXPLAIN_MAX_INIT) {
			snprintf(r->init_port[r->n_init], sizeof r->init_port[0], "%.63s", nm);
			r->init_v[r->n_init++] = v;
		}
		if (o->progress)
			fprintf(o->progress, "explain: the initial state %s = %.4g %s (fitted)\n", nm, v,
				hd->params[k].unit);
	}
}

/* A significant candidate channel by channel: the current model's RMS and
 * the candidate's at its all-data fit z (one simulation), and the channel
 * it takes past its noise limit by more than the limit's margin, if any. */
static void judge_channels(ctx *x, const model *cur, const term *t, const double *z, const chref *cr,
			   hil_explain_cand *cd)
{
	double *pred = malloc(x->n_obs * sizeof *pred);
	model m;
	fitp f = {.x = x, .base = cur, .t = t};
	term_model(&f, z, &m);
	if (!pred || ex_simulate(x, &m, pred)) {
		free(pred);
		return;
	}
	double ss[HIL_EXPLAIN_MAX_CH];
	size_t cnt[HIL_EXPLAIN_MAX_CH];
	ex_per_channel(x, pred, ss, cnt, cr->n_ch);
	free(pred);
	double worst = 0, best = 0;
	cd->n_ch = cr->n_ch;
	for (size_t ch = 0; ch < cr->n_ch; ch++) {
		double b = cr->cnt[ch] ? sqrt(cr->ss[ch] / (double)cr->cnt[ch]) : 0;
		double a = cnt[ch] ? sqrt(ss[ch] / (double)cnt[ch]) : 0;
		cd->ch_before[ch] = b, cd->ch_after[ch] = a;
		/* past its limit, and by more than the noise lets a right model
		 * wander (a channel at its noise before: by the limit's margin; one
		 * already off it: by the limit's ratio): the term does not explain
		 * this channel, it trades it */
		int worse = b <= cr->lim[ch] ? a - b > cr->lim[ch] - 1 : a > b * cr->lim[ch];
		if (a > cr->lim[ch] && worse && a - b > worst)
			worst = a - b, cd->worse_ch = (int)ch;
		if (b - a > best)
			best = b - a, cd->better_ch = (int)ch;
	}
	if (cd->worse_ch >= 0 && !cd->refused)
		cd->refused = HIL_EXPLAIN_REFUSED_TRADES;
}

/* The fitted values against their plausible ranges: past one refuses the
 * candidate; at an edge (of the plausible range, or of the range searched
 * where none narrower is given, and not at the neutral) is shown. */
static void judge_values(const term *t, hil_explain_cand *cd)
{
	for (size_t k = 0; k < t->np; k++) {
		const plant_ext_param *p = ex_tpar(t, k);
		int narrow = p->plaus_lo < p->plaus_hi;
		double lo = narrow ? p->plaus_lo : p->lo, hi = narrow ? p->plaus_hi : p->hi;
		double v = cd->p[k].value, tol = 1e-3 * (hi - lo);
		if (narrow && (v < lo - tol || v > hi + tol)) {
			if (cd->implausible_k < 0)
				cd->implausible_k = (int)k;
			cd->refused = HIL_EXPLAIN_REFUSED_IMPLAUSIBLE;
		} else if (cd->edge_k < 0 && ((fabs(v - lo) <= tol && lo != p->neutral) ||
					      (fabs(v - hi) <= tol && hi != p->neutral))) {
			cd->edge_k = (int)k;
		}
	}
}

void ex_tname(const term *t, char *buf, size_t n)
{
	if (t->d2)
		snprintf(buf, n, "%s+%s", t->d->name, t->d2->name);
	else
		snprintf(buf, n, "%s", t->d->name);
}

/* t with the plant's hidden initial state appended (x->joint_hidden): the
 * start, fitted on the current model, is fitted again with the term, so a
 * term is weighed against the current model at its own best start (one
 * held at the current model's start had taken up part of the effect).  A
 * term of a non-smooth parameter (a delay, a saturation: grids) is fitted
 * at the current model's start.  t itself, or a, filled. */
static const term *with_hidden(const ctx *x, const model *cur, const term *t, term *a)
{
	const plant_ext_desc *hd = x->ops->hidden_state;
	if (!x->joint_hidden || !hd || t->dh || t->np + hd->n_params > HIL_EXPLAIN_MAX_PARAMS)
		return t;
	for (size_t k = 0; k < t->np; k++)
		if (ex_tpar(t, k)->smooth != PLANT_EXT_SMOOTH)
			return t;
	*a = *t;
	a->dh = hd, a->nh = hd->n_params;
	for (size_t k = 0; k < hd->n_params; k++) {
		char nm[96];
		ex_pname(hd, k, nm, sizeof nm);
		a->pi[a->np] = (int)k;
		a->value0[a->np] = a->start[a->np] = ex_current(x, cur, nm, hd->params[k].neutral);
		a->np++;
	}
	return a;
}

/* Fit candidate t (cross-validated) and fill cd: its held-out error against
 * the current model's per-block error bse_base, the sign-flip p-value, the
 * fitted values (z, sdz: unit scale); a significant one is judged channel
 * by channel against cr and for the plausibility of its values. */
void ex_fit_candidate(ctx *x, const model *cur, const term *t, double infl, const double *bse_base,
		      const chref *cr, int round, const hil_explain_opts *o, hil_explain_cand *cd, double *z,
		      double *sdz, double *bse)
{
	double sse_ext[MAX_BLOCKS];
	double tf0 = ex_now_s();
	ex_tname(t, cd->term, sizeof cd->term);
	cd->round = round, cd->score = t->score, cd->p_value = 1;
	term ta;
	const term *tf = with_hidden(x, cur, t, &ta);
	cross_validate(x, cur, tf, z, sdz, sse_ext, infl);
	/* parameters that did nothing where the term was scored may matter at
	 * its fit (a film's slack width once its gain is off 0): the term is
	 * fitted again with them, from the fit, and kept if it does better on
	 * the blocks it did not see */
	if (t->dead && !t->d2 && t->np < HIL_EXPLAIN_MAX_PARAMS) {   /* a term alone */
		term t2 = *t;
		for (size_t k = 0; k < t->np; k++)
			t2.start[k] = from_unit(ex_tpar(t, k), z[k]);
		for (size_t k = 0; k < t->d->n_params && k < 32 && t2.np < HIL_EXPLAIN_MAX_PARAMS; k++) {
			if (!(t->dead & (1u << k)))
				continue;
			char nb[96];
			ex_pname(t->d, k, nb, sizeof nb);
			t2.pi[t2.np] = (int)k;
			t2.value0[t2.np] = t2.start[t2.np] = ex_current(x, cur, nb, t->d->params[k].neutral);
			t2.np++;
		}
		t2.dead = 0;
		if (t2.np > t->np) {
			double z2[HIL_EXPLAIN_MAX_PARAMS], sd2[HIL_EXPLAIN_MAX_PARAMS], sse2[MAX_BLOCKS], s1 = 0, s2 = 0;
			term t2a;
			const term *t2f = with_hidden(x, cur, &t2, &t2a);
			cross_validate(x, cur, t2f, z2, sd2, sse2, infl);
			for (size_t b = 0; b < x->n_blocks; b++)
				s1 += sse_ext[b], s2 += sse2[b];
			if (s2 < s1) {
				*(term *)t = t2;   /* the job's own copy: its parameters are now these */
				tf = t2f == &t2a ? with_hidden(x, cur, t, &ta) : t;
				memcpy(z, z2, sizeof z2);
				memcpy(sdz, sd2, sizeof sd2);
				memcpy(sse_ext, sse2, sizeof sse2);
				if (o->progress)
					fprintf(o->progress, "explain: round %d: %s fitted again with the parameters it "
							    "did not move at first (held-out error %.4g -> %.4g)\n",
						round, t->d->name, s1, s2);
			}
		}
	}
	/* its time alone: the simulations of fits side by side share one count (below) */
	if (o->progress)
		fprintf(o->progress, "explain: round %d: fitted %s in %.1f s\n", round, cd->term,
			ex_now_s() - tf0);
	double dlt[MAX_BLOCKS], sb = 0, se = 0;
	for (size_t b = 0; b < x->n_blocks; b++)
		dlt[b] = bse_base[b] - sse_ext[b], sb += bse_base[b], se += sse_ext[b];
	cd->fitted = 1;
	cd->sse_base = sb, cd->sse_ext = se;
	cd->gain = sb > 0 ? 1 - se / sb : 0;
	cd->p_value = ex_signflip_p(dlt, x->n_blocks);
	if (bse)
		memcpy(bse, sse_ext, x->n_blocks * sizeof *bse);
	cd->n_params = t->np;
	for (size_t k = 0; k < t->np; k++) {
		const plant_ext_param *p = ex_tpar(t, k);
		ex_pname(ex_tdesc(t, k), (size_t)t->pi[k], cd->p[k].name, sizeof cd->p[k].name);
		snprintf(cd->p[k].unit, sizeof cd->p[k].unit, "%s", p->unit);
		cd->p[k].value = from_unit(p, z[k]);
		cd->p[k].sd = sdz[k] * (p->hi - p->lo);
	}
	cd->worse_ch = cd->better_ch = cd->implausible_k = cd->edge_k = -1;
	cd->refused = HIL_EXPLAIN_REFUSED_NO;
	if (cd->p_value < o->alpha && cd->gain > o->min_gain) {
		judge_values(t, cd);
		if (cr)
			judge_channels(x, cur, tf, z, cr, cd);
	}
}

static void *fit_thread(void *arg)
{
	fitjob *j = arg;
	ex_fit_candidate(j->x, j->cur, j->t, j->infl, j->bse_base, j->cr, j->round, j->o, j->cd, j->z, j->sdz,
			 j->bse);
	return NULL;
}

/* The jobs side by side; each one's answer is its own alone. */
void ex_run_fits(fitjob *jobs, size_t n)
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
