/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_invariants.c - with hydrodynamics off the body is a free rigid body:
 * world-frame linear and angular momentum are conserved and the kinetic
 * energy drifts at the integrator's order (RK4: halving dt divides the drift
 * by about 16).  With Fossen's added mass in the mass matrix, the Kirchhoff
 * energy 1/2 nu^T M nu is conserved the same way.
 */
#include "manta/manta.h"
#include "manta_check.h"

#include <math.h>
#include <string.h>

static void free_body(manta_state *s, const double *am)
{
	manta_params p;
	manta_params_default(&p);
	p.hydro_on = 0;
	p.gravity_on = 0;
	if (am)
		memcpy(p.ext.added_mass, am, sizeof p.ext.added_mass);
	manta_init(s, &p, 1.0);
	double v[3] = {0.3, 0.1, -0.05}, w[3] = {0.5, -0.3, 0.8};
	memcpy(s->x.v_b_mps, v, sizeof v);
	memcpy(s->x.w_b_radps, w, sizeof w);
}

/* 1/2 nu^T (M_RB + M_A) nu at nominal fill (r_g = 0). */
static double kirchhoff_energy(const manta_state *s)
{
	const manta_params *p = &s->p;
	double e = 0;
	for (int j = 0; j < 3; j++) {
		double v = s->x.v_b_mps[j], w = s->x.w_b_radps[j];
		e += 0.5 * (p->body.mass_kg + p->ext.added_mass[j]) * v * v;
		e += 0.5 * (p->body.j_kgm2[j] + p->ext.added_mass[3 + j]) * w * w;
	}
	return e;
}

static double run(manta_state *s, double dt, double t_end)
{
	manta_inputs u = {0};
	memset(&u, 0, sizeof u);
	for (int k = 0; k < MANTA_N_SERVOS; k++)
		u.servo_cmd_rad[k] = s->servo_rad[k];
	double e0 = kirchhoff_energy(s), drift = 0;
	long n = lround(t_end / dt);
	for (long k = 0; k < n; k++) {
		manta_step(s, &u, dt);
		drift = fmax(drift, fabs(kirchhoff_energy(s) / e0 - 1));
	}
	return drift;
}

static void test_momenta(void)
{
	static manta_state s;
	double p0[3], l0[3], p1[3], l1[3], ke0, ke1;
	free_body(&s, NULL);
	manta_momenta(&s, p0, l0, &ke0);
	run(&s, 1e-3, 10.0);
	manta_momenta(&s, p1, l1, &ke1);
	double dp = 0, dl = 0, np = 0, nl = 0;
	for (int j = 0; j < 3; j++) {
		dp = fmax(dp, fabs(p1[j] - p0[j])), np = fmax(np, fabs(p0[j]));
		dl = fmax(dl, fabs(l1[j] - l0[j])), nl = fmax(nl, fabs(l0[j]));
	}
	CHECK(dp / np < 1e-9, "linear momentum drift %.3g (rel)", dp / np);
	CHECK(dl / nl < 1e-8, "angular momentum drift %.3g (rel)", dl / nl);
	CHECK(fabs(ke1 / ke0 - 1) < 1e-9, "energy drift %.3g (rel)", ke1 / ke0 - 1);
	printf("free body 10 s at 1 kHz: dp/p %.2g, dL/L %.2g, dE/E %.2g\n", dp / np, dl / nl,
	       ke1 / ke0 - 1);
}

/* Energy error of RK4 scales as dt^4. */
static void test_order(const double *am, const char *what)
{
	static manta_state s;
	free_body(&s, am);
	double e1 = run(&s, 8e-3, 20.0);
	free_body(&s, am);
	double e2 = run(&s, 4e-3, 20.0);
	double ratio = e1 / e2;
	CHECK(ratio > 10 && ratio < 40, "%s: energy drift ratio %.2f for dt halved (want ~16)", what, ratio);
	CHECK(e2 < 1e-6, "%s: energy drift %.3g at dt = 4 ms", what, e2);
	printf("%s: energy drift %.3g (8 ms), %.3g (4 ms), ratio %.1f\n", what, e1, e2, ratio);
}

int main(void)
{
	static const double am[6] = {0.4, 1.5, 3.0, 0.01, 0.02, 0.005};
	test_momenta();
	test_order(NULL, "rigid body");
	test_order(am, "with added mass");
	return CHECK_DONE();
}
