/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_targets.c - the calibrated plants against the paper's figures, with the
 * issue's tolerances: angles 15 %, times 25 %, orderings exact; and AP_m of
 * the panel method within 0.1.
 *
 * Targets the calibrated model does not meet are listed in known_gaps[] (and
 * in MODEL.md): they are checked and printed as KNOWN GAP, not hidden; any
 * other target that fails fails the test.
 */
#include "fish/fish_exp.h"
#include "fish/panel.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../check.h"

static fish_exp_result res[3][FISH_N_ROBOTS];

static const char *known_gaps[] = {
	NULL, /* none: D's bursts (306.7 deg against 350 +-15 %) pass since the body's yaw inertia was fitted */
};

/* A target: fails the test unless met or listed as a known gap. */
static void target(const char *name, int ok, const char *what)
{
	int known = 0;
	for (size_t i = 0; i < sizeof known_gaps / sizeof known_gaps[0]; i++)
		known |= known_gaps[i] && !strcmp(known_gaps[i], name);
	if (ok && known)
		printf("NOTE known gap '%s' is now met (%s): update known_gaps and MODEL.md\n", name, what);
	else if (!ok && known)
		printf("KNOWN GAP %s: %s\n", name, what);
	else if (!ok) {
		printf("FAIL %s: %s\n", name, what);
		g_fails++;
	}
}
static panel_sim sim;

static const double turn[3][FISH_N_ROBOTS][2] = {
	{{155, -1}, {225, 10.4}, {235, 8.3}, {250, 4.9}},
	{{110, -1}, {204, 11.79}, {224, 7.38}, {295, 4.1}},
	{{110, -1}, {245, 7.5}, {290, 6.3}, {350, 5.6}},
};
static const char *ename[3] = {"rest", "speed", "burst"};

int main(void)
{
	for (int e = 0; e < 3; e++) {
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, (fish_exp_kind)e);
			CHECK(fish_exp_run(&p, &c, &res[e][r]) == 0, "run");
			const fish_exp_result *x = &res[e][r];
			/* bursts: the largest heading change (the robot turns back at each rest) */
			double dth = e == 2 ? x->dtheta_max_deg : x->dtheta_deg;
			printf("%-5s %s: dtheta %6.1f deg (paper %3.0f), t180 %6.2f s (paper %5.2f)\n",
			       ename[e], p.name, dth, turn[e][r][0], x->t180_s, turn[e][r][1]);
			char nm[32], what[96];
			snprintf(nm, sizeof nm, "%s %s dtheta", ename[e], p.name);
			snprintf(what, sizeof what, "%.1f deg vs %.0f +-15%%", dth, turn[e][r][0]);
			target(nm, fabs(dth / turn[e][r][0] - 1) <= 0.15, what);
			snprintf(nm, sizeof nm, "%s %s t180", ename[e], p.name);
			snprintf(what, sizeof what, "%.2f s vs %.2f +-25%%", x->t180_s, turn[e][r][1]);
			if (turn[e][r][1] > 0)
				target(nm, x->t180_s > 0 && fabs(x->t180_s / turn[e][r][1] - 1) <= 0.25, what);
			else
				target(nm, x->t180_s < 0, "must never reach 180 deg");
			if (e > 0) { /* the turn starts from 10 cm/s (Sec. V, Fig. 4; Sec. VI) */
				snprintf(nm, sizeof nm, "%s %s swim-up", ename[e], p.name);
				snprintf(what, sizeof what, "%.3f m/s after %.1f s, must reach 0.095",
					 x->v_start_mps, x->t_swim_s);
				target(nm, x->v_start_mps >= 0.095, what);
			}
		}
		CHECK(res[e][3].t180_s < res[e][2].t180_s && res[e][2].t180_s < res[e][1].t180_s,
		      "%s: t180 not D < C < B", ename[e]);
	}
	/* the paper's mechanism: locked, a tailed robot is a rigid foil and turns less */
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		fish_exp_cfg c;
		static fish_exp_result lk;
		fish_params_default(&p, (fish_robot)r);
		p.ext.tail_free = 0;
		fish_exp_cfg_default(&c, FISH_EXP_REST);
		CHECK(fish_exp_run(&p, &c, &lk) == 0, "run");
		printf("rest  %s: tail locked %6.1f deg, free %6.1f deg\n", p.name, lk.dtheta_deg,
		       res[0][r].dtheta_deg);
		CHECK(res[0][r].dtheta_deg > lk.dtheta_deg, "robot %s: the free tail does not turn it further",
		      p.name);
	}
	const fish_exp_result *s = res[1];
	printf("turning displacement from 10 cm/s: B %.2f C %.2f D %.2f BL\n", s[1].disp_bl,
	       s[2].disp_bl, s[3].disp_bl);
	CHECK(s[3].disp_bl < s[2].disp_bl && s[2].disp_bl < s[1].disp_bl, "turning radius not D < C < B");
	panel_apm_result a, t;
	panel_bodytail_apm(&sim, 0, 0, 64, 100, &a);
	panel_bodytail_apm(&sim, 45 * M_PI / 180, M_PI, 64, 100, &t);
	printf("AP_m rigid %.3f (paper 0.03), tail 45 deg at 180 deg lag %.3f (paper 0.46)\n", a.apm, t.apm);
	CHECK(fabs(a.apm - 0.03) <= 0.1, "rigid AP_m %.3f", a.apm);
	CHECK(fabs(t.apm - 0.46) <= 0.1, "tail AP_m %.3f", t.apm);
	return check_done("test_targets");
}
