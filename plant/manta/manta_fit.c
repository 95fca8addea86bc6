/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_fit.c - calibration by secant searches (see manta_fit.h, MODEL.md). */
#include "manta/manta_fit.h"
#include "manta/manta_exp.h"

#include <math.h>
#include <string.h>

#define D2R 0.017453292519943295

/* Mean speed at 1.0 Hz and beta (deg), and its maximum. */
static double speed(const manta_params *p, double beta_deg, double *umax)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, 1.0, beta_deg * D2R);
	if (manta_exp_run(p, &c, &r))
		return NAN;
	if (umax)
		*umax = r.u_max_mps;
	return r.u_mean_mps;
}

/* Residuals ln(u / 0.37), ln(umax / 0.42) at scale e^x0 of both Cn,i Cp,i^2
 * and body drag C_B = e^x1. */
static int speed_res(const manta_params *p0, const double x[2], double r[2], manta_fit_report *rep,
		     FILE *out)
{
	manta_params p = *p0;
	double umax = NAN;
	p.fin.cn[0] *= exp(x[0]), p.fin.cn[1] *= exp(x[0]);
	p.body.cb = exp(x[1]);
	double u = speed(&p, 45, &umax);
	rep->evals++;
	if (!isfinite(u) || !isfinite(umax) || u <= 0)
		return -1;
	r[0] = log(u / 0.37), r[1] = log(umax / 0.42);
	if (out)
		fprintf(out, "speed fit: Cn %.4f %.4f, C_B %.4f -> mean %.5f m/s, max %.5f m/s\n",
			p.fin.cn[0], p.fin.cn[1], p.body.cb, u, umax);
	rep->u45_mps = u, rep->umax45_mps = umax;
	return 0;
}

/* Newton on (ln Cn scale, ln C_B) with a forward-difference Jacobian: the
 * mean and maximum speeds fix the film force's scale and the body drag; the
 * split between the film parts and the tangent weights are held (MODEL.md,
 * "Identifiability"). */
static int fit_speed(manta_params *p, FILE *out, manta_fit_report *rep)
{
	double x[2] = {0, log(p->body.cb)}, r[2], ra[2], j[2][2], h = 0.05;
	for (int it = 0; it < 8; it++) {
		if (speed_res(p, x, r, rep, out))
			return -1;
		if (fabs(r[0]) < 5e-4 && fabs(r[1]) < 5e-4)
			break;
		for (int c = 0; c < 2; c++) {
			double xh[2] = {x[0] + h * (c == 0), x[1] + h * (c == 1)};
			if (speed_res(p, xh, ra, rep, NULL))
				return -1;
			j[0][c] = (ra[0] - r[0]) / h, j[1][c] = (ra[1] - r[1]) / h;
		}
		double det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
		if (fabs(det) < 1e-12)
			return -1;
		double d0 = (j[1][1] * r[0] - j[0][1] * r[1]) / det;
		double d1 = (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
		double n = hypot(d0, d1), lim = 0.7;   /* trust region in log space */
		if (n > lim)
			d0 *= lim / n, d1 *= lim / n;
		x[0] -= d0, x[1] -= d1;
	}
	p->fin.cn[0] *= exp(x[0]), p->fin.cn[1] *= exp(x[0]);
	p->body.cb = exp(x[1]);
	rep->cost = hypot(r[0], r[1]);
	rep->u30_mps = speed(p, 30, NULL);
	rep->u60_mps = speed(p, 60, NULL);
	return 0;
}

/* C_M,z for the pivot turn: secant on ln(yaw rate) against ln(C_M,z). */
static double fit_yaw(manta_params *p, FILE *out)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, 1.0, 60 * D2R);
	c.beta_rad[1] = -60 * D2R;
	double lc[2], ly[2], yaw = 0;
	for (int it = 0; it < 8; it++) {
		if (manta_exp_run(p, &c, &r))
			return NAN;
		yaw = fabs(r.yaw_rate_radps) / D2R;
		if (out)
			fprintf(out, "yaw fit: C_M,z %.5f -> %.2f deg/s\n", p->body.cm_nms[2], yaw);
		if (fabs(yaw - 68.9) < 0.05)
			break;
		lc[it & 1] = log(p->body.cm_nms[2]), ly[it & 1] = log(yaw);
		double slope = -1.0;
		if (it > 0 && fabs(lc[0] - lc[1]) > 1e-9)
			slope = (ly[1] - ly[0]) / (lc[1] - lc[0]);
		if (!(slope < -0.05))
			slope = -1.0;
		p->body.cm_nms[2] *= exp((log(68.9) - log(yaw)) / slope);
	}
	return yaw;
}

int manta_fit_run(manta_params *p, int max_evals, FILE *out, manta_fit_report *rep)
{
	(void)max_evals;
	memset(rep, 0, sizeof *rep);
	if (fit_speed(p, out, rep))
		return -1;
	rep->yaw_degps = fit_yaw(p, out);
	return isfinite(rep->yaw_degps) ? 0 : -1;
}
