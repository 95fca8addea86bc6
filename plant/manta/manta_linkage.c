/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_linkage.c - exact solution of the crank-rocker group (MODEL.md, "Linkage"). */
#include "manta/manta_linkage.h"

#include <errno.h>
#include <math.h>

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

/* Rotate a 2-vector derivative helper: cross product z of two plane vectors. */
static double cross2(double ax, double ay, double bx, double by)
{
	return ax * by - ay * bx;
}

int manta_linkage_solve(const manta_linkage *lk, double phi_rad, manta_linkage_pose *out)
{
	double ph = phi_rad + lk->phase0_rad;
	double cp = cos(ph), sp = sin(ph);
	double pu = lk->ground_u_m + lk->crank_m * cp;   /* crank pin P */
	double pw = lk->ground_w_m + lk->crank_m * sp;
	double l1 = lk->rocker_m, c = lk->coupler_m;
	double d2 = pu * pu + pw * pw, d = sqrt(d2);
	double cl = (l1 * l1 + d2 - c * c) / (2.0 * l1 * d);
	if (!(cl >= -1.0 && cl <= 1.0))
		return -EDOM;
	double th = atan2(pw, pu) + (double)lk->branch * acos(cl);
	double ct = cos(th), st = sin(th);
	double eu = l1 * ct - pu, ew = l1 * st - pw;     /* coupler P -> A */
	double dpu = -lk->crank_m * sp, dpw = lk->crank_m * cp;
	double dau = -l1 * st, daw = l1 * ct;
	double dth = (eu * dpu + ew * dpw) / (eu * dau + ew * daw);
	double deu = dau * dth - dpu, dew = daw * dth - dpw;
	double e2 = eu * eu + ew * ew;
	double gam = atan2(ew, eu);
	double dgam = cross2(eu, ew, deu, dew) / e2;
	out->theta_s_rad = th + lk->mount_rad;
	out->theta_l_rad = gam + lk->bias_rad - th;
	out->theta_l_rad = remainder(out->theta_l_rad, TWO_PI);
	out->dtheta_s = dth;
	out->dtheta_l = dgam - dth;
	out->mu_rad = acos(fmax(-1.0, fmin(1.0, (eu * ct + ew * st) / sqrt(e2))));
	out->closure_m = sqrt(e2) - c;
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
