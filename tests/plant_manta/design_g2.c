/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * design_g2.c - the design of the rear crank-rocker group G2 (MODEL.md,
 * "The design of the links").  Not a test: it prints the design that
 * manta_linkage_default_g2() holds.
 *
 * G2 keeps G1's rocker (rod f, 60 mm: the paper's "rod f of the same length")
 * and crank origin, and gets its own crank, coupler, crank pivot, bend of
 * rod i and mount, so that its tip D (rod i of 80 mm) has the paper's
 * properties as G1's tip B does: upstroke fraction 0.6 and a lag of 72 deg
 * behind C.  One linkage cannot give both rod lengths the same lag (the lag
 * of B = A + l2 e_i moves with l2), so the paper's two groups are two
 * designs.  Minimised with GSL's Nelder-Mead (nmsimplex2), from G1's design
 * and 59 seeded draws within +-35 % of it, each polished by restarts: the
 * squared misfits of the upstroke (weight 1/0.005^2) and of sigma
 * (1/1 deg^2), of rod f's mean angle from level (1/1 deg^2, as G1's
 * mount was chosen) and of tip D's stroke from the stroke G1's design gives
 * it (1/2 mm^2: the rear edge sweeps as much water as before, so the
 * film's thrust is not what the redesign changes), a light pull toward
 * G1's design (0.01 per 10 mm or 10 deg of difference, squared: of the
 * many designs that meet the four, the nearest), and a penalty on a transmission angle closer than
 * 30 deg to 0 or 180 deg and on a linkage that does not close.
 *
 *   design_g2
 */
#include "manta/manta.h"
#include "manta/manta_linkage.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_multimin.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#define D2R (3.141592653589793 / 180.0)
#define NP 6   /* crank, coupler, pivot u and w, bias of rod i, mount */
#define MU_MIN 30.0   /* transmission angle at least this far from 0 and 180 deg */

typedef struct ctx {
	manta_linkage base;
	double l1, l2;
	manta_linkage_props g1;
	double stroke_m;   /* tip D's stroke with G1's design: held */
} ctx;

static manta_linkage make(const ctx *c, const gsl_vector *x)
{
	manta_linkage lk = c->base;
	lk.crank_m = gsl_vector_get(x, 0);
	lk.coupler_m = gsl_vector_get(x, 1);
	lk.ground_u_m = gsl_vector_get(x, 2);
	lk.ground_w_m = gsl_vector_get(x, 3);
	if (x->size > 4)
		lk.bias_rad = gsl_vector_get(x, 4);
	if (x->size > 5)
		lk.mount_rad = gsl_vector_get(x, 5);
	return lk;
}

static double cost(const gsl_vector *x, void *arg)
{
	const ctx *c = arg;
	manta_linkage lk = make(c, x);
	manta_linkage_props pr;
	if (lk.crank_m <= 0.005 || manta_linkage_props_eval(&lk, c->l1, c->l2, 720, &pr))
		return 1e12;
	double mu = fmin(pr.mu_min_rad, 3.141592653589793 - pr.mu_max_rad) / D2R;
	double e_up = (pr.up_fraction - 0.6) / 0.005, e_sig = (pr.sigma_rad / D2R - 72.0) / 1.0;
	double e_lvl = pr.mean_s_rad / D2R / 1.0;   /* rod f level on average, as G1's */
	double e_str = (pr.swing_b_m - c->stroke_m) / 0.002;
	/* of the designs that meet all four (six unknowns), the nearest G1's:
	 * a light pull, 1 per 10 mm or 10 deg */
	double reg = 0, g1v[NP] = {c->base.crank_m, c->base.coupler_m, c->base.ground_u_m,
				   c->base.ground_w_m, c->base.bias_rad, c->base.mount_rad};
	const double scale[NP] = {0.01, 0.01, 0.01, 0.01, 10 * D2R, 10 * D2R};
	for (int i = 0; i < NP; i++) {
		double d = (gsl_vector_get(x, i) - g1v[i]) / scale[i];
		reg += 1e-2 * d * d;
	}
	double pen = mu < MU_MIN ? (MU_MIN - mu) * (MU_MIN - mu) * 100 : 0;
	return e_up * e_up + e_sig * e_sig + e_lvl * e_lvl + e_str * e_str + reg + pen;
}

int main(void)
{
	manta_params p;
	manta_params_default(&p);
	ctx c = {.base = p.link, .l1 = p.fin.l1_m, .l2 = p.fin.l2_m - p.fin.k_per_m * p.fin.w_m * p.fin.w_m};
	if (manta_linkage_props_eval(&p.link, p.fin.l1_m, p.fin.l2_m, 720, &c.g1)) {
		fprintf(stderr, "design_g2: G1 does not close\n");
		return 1;
	}
	manta_linkage_props g1_at_g2;
	if (manta_linkage_props_eval(&p.link, c.l1, c.l2, 720, &g1_at_g2)) {
		fprintf(stderr, "design_g2: G1's design does not close with G2's rod\n");
		return 1;
	}
	c.stroke_m = g1_at_g2.swing_b_m;
	gsl_set_error_handler_off();
	gsl_vector *x = gsl_vector_alloc(NP), *st = gsl_vector_alloc(NP);
	gsl_vector_set(x, 0, p.link.crank_m), gsl_vector_set(x, 1, p.link.coupler_m);
	gsl_vector_set(x, 2, p.link.ground_u_m), gsl_vector_set(x, 3, p.link.ground_w_m);
	if (NP > 4)
		gsl_vector_set(x, 4, p.link.bias_rad);
	if (NP > 5)
		gsl_vector_set(x, 5, p.link.mount_rad);
	gsl_vector_set_all(st, 0.003);
	if (NP > 4)
		gsl_vector_set(st, 4, 0.05);
	if (NP > 5)
		gsl_vector_set(st, 5, 0.05);
	gsl_multimin_function f = {.n = NP, .f = cost, .params = &c};
	/* multi-start: G1's design and 59 draws within +-35 % of it (seeded),
	 * each polished by restarted simplex runs; the best kept */
	double best = INFINITY;
	gsl_vector *x0 = gsl_vector_alloc(NP), *xb = gsl_vector_alloc(NP);
	gsl_vector_memcpy(x0, x);
	gsl_vector_memcpy(xb, x);
	uint64_t g = 0x243f6a8885a308d3ULL;
	for (int start = 0; start < 60; start++) {
		for (int i = 0; start > 0 && i < NP; i++) {
			g ^= g << 13, g ^= g >> 7, g ^= g << 17;
			double u = (double)(g >> 11) / 9007199254740992.0;
			gsl_vector_set(x, i, gsl_vector_get(x0, i) * (1 + 0.7 * (u - 0.5)));
		}
		gsl_vector_set_all(st, 0.003);
		double fmin_ = INFINITY;
		for (int restart = 0; restart < 4; restart++) {
			gsl_multimin_fminimizer *m = gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, NP);
			gsl_multimin_fminimizer_set(m, &f, x, st);
			for (int it = 0; it < 3000; it++) {
				if (gsl_multimin_fminimizer_iterate(m))
					break;
				if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(m), 1e-9) == GSL_SUCCESS)
					break;
			}
			gsl_vector_memcpy(x, gsl_multimin_fminimizer_x(m));
			fmin_ = gsl_multimin_fminimizer_minimum(m);
			gsl_multimin_fminimizer_free(m);
			gsl_vector_set_all(st, 0.001);
		}
		if (fmin_ < best)
			best = fmin_, gsl_vector_memcpy(xb, x);
	}
	gsl_vector_memcpy(x, xb);
	gsl_vector_free(x0), gsl_vector_free(xb);
	manta_linkage g2 = make(&c, x);
	manta_linkage_props pr, g1_at_80;
	manta_linkage_props_eval(&g2, c.l1, c.l2, 4096, &pr);
	manta_linkage_props_eval(&p.link, c.l1, c.l2, 4096, &g1_at_80);
	printf("G2 design (rod i %.0f mm), misfit %.4g:\n", c.l2 * 1e3, best);
	printf("  crank %.2f mm, coupler %.2f mm, pivot (%.2f, %.2f) mm, bias %.2f deg, mount %.2f deg\n",
	       g2.crank_m * 1e3, g2.coupler_m * 1e3, g2.ground_u_m * 1e3, g2.ground_w_m * 1e3,
	       g2.bias_rad / D2R, g2.mount_rad / D2R);
	printf("  upstroke %.4f, sigma %.2f deg, rod f swing %.1f deg (G1 %.1f), mean %.2f deg (G1 %.2f), "
	       "tip D stroke %.1f mm, transmission %.1f-%.1f deg\n",
	       pr.up_fraction, pr.sigma_rad / D2R, pr.swing_s_rad / D2R, c.g1.swing_s_rad / D2R,
	       pr.mean_s_rad / D2R, c.g1.mean_s_rad / D2R, pr.swing_b_m * 1e3, pr.mu_min_rad / D2R,
	       pr.mu_max_rad / D2R);
	printf("  (G1's design with rod i %.0f mm: upstroke %.4f, sigma %.2f deg, rod f swing %.1f deg, "
	       "tip stroke %.1f mm)\n", c.l2 * 1e3, g1_at_80.up_fraction, g1_at_80.sigma_rad / D2R,
	       g1_at_80.swing_s_rad / D2R, g1_at_80.swing_b_m * 1e3);
	printf("  as code: .crank_m = %.6f, .coupler_m = %.6f, .ground_u_m = %.6f, .ground_w_m = %.6f, "
	       ".bias_rad = %.6f, .mount_rad = %.6f\n", g2.crank_m, g2.coupler_m, g2.ground_u_m,
	       g2.ground_w_m, g2.bias_rad, g2.mount_rad);
	gsl_vector_free(x), gsl_vector_free(st);
	return 0;
}
