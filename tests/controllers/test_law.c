/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_law.c - the pure parts of the controllers: PID with anti-windup and
 * clamp, encoder unwrapping and counts -> rad, the beta phase references, the
 * manta law's signs and start-up, the fish's strategies.
 */
#include "ctrl.h"
#include "../check.h"

#include <stdint.h>
#include <string.h>

static void test_pid(void)
{
	ctrl_pid p;
	ctrl_pid_init(&p, 2.0, 0.0, 0.0, -5.0, 5.0);
	CHECK_NEAR(ctrl_pid_step(&p, 1.0, 0, 0.5, 0.01), 2.5, 1e-12, "P + ff");
	CHECK_NEAR(ctrl_pid_step(&p, 10.0, 0, 0, 0.01), 5.0, 1e-12, "clamp high");
	CHECK(p.saturated, "saturated flag");
	CHECK_NEAR(ctrl_pid_step(&p, -10.0, 0, 0, 0.01), -5.0, 1e-12, "clamp low");
	ctrl_pid_init(&p, 0.0, 0.0, 3.0, -5.0, 5.0);
	CHECK_NEAR(ctrl_pid_step(&p, 0, 0.5, 0, 0.01), 1.5, 1e-12, "D on the given rate");

	/* integral: 1 s of e = 1 at ki = 2 gives 2 */
	ctrl_pid_init(&p, 0.0, 2.0, 0.0, -5.0, 5.0);
	double u = 0;
	for (int k = 0; k < 100; k++)
		u = ctrl_pid_step(&p, 1.0, 0, 0, 0.01);
	CHECK_NEAR(u, 2.0, 0.03, "integral after 1 s");

	/* anti-windup: 100 s pinned at the clamp, then the error reverses: the
	 * output must leave the clamp at once, not after unwinding 100 s */
	ctrl_pid_init(&p, 1.0, 1.0, 0.0, -5.0, 5.0);
	for (int k = 0; k < 10000; k++)
		u = ctrl_pid_step(&p, 10.0, 0, 0, 0.01);
	CHECK_NEAR(u, 5.0, 1e-12, "pinned");
	CHECK(p.ki * p.integ <= 5.0 + 1e-9, "integral term within the range: %g", p.ki * p.integ);
	u = ctrl_pid_step(&p, -1.0, 0, 0, 0.01);
	CHECK(u < 5.0, "leaves the clamp at once after reversal: %g", u);
	/* the integral froze while pinned: it holds what was needed to reach the clamp */
	CHECK(p.integ < 5.0 + 1e-9, "integral frozen while pinned: %g", p.integ);

	/* negative direction too */
	ctrl_pid_init(&p, 1.0, 1.0, 0.0, -5.0, 5.0);
	for (int k = 0; k < 10000; k++)
		u = ctrl_pid_step(&p, -10.0, 0, 0, 0.01);
	CHECK_NEAR(u, -5.0, 1e-12, "pinned low");
	u = ctrl_pid_step(&p, 1.0, 0, 0, 0.01);
	CHECK(u > -5.0, "leaves the low clamp at once: %g", u);
	ctrl_pid_reset(&p);
	CHECK(p.integ == 0, "reset");
}

static void test_unwrap(void)
{
	ctrl_unwrap u;
	memset(&u, 0, sizeof u);
	CHECK(ctrl_unwrap_step(&u, 100) == 100, "first reading as is");
	CHECK(ctrl_unwrap_step(&u, -50) == -50, "small step back");
	memset(&u, 0, sizeof u);
	ctrl_unwrap_step(&u, INT32_MAX - 10);
	int64_t c = ctrl_unwrap_step(&u, INT32_MIN + 5);
	CHECK(c == (int64_t)INT32_MAX + 6, "wrap forward across 2^31: %lld", (long long)c);
	c = ctrl_unwrap_step(&u, INT32_MAX);
	CHECK(c == (int64_t)INT32_MAX, "and back: %lld", (long long)c);
	memset(&u, 0, sizeof u);
	ctrl_unwrap_step(&u, INT32_MIN + 3);
	c = ctrl_unwrap_step(&u, INT32_MAX - 3);
	CHECK(c == (int64_t)INT32_MIN - 4, "wrap backward: %lld", (long long)c);

	CHECK_NEAR(ctrl_counts_to_rad(16384, 16384), CTRL_TWO_PI, 1e-12, "one turn");
	CHECK_NEAR(ctrl_counts_to_rad(-4096, 16384), -CTRL_TWO_PI / 4, 1e-12, "quarter back");
	CHECK_NEAR(ctrl_counts_to_rad(1024, 4096), CTRL_TWO_PI / 4, 1e-12, "fish wheel");
	/* 10 000 turns of a 16384-count encoder: still exact to a count */
	CHECK_NEAR(ctrl_counts_to_rad((int64_t)16384 * 10000 + 1, 16384),
		   10000 * CTRL_TWO_PI + CTRL_TWO_PI / 16384, 1e-9, "many turns");

	CHECK_NEAR(ctrl_wrap_pi(3 * CTRL_TWO_PI + 0.1), 0.1, 1e-12, "wrap");
	CHECK_NEAR(ctrl_wrap_pi(-CTRL_TWO_PI / 2), CTRL_TWO_PI / 2, 1e-12, "wrap -pi -> +pi");
	CHECK_NEAR(ctrl_wrap_pi(-0.75 * CTRL_TWO_PI), 0.25 * CTRL_TWO_PI, 1e-12, "wrap -270 deg");
}

static void test_beta(void)
{
	double g1, g2;
	ctrl_beta_refs(1.0, 45 * CTRL_DEG, &g1, &g2);
	CHECK_NEAR(g2, 1.0, 1e-15, "G2 runs at the phase");
	CHECK_NEAR(g1 - g2, 45 * CTRL_DEG, 1e-15, "G1 leads G2 by beta (theta_G2 = theta_G1 - beta)");
	ctrl_beta_refs(1.0, -60 * CTRL_DEG, &g1, &g2);
	CHECK_NEAR(g1 - g2, -60 * CTRL_DEG, 1e-15, "negative beta: G1 lags");
	/* start-up: a crank 7 turns and 10 deg away keeps its turns */
	double off = ctrl_turn_offset(0.5, 0.5 + 7 * CTRL_TWO_PI + 10 * CTRL_DEG);
	CHECK_NEAR(off, 7 * CTRL_TWO_PI, 1e-9, "turn offset");
	off = ctrl_turn_offset(0.0, -3 * CTRL_TWO_PI - 170 * CTRL_DEG);
	CHECK_NEAR(off, -3 * CTRL_TWO_PI, 1e-9, "turn offset, backward");
}

static mlaw_sp sp_fwd(double f, double beta_l, double beta_r)
{
	mlaw_sp sp = {.f_hz = f, .beta_rad = {beta_l * CTRL_DEG, beta_r * CTRL_DEG}, .depth_m = NAN};
	return sp;
}

static void test_manta_law(void)
{
	mlaw_gains g;
	mlaw c;
	mlaw_out o;
	mlaw_fb fb = {.have_enc = 1, .cpr = 16384};
	mlaw_gains_default(&g);
	mlaw_init(&c, &g);
	mlaw_sp sp = sp_fwd(1.0, 45, 45);

	/* no encoders yet: coast */
	mlaw_fb none = {.cpr = 16384};
	mlaw_step(&c, &sp, &none, 0, &o);
	CHECK(!o.motors_on, "no feedback: motors off");

	/* at rest at 0, first feedback: G2's reference is where it is, G1 must go +45 deg */
	mlaw_step(&c, &sp, &fb, 0, &o);
	CHECK(o.motors_on, "feedback: motors on");
	CHECK_NEAR(o.ref_rad[MLAW_L2], 0, 1e-12, "L2 anchored");
	CHECK_NEAR(o.ref_rad[MLAW_L1], 45 * CTRL_DEG, 1e-12, "L1 ref = G2 + beta");
	CHECK(o.v[MLAW_L1] > 0 && o.v[MLAW_R1] > 0, "G1 lags its reference: positive voltage");
	CHECK_NEAR(o.v[MLAW_L2], g.kff_vs_per_rad * CTRL_TWO_PI, 1e-9, "G2 on its reference: feed-forward only");

	/* the cranks stand still while the reference runs: all lag, all positive */
	for (int k = 0; k < 20; k++)
		mlaw_step(&c, &sp, &fb, 0.005, &o);
	CHECK_NEAR(o.ref_rad[MLAW_L2], 20 * 0.005 * CTRL_TWO_PI, 1e-9, "phase = integral of 2 pi f");
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		CHECK(o.v[j] > 0, "motor %d lagging: V = %g > 0", j, o.v[j]);
	CHECK(o.v[MLAW_L1] <= g.v_max_v && o.v[MLAW_L1] >= g.v_max_v - 1e-9, "clamped at vmax");

	/* a crank a quarter turn ahead of its reference: negative voltage */
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		fb.counts[j] = (int64_t)(o.ref_rad[j] / CTRL_TWO_PI * 16384) + 4096;
	mlaw_step(&c, &sp, &fb, 0.005, &o);
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		CHECK(o.v[j] < 0, "motor %d ahead: V = %g < 0", j, o.v[j]);

	/* measured beta: from the counts */
	fb.counts[MLAW_L1] = 2048 + 16384 * 5, fb.counts[MLAW_L2] = 0;
	fb.counts[MLAW_R1] = 0, fb.counts[MLAW_R2] = 2048;
	mlaw_step(&c, &sp, &fb, 0.005, &o);
	CHECK_NEAR(o.beta_meas_rad[0], 45 * CTRL_DEG, 1e-9, "beta measured left (wrapped)");
	CHECK_NEAR(o.beta_meas_rad[1], -45 * CTRL_DEG, 1e-9, "beta measured right");

	/* pivot turn: beta_l = -beta_r, and a plant that had run before (cranks many turns in) */
	mlaw_init(&c, &g);
	sp = sp_fwd(1.0, 60, -60);
	mlaw_fb fb2 = {.have_enc = 1, .cpr = 16384,
		       .counts = {16384 * 40 + 2731, 16384 * 40, 16384 * 41 - 2731, 16384 * 41}};
	mlaw_step(&c, &sp, &fb2, 0, &o);
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		CHECK(fabs(o.ref_rad[j] - o.pos_rad[j]) < 0.01, "motor %d: no unwinding at start (%g)", j,
		      o.ref_rad[j] - o.pos_rad[j]);
	CHECK_NEAR(o.ref_rad[MLAW_L1] - o.ref_rad[MLAW_L2], 60 * CTRL_DEG, 1e-9, "left beta ref");
	CHECK_NEAR(o.ref_rad[MLAW_R1] - o.ref_rad[MLAW_R2], -60 * CTRL_DEG, 1e-9, "right beta ref");

	/* horizontal DOF: P2 = -P1 = -psi_m sin(phase + psi_b) */
	mlaw_init(&c, &g);
	sp = sp_fwd(1.0, 45, 45);
	sp.psi_m_rad = 20 * CTRL_DEG, sp.psi_b_rad = 90 * CTRL_DEG;
	mlaw_fb fb3 = {.have_enc = 1, .cpr = 16384};
	mlaw_step(&c, &sp, &fb3, 0, &o);
	CHECK_NEAR(o.servo_rad[MLAW_P1], 20 * CTRL_DEG, 1e-9, "psi at phase 0, bias 90");
	CHECK_NEAR(o.servo_rad[MLAW_P2], -o.servo_rad[MLAW_P1], 1e-15, "P2 mirrors P1");
	/* a bias change ramps over psi_ramp (0.5 s) the short way */
	sp.psi_b_rad = -200 * CTRL_DEG;  /* = 160 deg: 70 deg away the short way */
	fb3.have_enc = 0;                /* phase frozen (no feedback) */
	mlaw_step(&c, &sp, &fb3, 0.01, &o);   /* the change is seen: the ramp starts */
	CHECK_NEAR(c.psi_b_rad, 90 * CTRL_DEG, 1e-9, "ramp starts where it was");
	mlaw_step(&c, &sp, &fb3, 0.25, &o);
	CHECK_NEAR(c.psi_b_rad, 125 * CTRL_DEG, 1e-9, "half-way after half the ramp, the short way");
	mlaw_step(&c, &sp, &fb3, 0.5, &o);
	CHECK_NEAR(ctrl_wrap_pi(c.psi_b_rad - sp.psi_b_rad), 0, 1e-9, "at the target after the ramp");

	/* depth hold: too shallow -> more water (angle above b0), too deep -> less */
	mlaw_init(&c, &g);
	sp.depth_m = 1.0;
	mlaw_fb fb4 = {.have_depth = 1, .depth_m = 0.5, .cpr = 16384};
	mlaw_step(&c, &sp, &fb4, 0.01, &o);
	CHECK(o.servo_rad[MLAW_B1] > g.b0_deg * CTRL_DEG, "too shallow: fill (%g deg)", o.servo_rad[MLAW_B1] / CTRL_DEG);
	CHECK_NEAR(o.servo_rad[MLAW_B1], o.servo_rad[MLAW_B2], 1e-15, "B1 = B2");
	fb4.depth_m = 3.0;
	for (int k = 0; k < 5; k++)
		mlaw_step(&c, &sp, &fb4, 0.01, &o);
	CHECK(o.servo_rad[MLAW_B1] < g.b0_deg * CTRL_DEG, "too deep: empty (%g deg)", o.servo_rad[MLAW_B1] / CTRL_DEG);
	CHECK(o.servo_rad[MLAW_B1] >= g.b_lo_deg * CTRL_DEG - 1e-12, "within travel");
	sp.depth_m = NAN;
	mlaw_step(&c, &sp, &fb4, 0.01, &o);
	CHECK_NEAR(o.servo_rad[MLAW_B1], g.b0_deg * CTRL_DEG, 1e-12, "depth off: neutral");
	sp.tail_rad = 0.2;
	mlaw_step(&c, &sp, &fb4, 0.01, &o);
	CHECK_NEAR(o.servo_rad[MLAW_T], 0.2, 1e-15, "tail");
}

static void test_fish_law(void)
{
	flaw_sp sp = {.mode = FLAW_SPIN, .omega_radps = 10, .amp_radps = 5, .nu_radps = 2,
		      .t_on_s = 3.5, .t_off_s = 1.5, .t0_s = 10};
	CHECK_NEAR(flaw_ref(&sp, 11), 10, 0, "spin");
	sp.mode = FLAW_SINE;
	CHECK_NEAR(flaw_ref(&sp, 10), 0, 1e-12, "sine starts at 0 at the line's time");
	CHECK_NEAR(flaw_ref(&sp, 10 + 3.141592653589793 / 4), 5, 1e-9, "sine peak at nu t = pi/2");
	sp.mode = FLAW_BURST;
	CHECK_NEAR(flaw_ref(&sp, 10.1), 10, 0, "burst on");
	CHECK_NEAR(flaw_ref(&sp, 14.0), 0, 0, "burst off");
	CHECK_NEAR(flaw_ref(&sp, 15.2), 10, 0, "second burst");
	sp.mode = FLAW_REST;
	CHECK_NEAR(flaw_ref(&sp, 12), 0, 0, "rest");
	flaw_gains g;
	flaw_gains_default(&g);
	CHECK(g.kff_vs_per_rad * 825 * CTRL_DEG < g.v_max_v, "825 deg/s reachable with feed-forward");
}

int main(void)
{
	test_pid();
	test_unwrap();
	test_beta();
	test_manta_law();
	test_fish_law();
	return check_done("test_law");
}
