/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_fish_panel_hydro.c - the fish plant with the panel fidelity: the
 * circulatory loads of the panel method on the moving planform.
 */
#include "fish/fish.h"
#include "fish/fish_exp.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../check.h"

#define DEG (M_PI / 180)

static fish_state st;
static fish_exp_result res;

/* Towed at a fixed angle of attack (the kinematics prescribed, the panel
 * stepped at its own 10 ms): the circulatory lift per unit depth grows as
 * Wagner's and settles at the steady Hess-Smith lift of the outline; the
 * pressure-drag of the circulation vanishes (d'Alembert); Kelvin holds at
 * every step.  Checks the frames, the mapping of q to the outline, the
 * removal of the acceleration reaction and the wake's merging together. */
static void test_towed(void)
{
	fish_params p;
	fish_params_default(&p, FISH_A);
	fish_panel *fp = malloc(sizeof *fp);
	CHECK(fp && fish_panel_init(fp, &p, 1e-3) == 0, "panel init");
	if (!fp)
		return;
	fish_init(&st, &p, 1);
	st.q[2] = 30 * DEG; /* any heading: the loads turn with it */
	double U = 1, al = 4 * DEG, th = st.q[2];
	double vx = U * cos(th - al), vy = U * sin(th - al); /* moving ahead and to port */
	double Q[FISH_NQ], kel = 0, lift = 0, drag = 0, c = p.length_total_m;
	int steps = 2000; /* 20 s: 55 chords */
	for (int i = 0; i < steps; i++) {
		fish_set_velocity(&st, U * cos(al), -U * sin(al), 0);
		CHECK(fish_panel_loads(fp, &st, Q) == 0, "panel step %d", i);
		double g = fabs(fp->full.last.gamma_b) + fabs(fp->full.last.gamma_wake);
		kel = fmax(kel, fabs(panel_total_circulation(&fp->full)) / (g > 0 ? g : 1));
		st.q[0] += vx * 0.01, st.q[1] += vy * 0.01;
		/* lift: normal to the velocity, towards the low-pressure side */
		lift = (-Q[0] * vy + Q[1] * vx) / U / fp->span_m;
		drag = (Q[0] * vx + Q[1] * vy) / U / fp->span_m;
	}
	panel_geom g;
	double cl_ref, cm;
	panel_geom_naca(&g, 0.30, 1, p.panel_n, p.x_nose_m / c, 0);
	panel_steady(&g, al, &cl_ref, &cm);
	double cl = fabs(lift) / (0.5 * p.rho_kgm3 * U * U * c);
	printf("towed at 4 deg, 55 chords: CL %.4f (steady Hess-Smith %.4f, %+.1f %%), "
	       "drag/lift %.4f, Kelvin %.1e, wake %d vortices, %lu merges\n",
	       cl, cl_ref, 100 * (cl / cl_ref - 1), drag / lift, kel, fp->full.nw, fp->full.merges);
	CHECK(fabs(cl / cl_ref - 1) < 0.03, "CL %.4f against %.4f", cl, cl_ref);
	CHECK(fabs(drag / lift) < 0.02, "circulatory drag %.4f of the lift", drag / lift);
	CHECK(kel < 1e-12, "Kelvin residual %.1e", kel);
	CHECK(fp->full.merges > 0, "the wake was never bounded");
	/* the sense of the lift: moving to port, the flow meets the port side,
	 * and the lift pushes to starboard */
	double side = -Q[0] * sin(th) + Q[1] * cos(th); /* body-frame y, starboard positive */
	CHECK(side > 0, "lift to port (%.3f N)", side);
	free(fp);
}

/* Robot A spins up from rest (wheel 825 deg/s for 15 s).  The rigid foil's
 * shed vorticity resists the rotation on average (the paper's stall and its
 * AP_m of about 0.03): the circulatory moment does negative work, and the turn
 * is smaller than the same run without circulation.  Robot B's passive tail
 * turns it further than A (Fig. 3's ordering), without a gain of energy. */
static void test_spin(void)
{
	double turn[3];
	for (int k = 0; k < 3; k++) {
		fish_params p;
		fish_params_default(&p, k == 2 ? FISH_B : FISH_A);
		if (k == 1)
			p.panel_span_m = 1e-9; /* no circulation: drag and added mass only */
		fish_exp_cfg c;
		fish_exp_cfg_default(&c, FISH_EXP_REST);
		c.panel = 1;
		CHECK(fish_exp_run(&p, &c, &res) == 0, "run %d", k);
		turn[k] = res.dtheta_deg;
	}
	/* the circulatory moment's work over the first 5 s of A's spin */
	fish_params p;
	fish_params_default(&p, FISH_A);
	fish_panel *fp = malloc(sizeof *fp);
	CHECK(fp && fish_panel_init(fp, &p, 1e-3) == 0, "panel init");
	if (!fp)
		return;
	fish_init(&st, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	double work = 0, qd[FISH_NQ];
	for (int i = 0; i < 5000; i++) {
		CHECK(fish_step_panel(&st, fp, &in, 1e-3) == 0, "step %d", i);
		fish_qdot(&st, qd);
		work += fp->q_circ[2] * qd[2] * 1e-3;
	}
	printf("turn from rest, panel fidelity: A %.1f deg (no circulation %.1f), B %.1f deg; "
	       "A's circulatory moment did %.3g J in 5 s\n", turn[0], turn[1], turn[2], work);
	CHECK(work < 0, "the circulation assisted the rigid foil's spin (%g J)", work);
	CHECK(turn[0] < 0.8 * turn[1], "no stall from the shed vorticity: %.1f vs %.1f", turn[0],
	      turn[1]);
	CHECK(turn[2] > turn[0], "B's tail did not help: %.1f vs A %.1f", turn[2], turn[0]);
	free(fp);
}

/* Fluid off: the held loads are zero and momentum is conserved exactly, as
 * in the reduced plant; the same run twice is bit-identical; a robot with two
 * free hinges is refused; a step other than the panel's is refused. */
static void test_contract(void)
{
	fish_params p;
	fish_params_default(&p, FISH_B);
	fish_panel *fp = malloc(sizeof *fp);
	if (!fp)
		return;
	p.fluid_on = 0;
	CHECK(fish_panel_init(fp, &p, 1e-3) == 0, "init B");
	fish_init(&st, &p, 1);
	fish_set_velocity(&st, 0.05, 0.01, 0.2);
	double L0 = fish_ang_mom(&st);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	for (int i = 0; i < 3000; i++)
		fish_step_panel(&st, fp, &in, 1e-3);
	CHECK(fish_ang_mom(&st) == L0, "fluid off: L drifted by %g", fish_ang_mom(&st) - L0);
	CHECK(fish_step_panel(&st, fp, &in, 2e-3) == -EINVAL, "a step of 2 ms was taken");
	double h[2];
	for (int k = 0; k < 2; k++) {
		fish_params_default(&p, FISH_B);
		fish_panel_init(fp, &p, 1e-3);
		fish_init(&st, &p, 1);
		for (int i = 0; i < 2000; i++) {
			in.wheel_cmd_radps = 825 * DEG * sin(2 * M_PI * i * 1e-3);
			fish_step_panel(&st, fp, &in, 1e-3);
		}
		h[k] = st.q[2] + st.q[3] + st.q[0];
	}
	CHECK(h[0] == h[1], "two runs differ: %.17g %.17g", h[0], h[1]);
	fish_params_default(&p, FISH_D);
	CHECK(fish_panel_init(fp, &p, 1e-3) == -ENOTSUP, "robot D's two hinges accepted");
	p.ext.tail_free = 0;
	CHECK(fish_panel_init(fp, &p, 1e-3) == 0, "robot D with its tail locked refused");
	free(fp);
}

int main(void)
{
	test_towed();
	test_spin();
	test_contract();
	return check_done("test_fish_panel_hydro");
}
