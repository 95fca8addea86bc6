/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_fish.c - step cost of the reduced fish plant and of the panel method. */
#include "fish/fish.h"
#include "fish/panel.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static panel_sim sim;

/* Mean step time once the wake is full (merging every step). */
static double bench_panel(int n, int wake_max, int tail, int steps, int *nw)
{
	panel_geom g;
	panel_cfg c;
	panel_geom_naca(&g, tail ? 0.30 : 0.12, 1, n, 0.3, tail ? 0.75 : 0);
	panel_cfg_default(&c);
	c.wake_max = wake_max;
	c.u_inf = tail ? 0.5 : 1;
	c.dt = tail ? 0.01 : 0.02;
	c.core_frac = tail ? 0.05 : 0.01;
	panel_sim_init(&sim, &g, &c);
	panel_motion m = {tail ? PANEL_BODYTAIL : PANEL_PITCH, tail ? 2 * M_PI : 1.0, 0,
			  tail ? 15 * M_PI / 180 : 2 * M_PI / 180, 0, 45 * M_PI / 180, M_PI};
	double t0 = 0;
	int k;
	for (k = 0; k < wake_max + steps; k++) {
		if (k == wake_max)
			t0 = now_s();
		panel_kin kk;
		panel_motion_kin(&m, k * c.dt, &kk);
		panel_sim_step(&sim, &kk, NULL);
	}
	*nw = sim.nw;
	return (now_s() - t0) / steps * 1e6;
}

static int cmp_d(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
	long steps = argc > 1 ? atol(argv[1]) : 200000;
	printf("reduced-order plant, RK4 at dt = 1 ms (wheel at 825 deg/s, fluid on):\n");
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		static fish_state s;
		fish_params_default(&p, (fish_robot)r);
		fish_init(&s, &p, 1);
		fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * M_PI / 180};
		double t0 = now_s();
		for (long k = 0; k < steps; k++)
			fish_step(&s, &in, 1e-3);
		printf("  robot %s (%d tail segments): %.2f us/step\n", p.name, p.n_seg,
		       (now_s() - t0) / steps * 1e6);
	}
	printf("panel method (wake full; beyond wake_max the two oldest vortices merge at their\n"
	       "|Gamma|-weighted centroid, circulation conserved; far wake sees the body as a point vortex):\n");
	int sizes[] = {64, 128};
	int wakes[] = {128, 256};
	for (int i = 0; i < 2; i++)
		for (int j = 0; j < 2; j++) {
			int nw;
			double us = bench_panel(sizes[i], wakes[j], 0, 400, &nw);
			printf("  rigid NACA 0012 pitching, %3d panels, wake %3d: %7.1f us/step\n", sizes[i], nw, us);
		}
	for (int j = 0; j < 2; j++) {
		int nw;
		double us = bench_panel(64, wakes[j], 1, 400, &nw);
		printf("  NACA 0030 body+tail (matrices rebuilt each step), 64 panels, wake %3d: %7.1f us/step\n",
		       nw, us);
	}
	/* the plant with the panel fidelity: a panel step (two solutions: with
	 * and without circulation) every panel_dt_s, the reduced RK4 every 1 ms;
	 * the loop's worst tick is a panel tick */
	printf("plant with the panel fidelity (plant.fidelity: panel), dt = 1 ms, wheel spinning:\n");
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		fish_params p;
		static fish_state s;
		static fish_panel fp;
		fish_params_default(&p, (fish_robot)r);
		fish_init(&s, &p, 1);
		fish_panel_init(&fp, &p, 1e-3);
		fish_inputs in = {FISH_DRIVE_SPEED, 0, 825 * M_PI / 180};
		long n = steps / 10 < 20000 ? 20000 : steps / 10, nt = 0;
		static double tick[100000];
		double t0 = now_s();
		for (long k = 0; k < n; k++) {
			double a = now_s();
			fish_step_panel(&s, &fp, &in, 1e-3);
			double d = now_s() - a;
			if (k > 2000 && k % fp.every == 0 && nt < 100000) /* panel ticks, wake full */
				tick[nt++] = d;
		}
		double avg = (now_s() - t0) / n * 1e6;
		qsort(tick, (size_t)nt, sizeof tick[0], cmp_d);
		printf("  robot %s: %.1f us/step on average; a panel tick: median %.0f us, 99th "
		       "percentile %.0f us, worst %.0f us (64 panels, every %.0f ms, wake %d)\n",
		       p.name, avg, 1e6 * tick[nt / 2], 1e6 * tick[nt * 99 / 100], 1e6 * tick[nt - 1],
		       1e3 * p.panel_dt_s, fp.full.nw);
	}
	return 0;
}
