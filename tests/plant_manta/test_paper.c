/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_paper.c - the paper's reported behaviour (issue part 6): speed at
 * 1.0 Hz / 45 deg within 10 %, maximum speed within 10 %, pivot-turn yaw rate
 * within 15 %, speed rising with f, an interior optimum in beta, the pitch
 * signs of Fig. 12, the forward roll of Fig. 15 at 240-260 deg only (1.0 Hz),
 * and the roll of Fig. 16 phase III: peak nose-down pitch rate 72.3 deg/s and
 * minimum pitch radius 205 mm, both within 20 % (the tolerances of
 * `hil reproduce manta`).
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

/* Stable pitch (Fig. 15): 30 s, as `hil reproduce manta`, so that a roll just
 * past the threshold (its bottleneck at the vertical takes 15-25 s) is seen
 * as a roll and not read as a pitch beyond the vertical. */
static manta_exp_result pitch_run(double f, double psib_deg)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, f, 60 * D2R);
	c.psi_m_rad = 40 * D2R;
	c.psi_b_rad = psib_deg * D2R;
	c.t_end_s = 30.0;
	manta_exp_run(&P, &c, &r);
	return r;
}

static double pitch(double f, double psib_deg)
{
	return pitch_run(f, psib_deg).pitch_mean_rad / D2R;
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
	/* Fig. 15 at 1.0 Hz: "as psi_b is set between 240 and 260 deg the pitch
	 * angle exceeds 90 deg and the robotic manta performs a smooth forward roll" */
	for (int b = 240; b <= 260; b += 10) {
		manta_exp_result r = pitch_run(1.0, b);
		int fwd = r.rolled && r.pitch_turn_rad < 0;
		CHECK(fwd || r.pitch_mean_rad / D2R < -90,
		      "psi_b %d deg at 1.0 Hz must roll forward or pass the vertical (pitch %.1f deg, turn %.0f deg)",
		      b, r.pitch_mean_rad / D2R, r.pitch_turn_rad / D2R);
	}
	for (int b = 220; b <= 280; b += 60) {
		manta_exp_result r = pitch_run(1.0, b);
		CHECK(!r.rolled && fabs(r.pitch_mean_rad / D2R) <= 90,
		      "psi_b %d deg at 1.0 Hz must hold a stable pitch within 90 deg (%.1f deg, rolled %d)", b,
		      r.pitch_mean_rad / D2R, r.rolled);
	}
	printf("pitch: 0.8 Hz 280 -> %.1f, 80 -> %.1f; 280 at 0.6/1.0 Hz %.1f/%.1f deg\n", dive, asc, d6,
	       d10);
}

/* Fig. 16: 1.0 Hz, psi_b 260 -> 80 -> 260 deg; the roll of phase III. */
static void test_fig16(void)
{
	manta_exp_cfg c;
	manta_exp_result r;
	manta_exp_cfg_default(&c, 1.0, 60 * D2R);
	c.psi_m_rad = 40 * D2R;
	c.psi_b_rad = 260 * D2R;
	c.t_end_s = 18.0;
	c.n_switch = 2;
	c.switch_t_s[0] = 6.0, c.switch_psi_b_rad[0] = 80 * D2R;
	c.switch_t_s[1] = 12.0, c.switch_psi_b_rad[1] = 260 * D2R;
	c.metric_t0_s = 12.0;
	manta_exp_run(&P, &c, &r);
	double q = r.pitch_rate_down_max_radps / D2R;
	CHECK(fabs(q / 72.3 - 1) <= 0.20, "Fig. 16 peak nose-down pitch rate %.1f deg/s, paper 72.3", q);
	CHECK(isfinite(r.pitch_radius_min_m) && fabs(r.pitch_radius_min_m / 0.205 - 1) <= 0.20,
	      "Fig. 16 minimum pitch radius %.3f m, paper 0.205", r.pitch_radius_min_m);
	printf("Fig. 16 phase III: %.1f deg/s, radius %.3f m\n", q, r.pitch_radius_min_m);
}

int main(void)
{
	manta_params_default(&P);
	test_speed();
	test_yaw();
	test_pitch();
	test_fig16();
	return CHECK_DONE();
}
