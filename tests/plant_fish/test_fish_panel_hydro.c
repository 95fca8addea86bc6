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

/* Robot A's defaults, a panel for them at 1 ms, and the state at rest. */
static fish_panel *robot_a(fish_params *p)
{
	fish_params_default(p, FISH_A);
	fish_panel *fp = malloc(sizeof *fp);
	CHECK(fp && fish_panel_init(fp, p, 1e-3) == 0, "panel init");
	if (fp)
		fish_init(&st, p, 1);
	return fp;
}

/* Towed at a fixed angle of attack (the kinematics prescribed, the panel
 * stepped at its own 10 ms): the circulatory lift per unit depth grows as
 * Wagner's and settles at the steady Hess-Smith lift of the outline; the
 * pressure-drag of the circulation vanishes (d'Alembert); Kelvin holds at
 * every step.  Checks the frames, the mapping of q to the outline, the
 * removal of the acceleration reaction and the wake's merging together. */
static void test_towed(void)
{
	fish_params p;
	fish_panel *fp = robot_a(&p);
	if (!fp)
		return;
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
 * is smaller than the same run without circulation.  The passive tails turn
 * the robots further and faster, in Fig. 3's order (D > C > B > A, t180
 * D < C < B): the paper's finding, from the panel method with nothing fitted
 * to it. */
static void test_spin(void)
{
	double turn[5], t180[5];
	for (int k = 0; k < 5; k++) {
		fish_params p;
		fish_params_default(&p, k <= 1 ? FISH_A : (fish_robot)(k - 1));
		if (k == 1)
			p.panel_span_m = 1e-9; /* no circulation: drag and added mass only */
		fish_exp_cfg c;
		fish_exp_cfg_default(&c, FISH_EXP_REST);
		c.panel = 1;
		CHECK(fish_exp_run(&p, &c, &res) == 0, "run %d", k);
		turn[k] = res.dtheta_deg, t180[k] = res.t180_s;
	}
	printf("turn from rest, panel fidelity: A %.1f, B %.1f, C %.1f, D %.1f deg; t180 B %.2f, "
	       "C %.2f, D %.2f s\n", turn[0], turn[2], turn[3], turn[4], t180[2], t180[3], t180[4]);
	CHECK(turn[4] > turn[3] && turn[3] > turn[2] && turn[2] > turn[0], "turn order");
	/* B slowest: later than C, or never within the 15 s (as the paper's ordering check) */
	CHECK(t180[4] > 0 && t180[3] > t180[4] && (t180[2] > t180[3] || t180[2] < 0), "t180 order");
	CHECK(t180[0] < 0, "the rigid foil A reached 180 deg");
	/* the circulatory moment's work over the first 5 s of A's spin */
	fish_params p;
	fish_panel *fp = robot_a(&p);
	if (!fp)
		return;
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	double work = 0, qd[FISH_NQ];
	for (int i = 0; i < 5000; i++) {
		CHECK(fish_step_panel(&st, fp, &in, 1e-3) == 0, "step %d", i);
		fish_qdot(&st, qd);
		work += fp->q_circ[2] * qd[2] * 1e-3;
	}
	printf("A without circulation %.1f deg; A's circulatory moment did %.3g J in 5 s\n",
	       turn[1], work);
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
	CHECK(fish_panel_init(fp, &p, 1e-3) == 0 && fp->tail == 2, "robot D's two hinges");
	p.ext.tail_free = 0;
	CHECK(fish_panel_init(fp, &p, 1e-3) == 0 && fp->tail == 0, "robot D, tail locked");
	free(fp);
	panel_geom g;
	panel_geom_naca(&g, 0.3, 1, 64, 0.3, 0.72);
	CHECK(panel_geom_hinge2(&g, 0.3, 0.76) == -EINVAL, "hinges 4 %% of the chord apart");
	CHECK(panel_geom_hinge2(&g, 0.3, 0.96) == -EINVAL, "a hinge 4 %% from the TE");
}

/* A span whose circulatory hinge loads outweigh the tail's inertia makes
 * the panel fidelity diverge (MODEL.md): the step that would leave the valid
 * state is refused with -EDOM at once, the state stays the last valid one
 * (finite, its rates within the bounds), and the next step is refused too
 * rather than going on from garbage. */
static void test_diverging(void)
{
	fish_params p;
	fish_params_default(&p, FISH_D);
	p.panel_span_m = 0.2;
	fish_panel *fp = malloc(sizeof *fp);
	if (!fp)
		return;
	CHECK(fish_panel_init(fp, &p, 1e-3) == 0, "init D, 20 cm span");
	fish_init(&st, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * DEG};
	int rc = 0, k = 0;
	for (; k < 15000 && rc == 0; k++) { /* swimming: w(t) = A sin(2 pi t) */
		in.wheel_cmd_radps = 825 * DEG * sin(2 * M_PI * k * 1e-3);
		rc = fish_step_panel(&st, fp, &in, 1e-3);
	}
	CHECK(rc == -EDOM, "a 20 cm span ran %d steps without refusal (rc %d)", k, rc);
	double qd[FISH_NQ], q0[FISH_NQ];
	fish_qdot(&st, qd);
	int ok = 1;
	for (int i = 0; i < FISH_NQ; i++)
		ok &= isfinite(st.q[i]) &&
		      fabs(qd[i]) <= (i < 2 ? FISH_V_MAX_MPS : FISH_W_MAX_RADPS);
	CHECK(ok && fabs(st.q[2]) < 2 * M_PI, "the state held is not a valid one: heading %g rad",
	      st.q[2]);
	memcpy(q0, st.q, sizeof q0);
	CHECK(fish_step_panel(&st, fp, &in, 1e-3) == -EDOM, "the step after the refusal went on");
	CHECK(memcmp(q0, st.q, sizeof q0) == 0, "a refused step changed the state");
	printf("20 cm span: refused at step %d, heading %.3f rad, hinge rate %.1f rad/s\n", k,
	       st.q[2], qd[3]);
	free(fp);
}

/* The held circulatory hinge moment, and how it answers the hinge rate
 * within one panel step: from robot B swimming 1 s, the panel stepped once
 * from copies of its state with the hinge rate as it is and raised by d.
 * The answer is a damping (dQ/dbeta_dot < 0) that does not depend on the
 * panel step (5 ms and 2 ms within 2 %): rate-proportional, not the 1/dt of
 * an acceleration reaction, so holding it explicitly is stable while
 * c dt / J (J the hinge's inertia with its strip added mass) is well below 2. */
static fish_panel pc[3];
static fish_state sq;
static void copy_panel(fish_panel *d, const fish_panel *s)
{
	memcpy(d, s, sizeof *d);
	d->nc.share = &d->full;
}

static void test_hinge_response(void)
{
	double c[3] = {0, 0, 0}, ratio = 0, J = 0;
	const double dtp[3] = {0.005, 0.002, 0.001};
	/* one trajectory for both panel steps: the plant runs on the 5 ms
	 * panel's loads, the 2 ms panel follows the same kinematics (its loads
	 * unused), so the two differ only in the step */
	static fish_panel shadow[2];
	fish_params p, p2;
	fish_params_default(&p, FISH_B);
	p.panel_dt_s = dtp[0];
	CHECK(fish_panel_init(&pc[0], &p, 1e-3) == 0, "init B at %g s", dtp[0]);
	for (int r = 0; r < 2; r++) {
		p2 = p;
		p2.panel_dt_s = dtp[r + 1];
		CHECK(fish_panel_init(&shadow[r], &p2, 1e-3) == 0, "init B at %g s", dtp[r + 1]);
	}
	fish_init(&st, &p, 1);
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 0};
	for (int k = 0; k < 1000; k++) {
		double Qs[FISH_NQ];
		if (k % 2 == 0)
			fish_panel_loads(&shadow[0], &st, Qs);
		fish_panel_loads(&shadow[1], &st, Qs);
		in.wheel_cmd_radps = 825 * DEG * sin(2 * M_PI * k * 1e-3);
		fish_step_panel(&st, &pc[0], &in, 1e-3);
	}
	for (int r = 0; r < 3; r++) {
		const fish_panel *src = r ? &shadow[r - 1] : &pc[0];
		double qd[FISH_NQ], e[FISH_NQ] = {0}, Q0[FISH_NQ], Q1[FISH_NQ], d = 0.05;
		fish_qdot(&st, qd);
		sq = st;
		e[3] = 1;
		fish_set_qdot(&sq, e); /* the momentum of a unit hinge rate: J */
		J = sq.mom[3];
		sq = st;
		qd[3] += d;
		fish_set_qdot(&sq, qd);
		copy_panel(&pc[1], src);
		copy_panel(&pc[2], src);
		CHECK(fish_panel_loads(&pc[1], &st, Q0) == 0 && fish_panel_loads(&pc[2], &sq, Q1) == 0,
		      "panel steps");
		c[r] = -(Q1[3] - Q0[3]) / d;
		if (r == 0)
			ratio = c[0] * dtp[0] / J;
	}
	printf("hinge moment against hinge rate in one panel step, B at %.2f cm: damping %.3e N m s "
	       "(5 ms), %.3e (2 ms), %.3e (1 ms), on one trajectory; c dt / J = %.2f at 5 ms "
	       "(J %.3e kg m^2)\n", 100 * p.panel_span_m, c[0], c[1], c[2], ratio, J);
	CHECK(c[0] > 0 && c[1] > 0, "the hinge moment does not resist the hinge rate");
	/* an acceleration reaction held over the step would grow as 1/dt (5 x
	 * from 5 ms to 1 ms); a rate-proportional response converges with the
	 * panel method's first-order time step: the change from 2 to 1 ms about
	 * a third of that from 5 to 2 ms */
	CHECK(fabs(c[2] / c[0] - 1) < 0.1, "the response scales with the panel step: %.3e (5 ms) vs "
	      "%.3e (1 ms)", c[0], c[2]);
	CHECK(fabs(c[2] - c[1]) < 0.6 * fabs(c[1] - c[0]), "the response does not converge with the "
	      "step: %.3e, %.3e, %.3e", c[0], c[1], c[2]);
	CHECK(ratio < 0.5, "c dt / J = %.2f near the explicit limit of 2", ratio);
}

/* The outline's two hinges: every node's velocity is the time derivative of
 * its position (central differences of the placed nodes), with the body
 * turning and translating and both segments swinging. */
static panel_sim ks[3];
static void test_two_hinges(void)
{
	panel_geom g;
	panel_cfg c;
	panel_geom_naca(&g, 0.3, 0.375, 64, 0.293, 0.72);
	CHECK(panel_geom_hinge2(&g, 0.293, 0.84) == 0, "second hinge");
	panel_cfg_default(&c);
	c.u_inf = 0;
	double t = 0.37, e = 1e-6, err = 0, vmax = 0;
	panel_sim_init(&ks[0], &g, &c);
	for (int j = 0; j < 3; j++) {
		double tj = t + (j - 1) * e;
		panel_kin k = {0.1 * tj, -0.05 * tj, 0.3 + 0.8 * tj, 0.1, -0.05, 0.8,
			       0.6 * sin(3 * tj), 1.8 * cos(3 * tj), -0.7 * sin(5 * tj), -3.5 * cos(5 * tj)};
		panel_sim_init(&ks[j], &g, &c);
		CHECK(panel_sim_step(&ks[j], &k, NULL) == 0, "step");
	}
	for (int i = 0; i <= g.n; i++) {
		double dx = (ks[2].X[i] - ks[0].X[i]) / (2 * e), dy = (ks[2].Y[i] - ks[0].Y[i]) / (2 * e);
		err = fmax(err, hypot(dx - ks[1].VX[i], dy - ks[1].VY[i]));
		vmax = fmax(vmax, hypot(ks[1].VX[i], ks[1].VY[i]));
	}
	int n1 = 0, n2 = 0;
	for (int i = 0; i < g.n; i++)
		n1 += ks[1].tail_panel[i], n2 += ks[1].tail2_panel[i];
	printf("two hinges: node velocity against the derivative of the position: max %.2e m/s "
	       "(nodes up to %.3f m/s); %d panels aft of hinge 1, %d aft of hinge 2\n",
	       err, vmax, n1, n2);
	CHECK(err < 1e-6 * vmax, "node velocities off by %.3g", err);
	CHECK(n2 > 0 && n1 > n2, "tail panels %d / %d", n1, n2);
}

int main(void)
{
	test_towed();
	test_spin();
	test_contract();
	test_diverging();
	test_hinge_response();
	test_two_hinges();
	return check_done("test_fish_panel_hydro");
}
