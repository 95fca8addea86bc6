/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_closed_loop.c - the manta controller's law on the manta plant, in
 * process (no CAN): the plant steps at 1 kHz, the law runs every 5 ms on the
 * plant's encoder counts and its depth, as the bridge would give them, and
 * holds its commands for the period.  Checks that the plant's measured beta
 * is the commanded beta (the sign convention), that forward swimming reaches
 * the plant's steady speed, that the pivot turn yaws, and that depth hold
 * moves the robot toward the commanded depth.
 */
#include "ctrl.h"
#include "../check.h"

#include "manta/manta.h"
#include "manta/manta_exp.h"

#include <string.h>

typedef struct run {
	manta_params p;
	manta_state s;
	manta_inputs u;
	mlaw law;
	mlaw_fb fb;
	ctrl_unwrap uw[MLAW_N_MOTORS];
	double t;
} run;

static void run_init(run *r)
{
	mlaw_gains g;
	memset(r, 0, sizeof *r);
	manta_params_default(&r->p);
	manta_init(&r->s, &r->p, 0.75);
	mlaw_gains_default(&g);
	mlaw_init(&r->law, &g);
	r->fb.cpr = r->p.motor.enc_cpr;
	manta_step(&r->s, &r->u, 1e-3);   /* first outputs */
}

/* Advance by t_s with setpoint sp; callback per control period. */
static void run_for(run *r, const mlaw_sp *sp, double t_s,
		    void (*each)(void *ctx, const run *r), void *ctx)
{
	long n = lround(t_s / 5e-3);
	for (long k = 0; k < n; k++) {
		mlaw_out o;
		for (int j = 0; j < MLAW_N_MOTORS; j++)
			r->fb.counts[j] = ctrl_unwrap_step(&r->uw[j], (int32_t)r->s.y.enc_counts[j]);
		r->fb.have_enc = 1;
		r->fb.have_depth = 1;
		r->fb.depth_m = r->s.y.depth_m;
		mlaw_step(&r->law, sp, &r->fb, r->t > 0 ? 5e-3 : 0, &o);
		for (int j = 0; j < MLAW_N_MOTORS; j++)
			r->u.motor_v[j] = o.v[j];
		for (int j = 0; j < MLAW_N_SERVOS; j++)
			r->u.servo_cmd_rad[j] = o.servo_rad[j];
		for (int i = 0; i < 5; i++)
			manta_step(&r->s, &r->u, 1e-3);
		r->t += 5e-3;
		if (each)
			each(ctx, r);
	}
}

typedef struct stats {
	double t_from;
	double want[2];   /* commanded betas */
	double beta_err2[2], n;
	double u_sum, t_first, t_last;
	double yaw_prev, yaw_unw;
	int started;
} stats;

static void collect(void *ctx, const run *r)
{
	stats *st = ctx;
	const manta_outputs *y = &r->s.y;
	if (r->t < st->t_from)
		return;
	if (!st->started) {
		st->started = 1;
		st->yaw_prev = y->rpy_rad[2];
		st->t_first = r->t;
	}
	st->yaw_unw += ctrl_wrap_pi(y->rpy_rad[2] - st->yaw_prev);
	st->yaw_prev = y->rpy_rad[2];
	st->t_last = r->t;
	st->u_sum += manta_exp_horiz_speed(y);
	st->n += 1;
}

static void beta_err(void *ctx, const run *r)
{
	stats *st = ctx;
	collect(ctx, r);
	if (r->t < st->t_from)
		return;
	const double *c = r->s.y.crank_rad;
	double el = ctrl_wrap_pi(c[MANTA_L1] - c[MANTA_L2] - st->want[0]);
	double er = ctrl_wrap_pi(c[MANTA_R1] - c[MANTA_R2] - st->want[1]);
	st->beta_err2[0] += el * el;
	st->beta_err2[1] += er * er;
}

static void test_forward_and_pivot(void)
{
	static run r;
	run_init(&r);
	mlaw_sp sp = {.f_hz = 1.0, .beta_rad = {45 * CTRL_DEG, 45 * CTRL_DEG}, .depth_m = NAN};
	stats st = {.t_from = 7.0};
	st.want[0] = sp.beta_rad[0], st.want[1] = sp.beta_rad[1];
	run_for(&r, &sp, 10.0, beta_err, &st);
	double rms_l = sqrt(st.beta_err2[0] / st.n) / CTRL_DEG, rms_r = sqrt(st.beta_err2[1] / st.n) / CTRL_DEG;
	double u = st.u_sum / st.n;
	printf("forward 1 Hz / 45 deg: plant beta error rms %.2f / %.2f deg, speed %.3f m/s (last 3 s)\n",
	       rms_l, rms_r, u);
	CHECK(rms_l < 3 && rms_r < 3, "plant's beta = commanded beta: rms %.2f %.2f deg", rms_l, rms_r);
	CHECK(fabs(u - 0.37) < 0.037, "steady speed 0.37 m/s +- 10 %%: %.3f", u);

	/* pivot turn: beta_l = -beta_r = 60 deg */
	sp.beta_rad[0] = 60 * CTRL_DEG, sp.beta_rad[1] = -60 * CTRL_DEG;
	stats pv = {.t_from = r.t + 5.0};
	pv.want[0] = sp.beta_rad[0], pv.want[1] = sp.beta_rad[1];
	run_for(&r, &sp, 8.0, beta_err, &pv);
	rms_l = sqrt(pv.beta_err2[0] / pv.n) / CTRL_DEG, rms_r = sqrt(pv.beta_err2[1] / pv.n) / CTRL_DEG;
	double yaw_rate = pv.yaw_unw / (pv.t_last - pv.t_first) / CTRL_DEG;
	printf("pivot 60/-60 deg: beta error rms %.2f / %.2f deg, yaw rate %.1f deg/s (plant reference 68.9)\n",
	       rms_l, rms_r, yaw_rate);
	CHECK(rms_l < 3 && rms_r < 3, "pivot betas tracked: %.2f %.2f deg", rms_l, rms_r);
	CHECK(fabs(fabs(yaw_rate) - 68.9) < 0.15 * 68.9, "pivot yaw rate 68.9 deg/s +- 15 %%: %.1f", yaw_rate);
}

static void test_depth(void)
{
	static run r;
	run_init(&r);
	double d0 = r.s.y.depth_m;
	mlaw_sp sp = {.f_hz = 0, .depth_m = d0 + 0.3};
	run_for(&r, &sp, 40.0, NULL, NULL);
	double d1 = r.s.y.depth_m;
	printf("depth hold: %.3f m -> %.3f m after 40 s (want %.3f)\n", d0, d1, sp.depth_m);
	CHECK(fabs(d1 - sp.depth_m) < 0.1, "depth hold within 0.1 m: %.3f, want %.3f", d1, sp.depth_m);
}

int main(void)
{
	test_forward_and_pivot();
	test_depth();
	return check_done("test_closed_loop");
}
