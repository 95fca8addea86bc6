/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_score.c - the candidates (explain_internal.h).  Takes the plant's
 * extension table and the current model's residual; gives each term its
 * score (for smooth parameters the Gauss-Newton reduction of the weighted
 * sum of squares, the parameters chosen forward; for a non-smooth one the
 * best reduction on a refined grid, whose points are kept for the grid
 * fit) and where its fit starts.
 */
#include "explain_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void ex_pname(const plant_ext_desc *d, size_t k, char *buf, size_t n)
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
size_t ex_grid(const plant_ext_param *p, double *g)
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
	size_t n = ex_grid(p, g);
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

/* The table, in its order or shuffled by seed (the answer must not depend on it). */
size_t ex_table(const ctx *x, const hil_explain_opts *o, const plant_ext_desc **t)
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
	ex_pname(d, k, nm, sizeof nm);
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
					ex_model_set(&ms[q], nm, m3[q]);
				}
				ex_run_batch(x, ms, 2, pred, rc);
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
			ex_model_set(&ms[q], nm, geo ? lo * pow(hi / lo, f) : lo + (hi - lo) * f);
		}
		ex_run_batch(x, ms, 6, pred, rc);
		for (int q = 0; q < 6 && ng < GRID_T + 24; q++) {
			double v = ms[q].v[ms[q].n - 1];
			for (size_t m = 0; m < ms[q].n; m++)
				if (!strcmp(ms[q].name[m], nm))
					v = ms[q].v[m];
			double red = rc[q] ? -INFINITY : ss0 - ex_resid(x, pred[q], rtmp, NULL);
			if (!rc[q] && t->ng < RG_MAX) {
				t->gv[t->ng] = v;
				ex_block_sse(x, pred[q], t->gbs[t->ng++]);
			}
			gv[ng] = v, gr[ng] = red, gm[ng++] = rc[q] ? 1 : moved(x, pred[q], r0);
			if (red > *best)
				*best = red, *best_par = (int)k, *best_val = v;
		}
	}
	for (int q = 0; q < 6; q++)
		free(pred[q]);
}

/* Does m set name (a term's parameter fitted and accepted)? */
static int in_model(const model *m, const char *name)
{
	for (size_t i = 0; i < m->n; i++)
		if (!strcmp(m->name[i], name))
			return 1;
	return 0;
}

/* Score every candidate against the residual r0 of the current model. */
void ex_score_all(ctx *x, const model *cur, const double *r0, const plant_ext_desc **tab, size_t nt,
		  const int *used, term *out, double min_col, int coarse)
{
	size_t per = HIL_EXPLAIN_MAX_PARAMS * GRID_T;
	model *ms = calloc((size_t)nt * per, sizeof *ms);
	size_t *owner = calloc((size_t)nt * per, sizeof *owner);
	size_t *par = calloc((size_t)nt * per, sizeof *par);
	double *val = calloc((size_t)nt * per, sizeof *val);
	unsigned char *isc = calloc((size_t)nt * per, 1);   /* a coarse point, not a sensitivity */
	if (!ms || !owner || !par || !val || !isc)
		goto out;
	size_t nm = 0;
	for (size_t i = 0; i < nt; i++) {
		out[i] = (term){.d = tab[i]};
		for (size_t k = 0; k < tab[i]->n_params; k++) {
			const plant_ext_param *p = &tab[i]->params[k];
			char nmb[96];
			ex_pname(tab[i], k, nmb, sizeof nmb);
			/* an accepted term is scored again on the parameters it has not
			 * fitted, smooth ones, at the model as it now stands: one that
			 * did nothing at the term's neutral (a film's slack width while
			 * its gain was 0) may matter now */
			if (used[i] && (in_model(cur, nmb) || p->smooth != PLANT_EXT_SMOOTH))
				continue;
			if (p->smooth == PLANT_EXT_SMOOTH) {
				ms[nm] = *cur;
				double v0 = ex_current(x, cur, nmb, p->neutral);
				ex_model_set(&ms[nm], nmb, v0 + fd_step(p, v0));
				owner[nm] = i, par[nm] = k, val[nm] = fd_step(p, v0);
				nm++;
				/* a coarse scan of the range, halfway and nearly all the way
				 * to each end: an effect large enough to change the motion's shape (a
				 * centre of buoyancy that turns the robot over) is not where
				 * the slope at the neutral points */
				/* (short of the ends: a fit started on a bound has no
				 * slope to leave it by) */
				static const double cf[4] = {-0.9, -0.45, 0.45, 0.9};
				for (int q = 0; coarse && q < 4; q++) {
					double v = cf[q] < 0 ? v0 + -cf[q] * (p->lo - v0) : v0 + cf[q] * (p->hi - v0);
					if (!(fabs(v - v0) > 0.05 * (p->hi - p->lo)))
						continue;
					ms[nm] = *cur;
					ex_model_set(&ms[nm], nmb, v);
					owner[nm] = i, par[nm] = k, val[nm] = v, isc[nm] = 1;
					nm++;
				}
			} else {
				double g[GRID_T];
				size_t ng = grid_about(p, ex_current(x, cur, nmb, p->neutral), g);
				for (size_t q = 0; q < ng; q++) {
					ms[nm] = *cur;
					ex_model_set(&ms[nm], nmb, g[q]);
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
	ex_run_batch(x, ms, nm, pred, rc);
	double ss0 = 0;
	for (size_t i = 0; i < x->n_obs; i++)
		ss0 += r0[i] * r0[i];
	double *rtmp = malloc(x->n_obs * sizeof *rtmp);
	for (size_t i = 0; i < nt; i++) {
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
		double best_coarse = 0, coarse_val = 0;
		int coarse_par = -1;
		for (size_t j = 0; j < nm; j++) {
			if (owner[j] != i)
				continue;
			const plant_ext_param *p = &tab[i]->params[par[j]];
			if (isc[j]) {
				double rc2 = rc[j] || !rtmp ? -1 : ss0 - ex_resid(x, pred[j], rtmp, NULL);
				if (rc2 > best_coarse)
					best_coarse = rc2, coarse_par = (int)par[j], coarse_val = val[j];
			} else if (p->smooth == PLANT_EXT_SMOOTH) {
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
					if (par[j] < 32)
						t->dead |= 1u << par[j];
				}
			} else if (!rc[j] && rtmp) {
				double red = ss0 - ex_resid(x, pred[j], rtmp, NULL);
				if (ns_par < 0 || ns_par == (int)par[j]) {
					ns_par = (int)par[j];
					gv[ng] = val[j], gr[ng] = red, gm[ng++] = moved(x, pred[j], r0);
					if (t->ng < RG_MAX) {
						t->gv[t->ng] = val[j];
						ex_block_sse(x, pred[j], t->gbs[t->ng++]);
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
					ex_pname(tab[i], (size_t)sel[b], nb2, sizeof nb2);
					ok &= feasible(&tab[i]->params[sel[b]],
						       ex_current(x, cur, nb2, tab[i]->params[sel[b]].neutral), dl[b]);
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
			ex_pname(tab[i], (size_t)sel[b], nb2, sizeof nb2);
			t->value0[t->np] = ex_current(x, cur, nb2, p->neutral);
			double st = t->value0[t->np] + step[b];
			t->start[t->np] = isfinite(st) ? fmin(p->hi, fmax(p->lo, st)) : t->value0[t->np];
			t->np++;
		}
		/* a coarse point that removes far more than the slope promises: the
		 * fit starts there, on that parameter (the others join it when the
		 * term is revisited) */
		if (coarse_par >= 0 && best_coarse > 1.5 * red && best_coarse > min_col) {
			char nb2[96];
			ex_pname(tab[i], (size_t)coarse_par, nb2, sizeof nb2);
			t->np = 0;
			t->pi[0] = coarse_par;
			t->value0[0] = ex_current(x, cur, nb2, tab[i]->params[coarse_par].neutral);
			t->start[0] = coarse_val;
			t->np = 1;
			red = best_coarse;
		}
		if (grid_par >= 0) {
			char nb2[96];
			ex_pname(tab[i], (size_t)grid_par, nb2, sizeof nb2);
			t->pi[t->np] = grid_par;
			t->value0[t->np] = ex_current(x, cur, nb2, tab[i]->params[grid_par].neutral);
			t->start[t->np++] = grid_val;
		}
		t->score = red + best_grid;
		/* an accepted term revisited: its fitted parameters join the new
		 * ones, from where they are, so that the fit is joint */
		if (used[i] && t->np) {
			t->revisit = 1;
			for (size_t k = 0; k < tab[i]->n_params && t->np < HIL_EXPLAIN_MAX_PARAMS; k++) {
				char nb2[96];
				ex_pname(tab[i], k, nb2, sizeof nb2);
				if (!in_model(cur, nb2))
					continue;
				t->pi[t->np] = (int)k;
				t->value0[t->np] = t->start[t->np] = ex_current(x, cur, nb2, tab[i]->params[k].neutral);
				t->np++;
			}
		}
		for (size_t k = 0; k < HIL_EXPLAIN_MAX_PARAMS; k++)
			free(J[k]);
	}
	free(rtmp);
out2:
	for (size_t j = 0; pred && j < nm; j++)
		free(pred[j]);
	free(pred), free(rc);
out:
	free(ms), free(owner), free(par), free(val), free(isc);
}
