/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_fish.c - the reduced-order fish plant: conservation, stops, extensions. */
#include "fish/fish.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../check.h"

#define DEG (M_PI / 180)

/* Fluid off: the wheel spins up, the tail swings into its stops; linear and
 * angular momentum about the origin stay exactly what they were. */
static void test_momentum(void)
{
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		fish_state s;
		fish_params_default(&p, (fish_robot)r);
		p.fluid_on = 0;
		fish_init(&s, &p, 1);
		fish_set_velocity(&s, 0.05, 0.01, 0.2);
		double L0 = fish_ang_mom(&s), px = s.mom[0], py = s.mom[1];
		fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
		double maxdl = 0, maxdp = 0;
		for (int k = 0; k < 5600; k++) {
			in.wheel_cmd_radps = (k / 700) % 2 ? -825 * DEG : 825 * DEG;
			fish_step(&s, &in, 1e-3);
			maxdl = fmax(maxdl, fabs(fish_ang_mom(&s) - L0));
			maxdp = fmax(maxdp, fmax(fabs(s.mom[0] - px), fabs(s.mom[1] - py)));
		}
		double qd[FISH_NQ];
		fish_qdot(&s, qd);
		printf("robot %s, fluid off: |dL| max %.1e, |dP| max %.1e, wheel %.0f deg/s, body %.1f deg/s, contacts %lu\n",
		       p.name, maxdl, maxdp, qd[5] / DEG, qd[2] / DEG, s.contacts);
		CHECK(maxdl == 0 && maxdp == 0, "momentum drift %g %g", maxdl, maxdp);
		CHECK(fabs(qd[5]) > 700 * DEG, "wheel did not spin up: %g deg/s", qd[5] / DEG);
		if (p.n_seg > 0)
			CHECK(s.contacts > 0, "tail never reached its stop");
		/* the body counter-rotates: about the rotor centre, with the body at rest
		 * initially in translation the body rate has the opposite sign */
	}
}

/* Body at rest, wheel idle, fluid off: a tail thrown against its stop.  The
 * kinetic energy never rises at a contact and drops with restitution < 1. */
static void test_stops(void)
{
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		fish_state s;
		fish_params_default(&p, (fish_robot)r);
		p.fluid_on = 0;
		p.hinge_damp_nms = 0;
		p.rotor_fric_nms = 0;
		p.restitution = 0.5;
		fish_init(&s, &p, 1);
		/* give the first hinge a rate through its momentum */
		s.mom[3] = 2e-4;
		fish_inputs in = {FISH_DRIVE_DUTY, 0, 0};
		double e0 = fish_energy(&s), emax_gain = 0, eprev = e0;
		unsigned long c0 = 0;
		for (int k = 0; k < 20000; k++) {
			fish_step(&s, &in, 1e-3);
			double e = fish_energy(&s);
			if (s.contacts != c0) {
				emax_gain = fmax(emax_gain, (e - eprev) / e0);
				c0 = s.contacts;
			}
			eprev = e;
		}
		double qd[FISH_NQ];
		fish_qdot(&s, qd);
		double e = fish_energy(&s);
		printf("robot %s stops: %lu contacts, energy %.3e -> %.3e J, worst gain at a contact %.1e, final |beta| %.2f deg (stop %.2f)\n",
		       p.name, s.contacts, e0, e, emax_gain, fabs(s.q[3]) / DEG,
		       p.seg[0].beta_max_rad / DEG);
		CHECK(s.contacts > 0, "no contact");
		CHECK(emax_gain <= 1e-9, "energy gained at a stop: %g", emax_gain);
		CHECK(e < e0 * 0.9, "restitution 0.5 did not dissipate: %g -> %g", e0, e);
		CHECK(fabs(s.q[3]) <= p.seg[0].beta_max_rad + 1e-12, "hinge beyond its stop");
	}
}

/* Impacts are arrivals at a stop, not the stop holding a hinge on it.  The
 * wheel spun up at full speed in water presses robot B's plate on its stop
 * for as long as it turns the body: the stop acts every step (contacts)
 * while the plate arrived once, or a few times after bounces.  In straight
 * swimming the plate arrives about twice a period. */
static void test_impacts(void)
{
	fish_params p;
	static fish_state s;
	fish_params_default(&p, FISH_B);
	fish_init(&s, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	for (int k = 0; k < 2000; k++)
		fish_step(&s, &in, 1e-3);
	unsigned long c0 = s.contacts, i0 = s.impacts;
	for (int k = 0; k < 1000; k++)
		fish_step(&s, &in, 1e-3);
	unsigned long dc = s.contacts - c0, di = s.impacts - i0;
	printf("robot B spinning, 2-3 s: %lu stop contacts, %lu impacts\n", dc, di);
	CHECK(dc > 900, "the plate was not held on its stop: %lu contacts in 1000 steps", dc);
	CHECK(di <= 3, "a hinge resting on its stop counted as impacts: %lu", di);
	fish_init(&s, &p, 1);
	in.wheel_cmd_radps = 0;
	i0 = 0;
	for (int k = 0; k < 10000; k++) {
		in.wheel_cmd_radps = 825 * DEG * sin(2 * M_PI * k * 1e-3);
		fish_step(&s, &in, 1e-3);
		if (k == 4999)
			i0 = s.impacts, c0 = s.contacts;
	}
	di = s.impacts - i0, dc = s.contacts - c0;
	printf("robot B swimming, 5-10 s: %lu stop contacts, %lu impacts\n", dc, di);
	CHECK(di >= 10 && di <= 40, "%lu impacts in 5 periods", di);
	CHECK(dc > 5 * di, "the plate never rests on its stop: %lu contacts, %lu impacts", dc, di);
}

/* Degree of rotation of the tail assemblies: the chain at its stops points
 * its trailing edge at 27, 50, 80 deg. */
static void test_geometry(void)
{
	static const double want[] = {0, 27, 50, 80};
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		fish_params_default(&p, (fish_robot)r);
		double x = 0, y = 0, a = 0;
		for (int i = 0; i < p.n_seg; i++) {
			a += p.seg[i].beta_max_rad;
			x += p.seg[i].len_m * cos(a), y += p.seg[i].len_m * sin(a);
		}
		CHECK(fabs(atan2(y, x) / DEG - want[r]) < 1e-6, "robot %s rotation %.3f", p.name,
		      atan2(y, x) / DEG);
		double m = p.body_mass_kg + p.rotor_mass_kg;
		for (int i = 0; i < p.n_seg; i++)
			m += p.seg[i].mass_kg;
		CHECK(fabs(m - p.mass_total_kg) < 1e-12, "mass %g vs Table I %g", m, p.mass_total_kg);
		CHECK(fabs(p.rotor_j_kgm2 - 14.661e-4) < 1e-12, "rotor inertia");
	}
}

/* The wheel: speed mode settles at the command, full duty at ~825 deg/s, and
 * the rotor speed error scales the achieved speed. */
static void test_motor(void)
{
	fish_params p;
	fish_state s;
	fish_params_default(&p, FISH_A);
	p.fluid_on = 0;
	fish_init(&s, &p, 1);
	fish_inputs in = {FISH_DRIVE_DUTY, 1, 0};
	for (int k = 0; k < 3000; k++)
		fish_step(&s, &in, 1e-3);
	fish_outputs o;
	fish_outputs_get(&s, &o);
	printf("full duty: wheel %.1f deg/s relative to the body\n", o.wheel_rate_radps / DEG);
	CHECK(fabs(o.wheel_rate_radps / DEG - 825) < 10, "full duty wheel %.1f", o.wheel_rate_radps / DEG);
	fish_ext_set(&p, "rotor_speed_error", "frac", -0.05);
	fish_init(&s, &p, 1);
	in = (fish_inputs){FISH_DRIVE_SPEED, 0, 600 * DEG};
	for (int k = 0; k < 3000; k++)
		fish_step(&s, &in, 1e-3);
	fish_outputs_get(&s, &o);
	CHECK(fabs(o.wheel_rate_radps / DEG - 570) < 6, "speed error: %.1f deg/s", o.wheel_rate_radps / DEG);
}

/* Extension table: every entry settable by name, neutral values off; gyro bias
 * shows in the gyro and not in the truth; noise is reproducible by seed. */
static void test_extensions(void)
{
	size_t n;
	const plant_ext_desc *t = fish_extensions(&n);
	fish_params p;
	fish_params_default(&p, FISH_C);
	int names = 0;
	for (size_t i = 0; i < n; i++) {
		for (size_t k = 0; k < t[i].n_params; k++) {
			double v;
			CHECK(fish_ext_set(&p, t[i].name, t[i].params[k].name, 0.01) == 0, "set %s", t[i].name);
			CHECK(fish_ext_get(&p, t[i].name, t[i].params[k].name, &v) == 0 && v == 0.01, "get");
		}
		names += !strcmp(t[i].name, "passive_tail") + !strcmp(t[i].name, "wake_memory") +
			 !strcmp(t[i].name, "added_mass") + !strcmp(t[i].name, "rotor_speed_error") +
			 !strcmp(t[i].name, "gyro_bias");
	}
	CHECK(names == 5, "required extensions missing (%d of 5)", names);
	CHECK(fish_ext_set(&p, "nonsense", "x", 1) < 0, "unknown extension accepted");
	CHECK(fish_ext_set(&p, "rotor_speed_error", "frac", 0.5) < 0, "out-of-range value accepted");
	fish_ext_neutral(&p);
	CHECK(p.ext.tail_free == 0 && p.ext.added_mass_scale == 0 && p.ext.wake_tau_s == 0, "neutral");
	fish_params_default(&p, FISH_C);
	fish_ext_set(&p, "gyro_bias", "body_radps", 0.01);
	fish_ext_set(&p, "gyro_noise", "sd_radps", 0.002);
	fish_state a, b;
	fish_init(&a, &p, 42);
	fish_init(&b, &p, 42);
	fish_outputs oa, ob;
	fish_outputs_get(&a, &oa);
	fish_outputs_get(&b, &ob);
	CHECK(oa.gyro_body_radps == ob.gyro_body_radps, "noise not reproducible by seed");
	CHECK(fabs(oa.gyro_body_radps - 0.01) < 0.02 && oa.r_radps == 0, "bias in gyro only");
	/* locking the tail makes it a rigid foil: hinge angles stay at zero */
	fish_params_default(&p, FISH_D);
	fish_ext_set(&p, "passive_tail", "free", 0);
	fish_init(&a, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	for (int k = 0; k < 2000; k++)
		fish_step(&a, &in, 1e-3);
	CHECK(a.q[3] == 0 && a.q[4] == 0, "locked tail moved");
}

/* With the fluid on, the body turns opposite to the wheel and its rotation
 * stalls (the fluid takes the angular momentum): the body rate decays. */
static void test_stall(void)
{
	fish_params p;
	fish_state s;
	fish_params_default(&p, FISH_A);
	fish_init(&s, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	double rmax = 0, qd[FISH_NQ];
	for (int k = 0; k < 15000; k++) {
		fish_step(&s, &in, 1e-3);
		fish_qdot(&s, qd);
		rmax = fmax(rmax, -qd[2]);
	}
	printf("robot A: peak body rate %.1f deg/s, at 15 s %.1f deg/s, heading %.1f deg\n",
	       rmax / DEG, -qd[2] / DEG, -s.q[2] / DEG);
	CHECK(rmax > 20 * DEG, "body hardly turned");
	CHECK(-qd[2] < 0.3 * rmax, "rotation did not stall");
	CHECK(-s.q[2] > 0, "body turned with the wheel");
}

/* A step whose result would not be finite is refused and leaves the state as
 * it was (an absurd shedding gain makes the forces overflow). */
static void test_nonfinite(void)
{
	fish_params p;
	static fish_state s;
	fish_params_default(&p, FISH_B);
	p.shed_gain = 1e300;
	fish_init(&s, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	int rc = 0, k;
	for (k = 0; k < 2000 && rc == 0; k++)
		rc = fish_step(&s, &in, 1e-3);
	int finite = 1;
	for (int j = 0; j < FISH_NQ; j++)
		finite &= isfinite(s.q[j]) && isfinite(s.mom[j]);
	printf("absurd shedding gain: step %d refused (%d), state finite: %d\n", k, rc, finite);
	CHECK(rc == -EDOM, "the overflow was not refused (%d)", rc);
	CHECK(finite, "the refused step left a non-finite state");
}

int main(void)
{
	test_geometry();
	test_momentum();
	test_stops();
	test_impacts();
	test_motor();
	test_extensions();
	test_stall();
	test_nonfinite();
	return check_done("test_fish");
}
