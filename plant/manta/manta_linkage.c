/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_linkage.c - exact solution of the crank-rocker group (MODEL.md, "Linkage"). */
#include "manta/manta_linkage.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>

#define TWO_PI 6.283185307179586

/* Link lengths chosen by the design search of MODEL.md ("Linkage"). */
manta_linkage manta_linkage_default(void)
{
	manta_linkage lk = {
		.crank_m = 0.0282,
		.coupler_m = 0.0411,
		.rocker_m = 0.060,
		.ground_u_m = 0.0627,
		.ground_w_m = 0.0280,
		.bias_rad = 1.3602,   /* 77.93 deg */
		.phase0_rad = 0.0,
		.mount_rad = 0.1274,  /* 7.30 deg */
		.branch = -1,
	};
	return lk;
}

/* G2's design search: tests/plant_manta/design_g2.c (MODEL.md, "Linkage"). */
manta_linkage manta_linkage_default_g2(void)
{
	manta_linkage lk = manta_linkage_default();
	lk.crank_m = 0.018976;
	lk.coupler_m = 0.024463;
	lk.ground_u_m = 0.059819;
	lk.ground_w_m = 0.020161;
	lk.bias_rad = 1.295108;    /* 74.20 deg */
	lk.mount_rad = 0.000053;   /* 0.00 deg */
	return lk;
}

/* z component of the cross product of two plane vectors. */
static double cross2(double ax, double ay, double bx, double by)
{
	return ax * by - ay * bx;
}

void manta_linkage_prepare(const manta_linkage *lk, manta_linkage_rot *r)
{
	r->cm = cos(lk->mount_rad), r->sm = sin(lk->mount_rad);
	r->cbm = cos(lk->bias_rad + lk->mount_rad), r->sbm = sin(lk->bias_rad + lk->mount_rad);
}

/*
 * Circle-circle intersection: A lies at L1 from O4 and at c from the crank
 * pin P.  With d = P - O4, D = |d|, cos(lambda) = (L1^2 + D^2 - c^2) / (2 L1 D)
 * and theta_s = atan2(d) + branch * lambda, written with the angle-sum
 * identities so that no inverse trigonometry is needed.  Implicit
 * differentiation of |A - P|^2 = c^2 gives d theta_s / d phi; the coupler
 * angle gamma's rate follows from e x e_dot / |e|^2 with e = A - P.
 */
int manta_linkage_eval(const manta_linkage *lk, const manta_linkage_rot *r, double phi_rad,
		       manta_linkage_vec *out)
{
	double ph = phi_rad + lk->phase0_rad;
	return manta_linkage_eval_cs(lk, r, cos(ph), sin(ph), out);
}

/* The core of eval_cs and eval_dq, from one set of intermediates.  |A - P|
 * is the coupler c itself (the loop is closed), so e needs no square root. */
static inline int eval_core(const manta_linkage *lk, const manta_linkage_rot *r, double cp,
			    double sp, const double *dq, manta_linkage_vec *out, double *qs,
			    double *qi)
{
	double pu = lk->ground_u_m + lk->crank_m * cp;
	double pw = lk->ground_w_m + lk->crank_m * sp;
	double l1 = lk->rocker_m, c = lk->coupler_m;
	double d2 = pu * pu + pw * pw, id = 1.0 / sqrt(d2);
	double cl = (l1 * l1 + d2 - c * c) * (0.5 / l1) * id;
	if (!(cl >= -1.0 && cl <= 1.0))
		return -EDOM;
	double sl = lk->branch * sqrt(1.0 - cl * cl), ca = pu * id, sa = pw * id;
	double ct = ca * cl - sa * sl, st = sa * cl + ca * sl;   /* theta in the mechanism frame */
	double eu = l1 * ct - pu, ew = l1 * st - pw;
	double dau = -l1 * st, daw = l1 * ct;
	double iden = 1.0 / (eu * dau + ew * daw), ic = 1.0 / c;
	if (out) {
		double dpu = -lk->crank_m * sp, dpw = lk->crank_m * cp;
		double dth = (eu * dpu + ew * dpw) * iden;
		double ku = eu * ic, kw = ew * ic;
		out->cs = r->cm * ct - r->sm * st, out->ss = r->sm * ct + r->cm * st;
		out->ci = r->cbm * ku - r->sbm * kw, out->si = r->sbm * ku + r->cbm * kw;
		out->ds = dth;
		out->di = cross2(eu, ew, dau * dth - dpu, daw * dth - dpw) * ic * ic;
	}
	if (dq) {
		/* the crank pin moves with the crank radius and the pivot */
		double dpu = dq[2] + dq[0] * cp, dpw = dq[3] + dq[0] * sp;
		double dth = (c * dq[1] + eu * dpu + ew * dpw) * iden;
		*qs = dth;
		*qi = cross2(eu, ew, dau * dth - dpu, daw * dth - dpw) * ic * ic;
	}
	return 0;
}

int manta_linkage_eval_cs(const manta_linkage *lk, const manta_linkage_rot *r, double cp, double sp,
			  manta_linkage_vec *out)
{
	return eval_core(lk, r, cp, sp, NULL, out, NULL, NULL);
}

int manta_linkage_eval_cs_dq(const manta_linkage *lk, const manta_linkage_rot *r, double cp,
			     double sp, const double dq[4], manta_linkage_vec *out, double *d_s,
			     double *d_i)
{
	return eval_core(lk, r, cp, sp, dq, out, d_s, d_i);
}

int manta_linkage_eval_dq(const manta_linkage *lk, double cp, double sp, const double dq[4],
			  double *d_s, double *d_i)
{
	return eval_core(lk, NULL, cp, sp, dq, NULL, d_s, d_i);
}

int manta_linkage_solve(const manta_linkage *lk, double phi_rad, manta_linkage_pose *out)
{
	manta_linkage_rot r;
	manta_linkage_vec v;
	manta_linkage_prepare(lk, &r);
	int rc = manta_linkage_eval(lk, &r, phi_rad, &v);
	if (rc)
		return rc;
	double ph = phi_rad + lk->phase0_rad, th = atan2(v.ss, v.cs);
	double pu = lk->ground_u_m + lk->crank_m * cos(ph), pw = lk->ground_w_m + lk->crank_m * sin(ph);
	double th0 = th - lk->mount_rad;
	double eu = lk->rocker_m * cos(th0) - pu, ew = lk->rocker_m * sin(th0) - pw;
	out->theta_s_rad = th;
	out->theta_l_rad = remainder(atan2(v.si, v.ci) - th, TWO_PI);
	out->dtheta_s = v.ds;
	out->dtheta_l = v.di - v.ds;
	out->mu_rad = acos(fmax(-1.0, fmin(1.0, (eu * cos(th0) + ew * sin(th0)) / hypot(eu, ew))));
	out->closure_m = hypot(eu, ew) - lk->coupler_m;
	return 0;
}

double manta_linkage_tip_a(const manta_linkage_pose *p, double l1_m)
{
	return l1_m * sin(p->theta_s_rad);
}

double manta_linkage_tip_b(const manta_linkage_pose *p, double l1_m, double l2_m)
{
	return l1_m * sin(p->theta_s_rad) + l2_m * sin(p->theta_s_rad + p->theta_l_rad);
}

/* Parabolic refinement of a sampled extremum at index i of a periodic array. */
static double refine(const double *h, int n, int i)
{
	double a = h[(i + n - 1) % n], b = h[i], c = h[(i + 1) % n];
	double den = a - 2.0 * b + c;
	return den != 0.0 ? (double)i + 0.5 * (a - c) / den : (double)i;
}

int manta_linkage_props_eval(const manta_linkage *lk, double l1_m, double l2_m, int n,
			     manta_linkage_props *out)
{
	enum { NMAX = 4096 };
	double hb[NMAX];
	if (n < 64 || n > NMAX)
		return -EINVAL;
	double ar = 0, ai = 0, br = 0, bi = 0, smin = 1e9, smax = -1e9;
	int imin = 0, imax = 0;
	out->mean_l_rad = out->mean_s_rad = 0;
	out->mu_min_rad = 1e9;
	out->mu_max_rad = -1e9;
	out->closure_max_m = 0;
	for (int k = 0; k < n; k++) {
		double phi = TWO_PI * k / n;
		manta_linkage_pose p;
		if (manta_linkage_solve(lk, phi, &p))
			return -EDOM;
		double ha = manta_linkage_tip_a(&p, l1_m);
		hb[k] = manta_linkage_tip_b(&p, l1_m, l2_m);
		ar += ha * cos(phi), ai -= ha * sin(phi);
		br += hb[k] * cos(phi), bi -= hb[k] * sin(phi);
		out->mean_l_rad += p.theta_l_rad / n, out->mean_s_rad += p.theta_s_rad / n;
		smin = fmin(smin, p.theta_s_rad), smax = fmax(smax, p.theta_s_rad);
		out->mu_min_rad = fmin(out->mu_min_rad, p.mu_rad);
		out->mu_max_rad = fmax(out->mu_max_rad, p.mu_rad);
		out->closure_max_m = fmax(out->closure_max_m, fabs(p.closure_m));
		if (hb[k] < hb[imin])
			imin = k;
		if (hb[k] > hb[imax])
			imax = k;
	}
	double up = refine(hb, n, imax) - refine(hb, n, imin);
	out->up_fraction = fmod(up / n + 1.0, 1.0);
	out->sigma_rad = remainder(atan2(ai, ar) - atan2(bi, br), TWO_PI);
	out->swing_s_rad = smax - smin;
	out->swing_b_m = hb[imax] - hb[imin];
	return 0;
}
