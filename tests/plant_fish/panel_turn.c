/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * panel_turn.c - one robot's turn (wheel at 825 deg/s for 15 s) from rest or
 * from 10 cm/s, with the reduced model and with the panel fidelity side by
 * side: heading, yaw rate, surge and sway of the rotor centre each second,
 * and for the panel fidelity the work its circulatory loads do on the yaw and
 * on the translation.  What makes the panel fidelity turn further from
 * 10 cm/s than from rest (the paper: less).  A diagnostic, not a test.
 *
 * usage: panel_turn ROBOT [--speed]
 */
#include "fish/fish.h"
#include "fish/fish_exp.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180)

static fish_state s[2];
static fish_panel fp;

/* one step of fidelity f (0 reduced, 1 panel) */
static int step(int f, const fish_inputs *in, double dt)
{
	return f ? fish_step_panel(&s[1], &fp, in, dt) : fish_step(&s[0], in, dt);
}

int main(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		fprintf(argc < 2 ? stderr : stdout, "usage: panel_turn A|B|C|D [--speed]\n"
			"  --speed   swim up to 10 cm/s with w(t) = 825 deg/s sin(2 pi t) first\n");
		return argc < 2 ? 2 : 0;
	}
	int rob = fish_robot_from_name(argv[1]), speed = argc > 2 && !strcmp(argv[2], "--speed");
	if (rob < 0 || (argc > 2 && !speed)) {
		fprintf(stderr, "panel_turn: bad robot or option (see --help)\n");
		return 2;
	}
	fish_params p;
	fish_params_default(&p, (fish_robot)rob);
	const double dt = 1e-3;
	if (fish_init(&s[0], &p, 1) || fish_init(&s[1], &p, 1) || fish_panel_init(&fp, &p, dt)) {
		fprintf(stderr, "panel_turn: cannot set up robot %s\n", argv[1]);
		return 1;
	}
	double th0[2], W_yaw = 0, W_tr = 0;
	fish_exp_cfg ec;
	fish_exp_cfg_default(&ec, FISH_EXP_SPEED);
	for (int f = 0; f < 2; f++) {
		double v, t;
		if (speed && fish_exp_swim_up(&s[f], f ? &fp : NULL, &ec, &v, &t))
			return 1;
		th0[f] = s[f].q[2];
	}
	printf("robot %s, turn %s; per second: heading change [deg], yaw rate [deg/s], surge u and sway v [cm/s]\n",
	       p.name, speed ? "from 10 cm/s" : "from rest");
	printf("%4s | %8s %7s %6s %6s | %8s %7s %6s %6s %10s %10s\n", "t_s", "reduced", "rate", "u", "v",
	       "panel", "rate", "u", "v", "W_yaw_J", "W_transl_J");
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 0};
	in.wheel_cmd_radps = 825 * DEG;
	for (long j = 0; j <= 15000; j++) {
		fish_outputs o[2];
		double qd[FISH_NQ];
		for (int f = 0; f < 2; f++)
			fish_outputs_get(&s[f], &o[f]);
		fish_qdot(&s[1], qd);
		/* the held circulatory loads over this step */
		W_yaw += fp.q_circ[2] * qd[2] * dt;
		W_tr += (fp.q_circ[0] * qd[0] + fp.q_circ[1] * qd[1]) * dt;
		if (j % 1000 == 0)
			printf("%4ld | %8.1f %7.1f %6.1f %6.1f | %8.1f %7.1f %6.1f %6.1f %+10.5f %+10.5f\n",
			       j / 1000, -(o[0].theta_rad - th0[0]) / DEG, -o[0].r_radps / DEG,
			       100 * o[0].u_mps, 100 * o[0].v_mps, -(o[1].theta_rad - th0[1]) / DEG,
			       -o[1].r_radps / DEG, 100 * o[1].u_mps, 100 * o[1].v_mps, W_yaw, W_tr);
		for (int f = 0; f < 2; f++)
			if (step(f, &in, dt)) {
				fprintf(stderr, "panel_turn: the %s step failed at %.3f s\n",
					f ? "panel" : "reduced", j * dt);
				return 1;
			}
	}
	return 0;
}
