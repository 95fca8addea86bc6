/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_ext.c - the extension table: the required terms are there with named
 * parameters; at their neutral values the model is the base model bit for
 * bit; away from neutral each term changes the motion the way it should.
 */
#include "manta/manta_exp.h"
#include "manta_check.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define D2R 0.017453292519943295

static const char *required[] = {"added_mass", "buoyancy", "delay", "torque_sat", "film_slack"};

static void test_table(void)
{
	size_t n;
	const plant_ext_desc *t = manta_extensions(&n);
	manta_params p;
	manta_params_default(&p);
	for (size_t r = 0; r < sizeof required / sizeof required[0]; r++) {
		int found = 0;
		for (size_t i = 0; i < n; i++)
			found |= !strcmp(t[i].name, required[r]);
		CHECK(found, "extension %s missing", required[r]);
	}
	for (size_t i = 0; i < n; i++)
		for (size_t j = 0; j < t[i].n_params; j++) {
			char name[96];
			double v;
			snprintf(name, sizeof name, "%s.%s", t[i].name, t[i].params[j].name);
			CHECK(manta_ext_get(&p, name, &v) == 0, "%s not addressable", name);
			CHECK(v == t[i].params[j].neutral, "%s default %g is not neutral %g", name, v,
			      t[i].params[j].neutral);
			CHECK(t[i].params[j].lo <= t[i].params[j].hi, "%s range", name);
			CHECK(manta_ext_set(&p, name, 0.5) == 0 && manta_ext_get(&p, name, &v) == 0 && v == 0.5,
			      "%s set/get", name);
		}
	CHECK(manta_ext_set(&p, "added_mass.nope", 1) == -ENOENT, "unknown name accepted");
}

/* A 3 s forward swim, returning the final true state. */
static manta_outputs swim(const manta_params *p, double f, double beta_deg)
{
	static manta_state s;
	manta_inputs u = {0};
	manta_ctrl c;
	memset(&u, 0, sizeof u);
	manta_init(&s, p, 0.75);
	manta_ctrl_init(&c);
	u.servo_cmd_rad[MANTA_B1] = s.servo_rad[MANTA_B1];
	u.servo_cmd_rad[MANTA_B2] = s.servo_rad[MANTA_B2];
	double w[2] = {6.283185307179586 * f, 6.283185307179586 * f}, phi[4];
	for (int k = 0; k < 3000; k++) {
		double t = k * 1e-3;
		phi[0] = phi[2] = w[0] * t + beta_deg * D2R;
		phi[1] = phi[3] = w[0] * t;
		manta_ctrl_update(&c, p, &s.y, phi, w, 1e-3, &u);
		manta_step(&s, &u, 1e-3);
	}
	return s.y;
}

static void test_neutral_is_base(void)
{
	manta_params a, b;
	manta_params_default(&a);
	b = a;
	manta_ext_neutral(&b);
	manta_outputs ya = swim(&a, 1.0, 45), yb = swim(&b, 1.0, 45);
	CHECK(!memcmp(ya.p_w_m, yb.p_w_m, sizeof ya.p_w_m) && !memcmp(ya.q_wb, yb.q_wb, sizeof ya.q_wb),
	      "neutral extensions must reproduce the base model exactly");
}

static void test_effects(void)
{
	manta_params b, p;
	manta_params_default(&b);
	manta_outputs y0 = swim(&b, 1.0, 45);
	p = b;
	manta_ext_set(&p, "added_mass.X_udot_kg", 1.5);
	manta_outputs y = swim(&p, 1.0, 45);
	CHECK(y.p_w_m[0] < y0.p_w_m[0] - 0.01, "surge added mass must slow the start: %.4f vs %.4f m",
	      y.p_w_m[0], y0.p_w_m[0]);
	p = b;
	manta_ext_set(&p, "buoyancy.cb_x_m", 0.01);
	y = swim(&p, 1.0, 45);
	CHECK(y.rpy_rad[1] > y0.rpy_rad[1] + 0.02, "CB forward must pitch nose up: %.3f vs %.3f rad",
	      y.rpy_rad[1], y0.rpy_rad[1]);
	p = b;
	/* 5 % of the weight either way (the range's ends): the flat body's heave drag and the
	 * broadside film hold the vertical speed to a few cm/s in 3 s */
	manta_ext_set(&p, "buoyancy.excess", 0.05);
	y = swim(&p, 1.0, 45);
	CHECK(y.p_w_m[2] < y0.p_w_m[2] - 0.05, "positive buoyancy must rise: z %.3f vs %.3f m",
	      y.p_w_m[2], y0.p_w_m[2]);
	p = b;
	manta_ext_set(&p, "buoyancy.excess", -0.05);
	y = swim(&p, 1.0, 45);
	CHECK(y.p_w_m[2] > y0.p_w_m[2] + 0.05, "negative buoyancy must sink: z %.3f vs %.3f m",
	      y.p_w_m[2], y0.p_w_m[2]);
	p = b;
	manta_ext_set(&p, "torque_sat.tau_max_Nm", 0.1);
	y = swim(&p, 1.0, 45);
	CHECK(y.p_w_m[0] < 0.8 * y0.p_w_m[0], "torque saturation must cost distance: %.3f vs %.3f m",
	      y.p_w_m[0], y0.p_w_m[0]);
	p = b;
	manta_ext_set(&p, "film_slack.gain", 1.0);
	manta_outputs ys = swim(&p, 1.0, 10), ys0 = swim(&b, 1.0, 10);
	manta_outputs yl = swim(&p, 1.0, 90), yl0 = swim(&b, 1.0, 90);
	double loss_s = 1 - ys.p_w_m[0] / ys0.p_w_m[0], loss_l = 1 - yl.p_w_m[0] / yl0.p_w_m[0];
	CHECK(loss_s > 0.15 && loss_l < 0.02, "slack must act at small beta only: loss %.3f at 10, %.3f at 90",
	      loss_s, loss_l);
}

/* The delay holds every command back by delay / dt ticks; between whole ticks
 * the command is the linear blend of the two around it. */
static double delay_run(double delay_s, int *first)
{
	static manta_state s;
	manta_params p;
	manta_params_default(&p);
	manta_ext_set(&p, "delay.delay_s", delay_s);
	manta_init(&s, &p, 0.5);
	manta_inputs u = {0};
	memset(&u, 0, sizeof u);
	u.servo_cmd_rad[MANTA_B1] = s.servo_rad[MANTA_B1];
	u.servo_cmd_rad[MANTA_B2] = s.servo_rad[MANTA_B2];
	double i30 = 0;
	*first = -1;
	for (int k = 0; k < 60; k++) {
		u.motor_v[0] = k >= 10 ? 1.0 : 0.0;   /* below the current limit */
		manta_step(&s, &u, 1e-3);
		if (*first < 0 && s.motor_i_a[0] > 1e-6)
			*first = k;
		if (k == 30)
			i30 = s.motor_i_a[0];
	}
	return i30;
}

static void test_delay(void)
{
	int first, first_half;
	double i_whole = delay_run(0.020, &first);
	CHECK(first == 30, "current must start 20 ticks after the command (tick %d)", first);
	double i_half = delay_run(0.0205, &first_half);
	CHECK(first_half == 30, "20.5 ms: current must start at tick 30 (tick %d)", first_half);
	CHECK(i_half > 0.3 * i_whole && i_half < 0.7 * i_whole,
	      "20.5 ms: half the voltage in the first tick, current %.4f A vs %.4f A", i_half, i_whole);
}

int main(void)
{
	test_table();
	test_neutral_is_base();
	test_effects();
	test_delay();
	return CHECK_DONE();
}
