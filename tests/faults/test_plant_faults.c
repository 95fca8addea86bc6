/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_plant_faults.c - the plants' fault parameters (fault.*, set while
 * the plant runs by a scenario's plant and actuator faults), each checked
 * for its exact effect on the plant through the calls the fault layer uses:
 *   manta: a locked rotor holds its crank (rate 0, no back-EMF: the stall
 *          current at the driver's limit) and lets it go; a torn fin's
 *          force scales with the film area left (exactly: Morison's normal
 *          force is linear in the area); a water current is seen as the
 *          flow relative to the body (Galilean: at rest in a current the
 *          body feels what it feels moving against still water) and carries
 *          a coasting robot with it;
 *   fish:  a current seen as the flow relative to its links (the same
 *          Galilean check) that carries it when it coasts; a stuck hinge keeps its angle bit for bit and, freed, starts at
 *          the rate 0 (to rounding) with the body's velocity carried on; a broken stop lets
 *          the hinge past its stop up to 80 deg; a damaged bearing's torque
 *          is its viscous and dry friction exactly; a locked wheel turns
 *          with the body.
 */
#include "fish/fish.h"
#include "manta/manta.h"
#include "manta/manta_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int fails;
#define CHECK(c, ...)                                                              \
	do {                                                                       \
		if (!(c)) {                                                        \
			fails++;                                                   \
			fprintf(stderr, "%s:%d: FAIL %s: ", __FILE__, __LINE__, #c); \
			fprintf(stderr, __VA_ARGS__);                              \
			fputc('\n', stderr);                                       \
		}                                                                  \
	} while (0)

static void manta_drive(manta_inputs *u, double v)
{
	memset(u, 0, sizeof *u);
	for (int j = 0; j < MANTA_N_MOTORS; j++)
		u->motor_v[j] = v, u->motor_mode[j] = MANTA_MOTOR_VOLTAGE;
}

static void test_locked_rotor(void)
{
	manta_params p;
	manta_params_default(&p);
	manta_state s;
	CHECK(manta_init(&s, &p, 0.5) == 0, "init");
	manta_inputs u;
	manta_drive(&u, 4.0);
	for (int k = 0; k < 500; k++)
		manta_step(&s, &u, 1e-3);
	CHECK(fabs(s.x.crank_radps[MANTA_L1]) > 1, "the crank turns before the fault (%g)", s.x.crank_radps[0]);
	CHECK(manta_ext_set(&s.p, "fault.locked.L1", 1) == 0, "set");
	manta_step(&s, &u, 1e-3);
	double held = s.x.crank_rad[MANTA_L1];
	int still = 1;
	for (int k = 0; k < 300; k++) {
		manta_step(&s, &u, 1e-3);
		still &= s.x.crank_rad[MANTA_L1] == held && s.x.crank_radps[MANTA_L1] == 0 &&
			 s.y.enc_vel_radps[MANTA_L1] == 0;
	}
	CHECK(still, "a locked crank moved");
	/* no back-EMF: (4 V - 0) / 2 ohm = 2 A, the driver's limit */
	CHECK(fabs(s.motor_i_a[MANTA_L1] - fmin(4.0 / p.motor.r_ohm, p.motor.i_max_a)) < 1e-9,
	      "stall current %g", s.motor_i_a[MANTA_L1]);
	CHECK(fabs(s.x.crank_radps[MANTA_R1]) > 1, "the other cranks go on");
	CHECK(manta_ext_set(&s.p, "fault.locked.L1", 0) == 0, "clear");
	for (int k = 0; k < 200; k++)
		manta_step(&s, &u, 1e-3);
	CHECK(fabs(s.x.crank_radps[MANTA_L1]) > 1, "the freed crank turns again (%g)", s.x.crank_radps[0]);
	CHECK(manta_ext_set(&s.p, "fault.locked.L1", 2) != 0, "a flag of 2 taken");
}

static void test_fin_damage(void)
{
	manta_params p;
	manta_params_default(&p);
	manta_state s;
	manta_init(&s, &p, 0.5);
	manta_inputs u;
	manta_drive(&u, 4.0);
	for (int k = 0; k < 400; k++)
		manta_step(&s, &u, 1e-3);
	s.x.v_b_mps[0] = 0.2;   /* some flow over the fins */
	manta_linkage_rot rot;
	manta_linkage_prepare(&s.p.link, &rot);
	double f0[3], m0[3], q0[2], f1[3], m1[3], q1[2], fr[3], mr[3], qr[2];
	manta_fin_side(&s.p, &rot, 0, &s.x, 0, 0, f0, m0, q0);
	manta_fin_side(&s.p, &rot, 1, &s.x, 0, 0, fr, mr, qr);
	CHECK(fabs(f0[2]) > 1e-3, "the left fin makes a force (%g N)", f0[2]);
	manta_params d = s.p;
	CHECK(manta_ext_set(&d, "fault.fin_lost.L", 0.3) == 0, "set");
	manta_fin_side(&d, &rot, 0, &s.x, 0, 0, f1, m1, q1);
	double e = 0;
	for (int j = 0; j < 3; j++)
		e = fmax(e, fmax(fabs(f1[j] - 0.7 * f0[j]), fabs(m1[j] - 0.7 * m0[j])));
	e = fmax(e, fmax(fabs(q1[0] - 0.7 * q0[0]), fabs(q1[1] - 0.7 * q0[1])));
	CHECK(e < 1e-12 * (1 + fabs(f0[2])), "30 %% lost: the force is not 70 %% of it (off by %g)", e);
	double g[3], gm[3], gq[2];
	manta_fin_side(&d, &rot, 1, &s.x, 0, 0, g, gm, gq);
	CHECK(!memcmp(g, fr, sizeof g) && !memcmp(gm, mr, sizeof gm), "the right fin changed");
	CHECK(manta_ext_set(&d, "fault.fin_lost.R", 1.5) != 0, "a share of 1.5 taken");
}

static void test_current(void)
{
	manta_params p;
	manta_params_default(&p);
	/* Galilean: at rest in a 0.2 m/s current from the north (the water
	 * going south) against moving 0.2 m/s north in still water: the same
	 * fluid force */
	manta_state a, b;
	manta_init(&a, &p, 0.5);
	manta_init(&b, &p, 0.5);
	manta_ext_set(&a.p, "fault.current.n_mps", -0.2);
	b.x.v_b_mps[0] = 0.2;   /* level, heading north: body x is north */
	manta_inputs u;
	manta_drive(&u, 0);
	for (int j = 0; j < MANTA_N_MOTORS; j++)
		u.motor_mode[j] = MANTA_MOTOR_COAST;
	double va = a.x.v_b_mps[0], vb = b.x.v_b_mps[0];
	manta_step(&a, &u, 1e-3);
	manta_step(&b, &u, 1e-3);
	double da = a.x.v_b_mps[0] - va, db = b.x.v_b_mps[0] - vb;
	CHECK(da < 0 && fabs(da - db) < 1e-9 * fabs(db), "dv %g in the current, %g in still water", da, db);
	CHECK(fabs(a.x.p_w_m[0]) < fabs(b.x.p_w_m[0]), "the body in the current moved as fast as the other");
	/* carried: without weight and buoyancy (which make a coasting manta
	 * glide up on its fins), coasting for 30 s it drifts south with the water */
	manta_init(&a, &p, 0.5);
	a.p.gravity_on = 0;
	manta_ext_set(&a.p, "fault.current.n_mps", -0.2);
	for (int k = 0; k < 30000; k++)
		manta_step(&a, &u, 1e-3);
	double vn = a.x.v_b_mps[0] * (1 - 2 * (a.x.q_wb[2] * a.x.q_wb[2] + a.x.q_wb[3] * a.x.q_wb[3]));
	CHECK(a.x.p_w_m[0] < -2 && vn < -0.1, "not carried by the current: %g m north, %g m/s", a.x.p_w_m[0], vn);
	CHECK(manta_ext_set(&a.p, "fault.current.e_mps", 9) != 0, "a 9 m/s current taken");
}

static void test_fish_current(void)
{
	/* Galilean, as for the manta: at rest in a 0.1 m/s current from the
	 * north (the water going south) against moving 0.1 m/s north in still
	 * water (robot A, heading north: body x is north) */
	fish_params p;
	fish_params_default(&p, FISH_A);
	fish_state a, b;
	fish_init(&a, &p, 1);
	fish_init(&b, &p, 1);
	fish_ext_set(&a.p, "fault", "current.n_mps", -0.1);
	fish_set_velocity(&b, 0.1, 0, 0);
	fish_inputs in = {.mode = FISH_DRIVE_COAST};
	double ma = a.mom[0], mb = b.mom[0];
	fish_step(&a, &in, 1e-3);
	fish_step(&b, &in, 1e-3);
	double da = a.mom[0] - ma, db = b.mom[0] - mb;
	CHECK(da < 0 && fabs(da - db) < 1e-9 * fabs(db), "dp %g in the current, %g in still water", da, db);
	/* carried: coasting 60 s, it drifts south with the water */
	for (int k = 0; k < 60000; k++)
		fish_step(&a, &in, 1e-3);
	double qd[FISH_NQ];
	fish_qdot(&a, qd);
	CHECK(a.q[0] < -2 && qd[0] < -0.07, "not carried: %g m north, %g m/s", a.q[0], qd[0]);
	CHECK(fish_ext_set(&a.p, "fault", "current.e_mps", 7) != 0, "a 7 m/s current taken");
}

static void fish_state_at(fish_state *s, fish_robot r)
{
	fish_params p;
	fish_params_default(&p, r);
	fish_init(s, &p, 1);
	fish_inputs in = {.mode = FISH_DRIVE_SPEED, .wheel_cmd_radps = 0};
	for (int k = 0; k < 2000; k++) {   /* the wheel swung: the tail moves */
		in.wheel_cmd_radps = 12 * sin(2 * M_PI * 1.0 * k * 1e-3);
		fish_step(s, &in, 1e-3);
	}
}

static int fish_set(fish_state *s, const char *name, double v)
{
	fish_params p = s->p;
	if (fish_ext_set(&p, "fault", name, v))
		return -1;
	return fish_set_params_live(s, &p);
}

static void test_hinges(void)
{
	fish_state s;
	fish_state_at(&s, FISH_D);
	fish_inputs in = {.mode = FISH_DRIVE_SPEED};
	CHECK(fish_set(&s, "hinge_stuck.tail1", 1) == 0, "set");
	double b1 = s.q[3], qd[FISH_NQ];
	int held = 1;
	double tmax = 0;
	for (int k = 0; k < 1000; k++) {
		in.wheel_cmd_radps = 12 * sin(2 * M_PI * (2 + k * 1e-3));
		CHECK(fish_step(&s, &in, 1e-3) == 0, "step");
		held &= s.q[3] == b1;
		tmax = fmax(tmax, fabs(s.q[4] - 0));
	}
	CHECK(held, "a stuck hinge moved");
	CHECK(tmax > 0.05, "the other hinge stopped too (%g)", tmax);
	fish_qdot(&s, qd);
	double before[FISH_NQ];
	memcpy(before, qd, sizeof qd);
	CHECK(fish_set(&s, "hinge_stuck.tail1", 0) == 0, "clear");
	fish_qdot(&s, qd);
	double e = 0;
	for (int j = 0; j < FISH_NQ; j++)
		e = fmax(e, fabs(qd[j] - before[j]));
	CHECK(fabs(qd[3]) < 1e-12 && e < 1e-9, "freed: the velocities jumped by %g (hinge rate %g)", e, qd[3]);

	/* a broken stop: the hinge swings past it, to 80 deg at most */
	fish_state_at(&s, FISH_B);
	double stop = s.p.seg[0].beta_max_rad, big = 0;
	CHECK(fish_set(&s, "hinge_broken.tail1", 1) == 0, "set");
	for (int k = 0; k < 4000; k++) {
		in.wheel_cmd_radps = 14 * sin(2 * M_PI * (2 + k * 1e-3));
		fish_step(&s, &in, 1e-3);
		big = fmax(big, fabs(s.q[3]));
	}
	CHECK(big > stop + 0.05 && big <= FISH_BROKEN_STOP_RAD + 1e-12, "broken stop: %g (stop %g)", big, stop);
}

static void test_wheel(void)
{
	fish_state s, t;
	fish_state_at(&s, FISH_A);
	t = s;
	fish_inputs in = {.mode = FISH_DRIVE_DUTY, .duty = 0.6};
	CHECK(fish_set(&t, "bearing.viscous_nms", 2e-4) == 0 && fish_set(&t, "bearing.coulomb_nm", 3e-3) == 0,
	      "set");
	fish_step(&s, &in, 1e-3);
	fish_step(&t, &in, 1e-3);
	double qd[FISH_NQ];
	fish_qdot(&t, qd);
	double w = qd[5], ke = t.p.motor_ke_vs;
	double healthy = ke * (t.duty * t.p.motor_vbat_v - ke * w) / t.p.motor_r_ohm - t.p.rotor_fric_nms * w;
	double want = healthy - 2e-4 * w - 3e-3 * w / sqrt(w * w + 0.0025);
	CHECK(fabs(t.tau_m_nm - want) < 1e-15 + 1e-12 * fabs(want), "bearing torque %.9g, want %.9g", t.tau_m_nm,
	      want);
	CHECK(fabs(t.tau_m_nm) < fabs(s.tau_m_nm) || w * t.tau_m_nm < 0, "friction did not brake");
	/* locked: the wheel turns with the body, and freed starts at rest on it */
	CHECK(fish_set(&s, "wheel_locked", 1) == 0, "set");
	double psi = s.q[5];
	int held = 1;
	for (int k = 0; k < 500; k++) {
		fish_step(&s, &in, 1e-3);
		fish_qdot(&s, qd);
		held &= s.q[5] == psi && qd[5] == 0;
	}
	CHECK(held, "a locked wheel turned on the body");
	CHECK(fish_set(&s, "wheel_locked", 0) == 0, "clear");
	fish_qdot(&s, qd);
	CHECK(fabs(qd[5]) < 1e-12, "freed wheel rate %g", qd[5]);
	fish_step(&s, &in, 1e-3);
	fish_qdot(&s, qd);
	CHECK(qd[5] != 0, "the freed wheel does not turn");
	CHECK(fish_set(&s, "wheel_locked", -1) != 0, "a flag of -1 taken");
}

int main(void)
{
	test_locked_rotor();
	test_fin_damage();
	test_current();
	test_fish_current();
	test_hinges();
	test_wheel();
	if (fails)
		fprintf(stderr, "%d check(s) failed\n", fails);
	else
		printf("plant faults: locked rotor, fin damage, current, hinges, bearing, locked wheel: ok\n");
	return fails != 0;
}
