/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_panel.c - the panel method against analytic (unsteady) aerodynamics. */
#include "fish/panel.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "../check.h"

static panel_sim sim;
#define DEG (M_PI / 180)

/* Steady Hess-Smith against thin-airfoil theory with the thickness factor of
 * symmetric Joukowski sections, CL = 2 pi (1 + 0.77 t/c) sin(alpha). */
static void test_steady(void)
{
	panel_geom g;
	double cl, cm;
	for (int i = 0; i < 2; i++) {
		double t = i ? 0.12 : 0.06, a = 4 * DEG;
		panel_geom_naca(&g, t, 1, 128, 0.25, 0);
		panel_steady(&g, a, &cl, &cm);
		double ref = 2 * M_PI * (1 + 0.77 * t) * sin(a);
		printf("steady NACA00%02.0f alpha=4: CL %.4f, thin-airfoil %.4f, CM_c/4 %.4f\n",
		       t * 100, cl, ref, cm);
		CHECK(fabs(cl / ref - 1) < 0.02, "steady CL %.4f vs %.4f", cl, ref);
		CHECK(fabs(cm) < 0.02, "CM about c/4 %.4f should be ~0", cm);
	}
}

/* Impulsive start at 2 deg: CL(s)/CL_steady against R.T. Jones' Wagner
 * function for s >= 1 semichord, and Kelvin's theorem at every step. */
static void test_wagner(void)
{
	panel_geom g;
	panel_cfg c;
	double clss, cm, worst = 0, kel = 0;
	panel_geom_naca(&g, 0.06, 1, 100, 0.25, 0);
	panel_steady(&g, 2 * DEG, &clss, &cm);
	panel_cfg_default(&c);
	c.dt = 0.02;
	c.wake_max = 400;
	panel_sim_init(&sim, &g, &c);
	panel_motion m = {PANEL_IMPULSIVE, 0, 0, 0, 2 * DEG, 0, 0};
	for (int i = 0; i <= 600; i++) {
		panel_kin k;
		panel_loads L;
		panel_motion_kin(&m, i * c.dt, &k);
		panel_sim_step(&sim, &k, &L);
		double sumabs = fabs(L.gamma_b);
		for (int j = 0; j < sim.nw; j++)
			sumabs += fabs(sim.wg[j]);
		double kr = fabs(panel_total_circulation(&sim)) / (sumabs > 0 ? sumabs : 1);
		if (kr > kel)
			kel = kr;
		double s = 2 * L.t;
		if (s >= 1) {
			double e = fabs(L.cl / clss - panel_wagner_jones(s));
			if (e > worst)
				worst = e;
		}
	}
	printf("Wagner: max |CL/CLss - phi_Jones(s)| over s in [1, 24] = %.4f; Kelvin max rel %.1e; merges %lu\n",
	       worst, kel, sim.merges);
	CHECK(worst < 0.03, "Wagner deviation %.4f", worst);
	CHECK(kel < 1e-13, "Kelvin residual %.2e", kel);
	CHECK(sim.merges > 0 && sim.nw == 400, "wake not bounded");
}

/* Harmonic heave or pitch: first harmonic of CL over the last two periods
 * against Theodorsen. */
static void theodorsen_case(int pitch, double k, int n, int wake_max, double t_c)
{
	panel_geom g;
	panel_cfg c;
	double xp = 0.25; /* pitch axis at the quarter chord: a = -1/2 */
	panel_geom_naca(&g, t_c, 1, n, pitch ? xp : 0.5, 0);
	panel_cfg_default(&c);
	double w = 2 * k; /* U = 1, b = 1/2 */
	int per_steps = 160, nper = 5;
	c.dt = 2 * M_PI / w / per_steps;
	c.wake_max = wake_max;
	panel_sim_init(&sim, &g, &c);
	double amp = pitch ? 1.0 * DEG : 0.02;
	panel_motion m = {pitch ? PANEL_PITCH : PANEL_HEAVE, w, pitch ? 0 : amp, pitch ? amp : 0, 0,
			  0, 0};
	double complex acc = 0;
	int cnt = 0;
	for (int i = 0; i < per_steps * nper; i++) {
		panel_kin kk;
		panel_loads L;
		double t = i * c.dt;
		panel_motion_kin(&m, t, &kk);
		panel_sim_step(&sim, &kk, &L);
		if (i >= per_steps * (nper - 2)) {
			acc += L.cl * cexp(-I * w * t);
			cnt++;
		}
	}
	/* motion is amp*sin(wt) = Re(-i amp e^{iwt}): divide by -i amp */
	double complex model = 2.0 * acc / cnt / (-I * (pitch ? amp : amp / 0.5));
	double re, im;
	panel_theodorsen_cl(k, pitch ? -0.5 : 0, pitch, &re, &im);
	double complex th = re + I * im;
	double ea = cabs(model) / cabs(th) - 1;
	double ep = carg(model / th) / DEG;
	printf("Theodorsen %s k=%.2f (%d panels, wake %d): |CL| panel %.4f theory %.4f (%+.1f%%), phase panel %.1f theory %.1f (%+.1f deg)\n",
	       pitch ? "pitch" : "heave", k, n, wake_max, cabs(model), cabs(th), 100 * ea,
	       carg(model) / DEG,
	       carg(th) / DEG, ep);
	CHECK(fabs(ea) < 0.05, "%s k=%.2f amplitude off by %.1f%%", pitch ? "pitch" : "heave", k,
	      100 * ea);
	CHECK(fabs(ep) < 5, "%s k=%.2f phase off by %.1f deg", pitch ? "pitch" : "heave", k, ep);
}

static void test_added_mass(void)
{
	panel_geom g;
	double m[3][3];
	panel_geom_ellipse(&g, 1, 1, 160);
	panel_added_mass(&g, 1, m);
	printf("circle a=1: m11 %.4f m22 %.4f (pi), m66 %.2e (0)\n", m[0][0], m[1][1], m[2][2]);
	CHECK(fabs(m[0][0] / M_PI - 1) < 0.01 && fabs(m[1][1] / M_PI - 1) < 0.01, "circle");
	CHECK(fabs(m[2][2]) < 1e-6, "circle yaw added mass %.2e", m[2][2]);
	panel_geom_ellipse(&g, 1, 0.5, 160);
	panel_added_mass(&g, 1, m);
	double r11 = M_PI * 0.25, r22 = M_PI, r66 = M_PI * 0.75 * 0.75 / 8;
	printf("ellipse 1x0.5: m11 %.4f (%.4f) m22 %.4f (%.4f) m66 %.4f (%.4f)\n", m[0][0], r11,
	       m[1][1], r22, m[2][2], r66);
	CHECK(fabs(m[0][0] / r11 - 1) < 0.01, "ellipse m11");
	CHECK(fabs(m[1][1] / r22 - 1) < 0.01, "ellipse m22");
	CHECK(fabs(m[2][2] / r66 - 1) < 0.02, "ellipse m66");
	CHECK(fabs(m[0][1]) < 1e-9 && fabs(m[0][2]) < 1e-9, "ellipse couplings");
}

/* The four readings of the Fig. 14 lag: the relative ones pass the lag
 * through (negated for a lead); the absolute ones give a hinge motion beta
 * with |beta| = A_t whose absolute tail angle a0 + beta lags (leads) the body
 * by the lag, and coincide with the relative ones at 0 and 180 deg. */
static void test_lag_readings(void)
{
	const double a0 = 15 * DEG, amps[] = {16 * DEG, 30 * DEG, 45 * DEG};
	double worst_amp = 0, worst_ph = 0;
	for (int i = 0; i < 3; i++)
		for (int lag = 0; lag <= 180; lag += 5) {
			double L = lag * DEG, A = amps[i];
			CHECK(panel_rel_lag(PANEL_LAG_REL, a0, A, L) == L, "lag reading changes the lag");
			CHECK(panel_rel_lag(PANEL_LEAD_REL, a0, A, L) == -L, "lead is not the negated lag");
			for (int lead = 0; lead < 2; lead++) {
				double h = panel_rel_lag(lead ? PANEL_LEAD_ABS : PANEL_LAG_ABS, a0, A, L);
				double complex beta = A * cexp(-I * h), abs_tail = a0 + beta;
				double want = lead ? L : -L;
				if (lag == 0 || lag == 180)
					CHECK(fabs(remainder(h - L, 2 * M_PI)) < 1e-12,
					      "absolute reading at %d deg differs from the relative one", lag);
				double dp = fabs(remainder(carg(abs_tail) - want, 2 * M_PI));
				double da = fabs(cabs(beta) - A);
				worst_amp = da > worst_amp ? da : worst_amp;
				worst_ph = dp > worst_ph ? dp : worst_ph;
			}
		}
	CHECK(worst_amp < 1e-12 && worst_ph < 1e-9,
	      "absolute readings: |beta| off by %.2e rad, phase off by %.2e rad", worst_amp, worst_ph);
	printf("lag readings: absolute phase within %.1e rad, |beta| within %.1e rad\n", worst_ph,
	       worst_amp);
}

int main(int argc, char **argv)
{
	(void)argv;
	test_lag_readings();
	test_steady();
	test_added_mass();
	test_wagner();
	double ks[] = {0.1, 0.5, 1.0};
	for (int i = 0; i < 3; i++)
		theodorsen_case(0, ks[i], 120, 480, 0.04);
	for (int i = 0; i < 3; i++)
		theodorsen_case(1, ks[i], 120, 480, 0.04);
	/* the real-time configuration: 64 panels, wake bounded at 128 */
	theodorsen_case(0, 0.5, 64, 128, 0.04);
	if (argc > 1)
		return 0;
	return check_done("test_panel");
}
