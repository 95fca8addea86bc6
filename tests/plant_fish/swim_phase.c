/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * swim_phase.c - the straight-swimming analysis of one fish robot, with the
 * tail's properties changed one at a time: what sets the phase of the last
 * tail gyro against the body gyro (the paper: 170-180 deg), and where the
 * body's yaw oscillation turns.  A diagnostic, not a test.
 *
 * usage: swim_phase ROBOT [--stop-scale K] [--restitution E] [--depth-scale K]
 *                         [--mass-scale K] [--hinge-damp NMS] [--com-x M] [--amp-scale K]
 *                         [--tail-xc F] [--trace]
 *
 * The wheel runs omega(t) = 825 deg/s sin(2 pi t) for 30 s (--amp-scale scales
 * the 825 deg/s, which the paper does not give); the last 15 s
 * are analysed on the first harmonic of the forcing.  It prints the phase,
 * the body's and the last hinge's amplitudes, the share of time the hinge
 * lies at its stop, and the point about which the body turns (where the
 * first harmonic of its lateral velocity, v + r x, vanishes), and the mean
 * speed over the last 15 s.
 */
#include "fish/fish.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180)

static void usage(FILE *f)
{
	fprintf(f, "usage: swim_phase A|B|C|D [--stop-scale K] [--restitution E] [--depth-scale K]\n"
		   "                  [--mass-scale K] [--hinge-damp NMS] [--com-x M] [--amp-scale K]\n"
		   "                  [--tail-xc F] [--trace]\n"
		   "  --stop-scale K    hinge stops times K (the tail's degree of rotation)\n"
		   "  --restitution E   hinge stop restitution in [0, 1]\n"
		   "  --depth-scale K   tail plate depths times K\n"
		   "  --mass-scale K    tail segment masses and inertias times K\n"
		   "  --hinge-damp NMS  viscous hinge friction [N m s/rad]\n"
		   "  --com-x M         body centre of mass ahead of the rotor centre [m]\n"
		   "                    (default: the planform ellipse's, -0.0725; the paper\n"
		   "                    puts the robot's at the gyro, just ahead of the motor)\n"
		   "  --amp-scale K     the wheel's speed amplitude times K (default 825 deg/s;\n"
		   "                    the motor saturates, so the body's swing grows less)\n"
		   "  --tail-xc F       the last segment's mass as one point at F of its length\n"
		   "                    from the hinge (default: spread as a plate's), 0 < F <= 1\n"
		   "  --trace           body and last-tail gyro, hinge angle, 28-29 s\n");
}

int main(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		usage(argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	int rob = fish_robot_from_name(argv[1]);
	if (rob < 0) {
		fprintf(stderr, "swim_phase: unknown robot '%s' (A, B, C or D)\n", argv[1]);
		return 2;
	}
	double stop = 1, res = -1, depth = 1, mass = 1, damp = -1, comx = NAN, ampk = 1, tailxc = NAN;
	int trace = 0;
	for (int i = 2; i < argc; i++) {
		double *v = NULL;
		if (!strcmp(argv[i], "--trace")) {
			trace = 1;
			continue;
		}
		if (!strcmp(argv[i], "--stop-scale"))
			v = &stop;
		else if (!strcmp(argv[i], "--restitution"))
			v = &res;
		else if (!strcmp(argv[i], "--depth-scale"))
			v = &depth;
		else if (!strcmp(argv[i], "--mass-scale"))
			v = &mass;
		else if (!strcmp(argv[i], "--hinge-damp"))
			v = &damp;
		else if (!strcmp(argv[i], "--com-x"))
			v = &comx;
		else if (!strcmp(argv[i], "--tail-xc"))
			v = &tailxc;
		else if (!strcmp(argv[i], "--amp-scale"))
			v = &ampk;
		char *end = NULL;
		if (!v || i + 1 >= argc || (*v = strtod(argv[i + 1], &end), end == argv[i + 1] || *end) ||
		    !isfinite(*v) || (v != &res && v != &damp && v != &comx && !(*v > 0)) ||
		    (v == &comx && fabs(*v) > 0.15) || (v == &tailxc && *v > 1)) {
			fprintf(stderr, "swim_phase: bad option or value at '%s'\n", argv[i]);
			usage(stderr);
			return 2;
		}
		i++;
	}
	fish_params p;
	fish_params_default(&p, (fish_robot)rob);
	if (p.n_seg == 0) {
		fprintf(stderr, "swim_phase: robot %s has no tail\n", argv[1]);
		return 2;
	}
	p.tail_rot_max_rad *= stop;
	for (int j = 0; j < p.n_seg; j++) {
		p.seg[j].beta_max_rad *= stop;
		p.seg[j].h_root_m *= depth, p.seg[j].h_tip_m *= depth;
		p.seg[j].mass_kg *= mass, p.seg[j].j_root_kgm2 *= mass;
	}
	if (res >= 0)
		p.restitution = res > 1 ? 1 : res;
	if (damp >= 0)
		p.hinge_damp_nms = damp;
	if (!isnan(tailxc)) { /* the last segment's mass as a point at tailxc of its length */
		fish_seg *g = &p.seg[p.n_seg - 1];
		g->xc_m = tailxc * g->len_m, g->j_root_kgm2 = g->mass_kg * g->xc_m * g->xc_m;
	}
	if (!isnan(comx)) { /* the same solid ellipse, moved: its yaw inertia about the rotor centre */
		double a = 0.5 * 0.365, b = 0.5 * p.body_width_m;
		p.body_xc_m = comx;
		p.body_j_kgm2 = p.body_mass_kg * ((a * a + b * b) / 4 + comx * comx);
	}
	static fish_state s;
	if (fish_init(&s, &p, 1)) {
		fprintf(stderr, "swim_phase: the changed robot is not valid\n");
		return 1;
	}
	const double dt = 1e-3, nu = 2 * M_PI, amp = 825 * DEG * ampk;
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 0};
	double br = 0, bi = 0, tr = 0, ti = 0, ar = 0, ai = 0, vr = 0, vi = 0;
	long n = 0, at_stop = 0;
	int j = p.n_seg - 1;
	double x15 = 0, y15 = 0, vmean = 0; /* mean speed over 15-30 s */
	for (long k = 0; k <= 30000; k++) {
		double t = k * dt;
		fish_outputs o;
		fish_outputs_get(&s, &o);
		if (k == 15000)
			x15 = o.x_m, y15 = o.y_m;
		if (k == 30000)
			vmean = hypot(o.x_m - x15, o.y_m - y15) / 15;
		if (t >= 15) {
			double c = cos(nu * t), sn = sin(nu * t), b = o.beta_rad[j];
			br += o.gyro_body_radps * c, bi += o.gyro_body_radps * sn;
			tr += o.gyro_tail_radps[j] * c, ti += o.gyro_tail_radps[j] * sn;
			vr += o.v_mps * c, vi += o.v_mps * sn;
			ar += b * c, ai += b * sn;
			n++;
			if (fabs(b) > 0.98 * p.seg[j].beta_max_rad)
				at_stop++;
			if (trace && t >= 28 && t < 29 && k % 20 == 0)
				printf("t %.2f s  body %7.1f  tail %7.1f deg/s  hinge %6.1f deg\n", t,
				       o.gyro_body_radps / DEG, o.gyro_tail_radps[j] / DEG, b / DEG);
		}
		in.wheel_cmd_radps = amp * sin(nu * t);
		if (fish_step(&s, &in, dt)) {
			fprintf(stderr, "swim_phase: the plant step failed at %.3f s\n", t);
			return 1;
		}
	}
	double d = fmod((atan2(ti, tr) - atan2(bi, br)) / DEG + 540, 360) - 180;
	/* v + r x = 0 on the first harmonic: x = -v / r, complex */
	double den = br * br + bi * bi;
	double xr = -(vr * br + vi * bi) / den, xi = -(vi * br - vr * bi) / den;
	printf("robot %s: stop %.1f deg, restitution %.2f, depth x %.2f, mass x %.2f, hinge friction %.3g N m s, "
	       "body centre of mass %+.4f m, wheel amplitude %.0f deg/s\n",
	       p.name, p.seg[j].beta_max_rad / DEG, p.restitution, depth, mass, p.hinge_damp_nms,
	       p.body_xc_m, amp / DEG);
	printf("phase of the last tail gyro against the body gyro  %6.1f deg (paper 170-180)\n", fabs(d));
	printf("body yaw amplitude %.1f deg, last hinge amplitude %.1f deg, at its stop %.1f %% of the time\n",
	       2 * sqrt(den) / n / nu / DEG, 2 * hypot(ar, ai) / n / DEG, 100.0 * at_stop / n);
	printf("mean speed over 15-30 s %.3f m/s (the paper's robots swam up to 0.10)\n", vmean);
	printf("the body turns about x = %.3f m (%+.3f m in quadrature) from the rotor centre, "
	       "forward positive; the body's trailing edge is at %.3f m\n",
	       xr, xi, p.x_nose_m - p.body_len_m);
	return 0;
}
