/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_paper.c - the paper's reported behaviour (issue part 6): speed at
 * 1.0 Hz / 45 deg within 10 %, maximum speed within 10 %, pivot-turn yaw rate
 * within 15 %, speed rising with f, an interior optimum in beta, and the
 * pitch signs of Fig. 12 and the beyond-vertical dive of Fig. 15.
 */
#include "manta/manta_exp.h"
#include "manta_check.h"

#include <math.h>

#define D2R 0.017453292519943295

static manta_params P;

static manta_exp_result swim(double f, double bl, double br)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, f, bl * D2R);
	c.beta_rad[1] = br * D2R;
	manta_exp_run(&P, &c, &r);
	return r;
}

static double pitch(double f, double psib_deg)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, f, 60 * D2R);
	c.psi_m_rad = 40 * D2R;
	c.psi_b_rad = psib_deg * D2R;
	c.t_end_s = 13.0;
	manta_exp_run(&P, &c, &r);
	return r.pitch_mean_rad / D2R;
}

static void test_speed(void)
{
	manta_exp_result r = swim(1.0, 45, 45);
	CHECK(fabs(r.u_mean_mps / 0.37 - 1) < 0.10, "mean speed %.4f m/s, paper 0.37", r.u_mean_mps);
	CHECK(fabs(r.u_max_mps / 0.42 - 1) < 0.10, "max speed %.4f m/s, paper 0.42", r.u_max_mps);
	CHECK(r.u_max_mps > r.u_mean_mps * 1.02, "speed must fluctuate (max %.4f, mean %.4f)",
	      r.u_max_mps, r.u_mean_mps);
	CHECK(r.crank_err_rms_rad < 0.05, "crank tracking %.4f rad rms", r.crank_err_rms_rad);
	printf("1.0 Hz, 45 deg: mean %.4f m/s, max %.4f m/s\n", r.u_mean_mps, r.u_max_mps);
	double u6 = swim(0.6, 45, 45).u_mean_mps, u8 = swim(0.8, 45, 45).u_mean_mps;
	CHECK(u6 < u8 && u8 < r.u_mean_mps, "speed must rise with f: %.3f %.3f %.3f", u6, u8,
	      r.u_mean_mps);
	double u15 = swim(1.0, 15, 15).u_mean_mps, u90 = swim(1.0, 90, 90).u_mean_mps;
	CHECK(r.u_mean_mps > u15 && r.u_mean_mps > u90, "optimum in beta must be interior: %.3f %.3f %.3f",
	      u15, r.u_mean_mps, u90);
}

static void test_yaw(void)
{
	manta_exp_result r = swim(1.0, 60, -60);
	double y = fabs(r.yaw_rate_radps) / D2R;
	CHECK(fabs(y / 68.9 - 1) < 0.15, "pivot yaw rate %.2f deg/s, paper 68.9", y);
	printf("pivot turn: %.2f deg/s\n", y);
}

static void test_pitch(void)
{
	double dive = pitch(0.8, 280), asc = pitch(0.8, 80);
	CHECK(dive < -5, "psi_b 280 deg must dive (pitch %.1f deg)", dive);
	CHECK(asc > 5, "psi_b 80 deg must ascend (pitch %.1f deg)", asc);
	double d6 = pitch(0.6, 280), d10 = pitch(1.0, 280);
	CHECK(fabs(d6) < fabs(dive) && fabs(dive) < fabs(d10), "stable pitch must grow with f: %.1f %.1f %.1f",
	      d6, dive, d10);
	double r = pitch(1.0, 250);
	CHECK(r < -90, "psi_b 250 deg at 1.0 Hz must pitch beyond the vertical (%.1f deg)", r);
	printf("pitch: 0.8 Hz 280 -> %.1f, 80 -> %.1f; 280 at 0.6/1.0 Hz %.1f/%.1f; 1.0 Hz 250 -> %.1f deg\n",
	       dive, asc, d6, d10, r);
}

int main(void)
{
	manta_params_default(&P);
	test_speed();
	test_yaw();
	test_pitch();
	return CHECK_DONE();
}
