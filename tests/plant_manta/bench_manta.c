/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * bench_manta.c - cost of one manta plant step and the free-running
 * real-time factor (not a test: timing belongs on the host, not in CI).
 *
 *   bench_manta [seconds-of-simulated-time, default 10]
 *
 * Runs the 1.0 Hz / 45 deg forward swim with the reference controller at the
 * 1 kHz tick, at the default strip count and at a few others.
 */
#include "manta/manta_exp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* One free-running swim: wall time of the plant steps and of the whole loop. */
static void bench_once(int strips, double sim_s, double *t_plant_s, double *wall_s)
{
	static manta_state s;
	manta_params p;
	manta_inputs u = {0};
	manta_ctrl c;
	manta_params_default(&p);
	p.fin.n_strips = strips;
	manta_init(&s, &p, 0.75);
	manta_ctrl_init(&c);
	memset(&u, 0, sizeof u);
	u.servo_cmd_rad[MANTA_B1] = s.servo_rad[MANTA_B1];
	u.servo_cmd_rad[MANTA_B2] = s.servo_rad[MANTA_B2];
	long n = (long)(sim_s * 1000);
	double w[2] = {6.283185307179586, 6.283185307179586}, phi[4], t_plant = 0;
	double t0 = now_s();
	for (long k = 0; k < n; k++) {
		double t = k * 1e-3;
		phi[0] = phi[2] = w[0] * t + 0.7853981633974483;
		phi[1] = phi[3] = w[0] * t;
		manta_ctrl_update(&c, &p, &s.y, phi, w, 1e-3, &u);
		double a = now_s();
		manta_step(&s, &u, 1e-3);
		t_plant += now_s() - a;
	}
	*wall_s = now_s() - t0;
	*t_plant_s = t_plant;
}

/* Best of three runs (the host is shared: the minimum is the cost, the rest
 * is other load). */
static void bench(int strips, double sim_s, int is_default)
{
	double tp = 1e30, tw = 1e30;
	for (int r = 0; r < 3; r++) {
		double a, b;
		bench_once(strips, sim_s, &a, &b);
		tp = a < tp ? a : tp, tw = b < tw ? b : tw;
	}
	long n = (long)(sim_s * 1000);
	printf("strips %2d%s: %7.2f us per plant step (%.2f %% of a 1 kHz tick), "
	       "real-time factor %6.0fx free-running (controller included); best of 3\n",
	       strips, is_default ? " (default)" : "          ", 1e6 * tp / n, 100 * tp / n / 1e-3,
	       sim_s / tw);
}

int main(int argc, char **argv)
{
	double sim_s = argc > 1 ? atof(argv[1]) : 10.0;
	manta_params p;
	manta_params_default(&p);
	bench(p.fin.n_strips, sim_s, 1);
	static const int others[] = {4, 16, 32};
	for (int i = 0; i < 3; i++)
		bench(others[i], sim_s / 2, 0);
	return 0;
}
