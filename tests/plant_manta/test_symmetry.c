/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_symmetry.c - symmetric commands give no yaw, roll or sideslip (also
 * with the horizontal DOF swinging, Eq. (4)); mirrored commands give mirrored
 * motion (yaw and roll rates opposite, pitch and speed equal).
 */
#include "manta/manta_exp.h"
#include "manta_check.h"

#include <math.h>
#include <string.h>

#define D2R 0.017453292519943295

typedef struct acc {
	double max_roll, max_yaw_rate, max_v, sum_r, sum_p, sum_u, n;
} acc;

static void rec(void *ctx, const manta_outputs *y, const manta_inputs *u)
{
	acc *a = ctx;
	(void)u;
	a->max_roll = fmax(a->max_roll, fabs(y->rpy_rad[0]));
	a->max_yaw_rate = fmax(a->max_yaw_rate, fabs(y->w_b_radps[2]));
	a->max_v = fmax(a->max_v, fabs(y->v_b_mps[1]));
	a->sum_r += y->w_b_radps[2], a->sum_p += y->w_b_radps[0], a->sum_u += y->v_b_mps[0];
	a->n += 1;
}

static void run(double bl, double br, double psi_m, acc *a)
{
	manta_params p;
	manta_exp_cfg c;
	manta_exp_result r;
	manta_params_default(&p);
	manta_exp_cfg_default(&c, 1.0, bl * D2R);
	c.beta_rad[1] = br * D2R;
	c.psi_m_rad = psi_m * D2R;
	c.psi_b_rad = 280 * D2R;
	c.t_end_s = 4.0;
	c.rec = rec, c.rec_ctx = a, c.rec_every = 1;
	memset(a, 0, sizeof *a);
	manta_exp_run(&p, &c, &r);
}

int main(void)
{
	acc a, b;
	run(45, 45, 0, &a);
	CHECK(a.max_roll < 1e-9 && a.max_yaw_rate < 1e-9 && a.max_v < 1e-9,
	      "symmetric flapping: roll %.3g rad, yaw rate %.3g rad/s, sway %.3g m/s", a.max_roll,
	      a.max_yaw_rate, a.max_v);
	run(60, 60, 40, &a);
	CHECK(a.max_roll < 1e-9 && a.max_yaw_rate < 1e-9 && a.max_v < 1e-9,
	      "symmetric pitching: roll %.3g rad, yaw rate %.3g rad/s, sway %.3g m/s", a.max_roll,
	      a.max_yaw_rate, a.max_v);
	run(60, -60, 0, &a);
	run(-60, 60, 0, &b);
	CHECK(fabs(a.sum_r) > 1.0, "the pivot turn must turn (sum r %.3g)", a.sum_r);
	CHECK(fabs(a.sum_r + b.sum_r) < 1e-6 * fabs(a.sum_r), "mirror yaw: %.9g vs %.9g", a.sum_r,
	      b.sum_r);
	CHECK(fabs(a.sum_p + b.sum_p) < 1e-6 * fabs(a.sum_r), "mirror roll rate: %.9g vs %.9g",
	      a.sum_p, b.sum_p);
	CHECK(fabs(a.sum_u - b.sum_u) < 1e-6 * fabs(a.sum_u), "mirror surge: %.9g vs %.9g", a.sum_u,
	      b.sum_u);
	printf("mirror: sum r %.6f / %.6f, sum p %.3g / %.3g\n", a.sum_r, b.sum_r, a.sum_p, b.sum_p);
	return CHECK_DONE();
}
