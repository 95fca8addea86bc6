/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * bench_manta.c - cost of one manta plant step and the free-running
 * real-time factor (not a test: timing belongs on the host, not in CI).
 *
 *   bench_manta [seconds-of-simulated-time, default 10]
 *
 * Runs the 1.0 Hz / 45 deg forward swim with the reference controller at the
 * 1 kHz tick, at the default strip count and at a few others; then the
 * default's step one at a time after a sleep of 0, 100 and 1000 us (as the
 * loop at 10 kHz and 1 kHz sleeps between ticks), SCHED_FIFO where allowed:
 * what the caches a sleep leaves cold cost a step (p50, p99, p99.9).
 */
#include "manta/manta_exp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sched.h>

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* The 1.0 Hz / 45 deg forward swim under the reference controller. */
typedef struct swim {
	manta_state s;
	manta_params p;
	manta_inputs u;
	manta_ctrl c;
	long k;
} swim;

static void swim_init(swim *w, int strips)
{
	memset(w, 0, sizeof *w);
	manta_params_default(&w->p);
	if (strips > 0)
		w->p.fin.n_strips = strips;
	manta_init(&w->s, &w->p, 0.75);
	manta_ctrl_init(&w->c);
	w->u.servo_cmd_rad[MANTA_B1] = w->s.servo_rad[MANTA_B1];
	w->u.servo_cmd_rad[MANTA_B2] = w->s.servo_rad[MANTA_B2];
}

/* The controller's tick, then the plant's step: the step's own seconds. */
static double swim_tick(swim *w)
{
	double om[2] = {6.283185307179586, 6.283185307179586};
	double t = (double)w->k++ * 1e-3, phi[4];
	phi[0] = phi[2] = om[0] * t + 0.7853981633974483;
	phi[1] = phi[3] = om[0] * t;
	manta_ctrl_update(&w->c, &w->p, &w->s.y, phi, om, 1e-3, &w->u);
	double a = now_s();
	manta_step(&w->s, &w->u, 1e-3);
	return now_s() - a;
}

/* One free-running swim: wall time of the plant steps and of the whole loop. */
static void bench_once(int strips, double sim_s, double *t_plant_s, double *wall_s)
{
	static swim w;
	swim_init(&w, strips);
	long n = (long)(sim_s * 1000);
	double t_plant = 0, t0 = now_s();
	for (long k = 0; k < n; k++)
		t_plant += swim_tick(&w);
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

static int cmp_i64(const void *a, const void *b)
{
	long long x = *(const long long *)a, y = *(const long long *)b;
	return (x > y) - (x < y);
}

/* n steps of the default swim, each after sleeping until the next period_us
 * (0: none): the step's own time's percentiles. */
static void after_sleep(long period_us, int n)
{
	static swim w;
	static long long d[20000];
	swim_init(&w, 0);
	n = n > 20000 ? 20000 : n;
	struct timespec next;
	clock_gettime(CLOCK_MONOTONIC, &next);
	for (int k = 0; k < n; k++) {
		if (period_us > 0) {
			next.tv_nsec += period_us * 1000;
			while (next.tv_nsec >= 1000000000)
				next.tv_nsec -= 1000000000, next.tv_sec++;
			clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
		}
		d[k] = (long long)(swim_tick(&w) * 1e9);
	}
	qsort(d, (size_t)n, sizeof d[0], cmp_i64);
	printf("a step after sleeping %4ld us: p50 %6.2f us, p99 %6.2f us, p99.9 %6.2f us (%d steps)\n", period_us,
	       d[n / 2] * 1e-3, d[(int)(0.99 * n)] * 1e-3, d[(int)(0.999 * n)] * 1e-3, n);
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
	struct sched_param sp = {.sched_priority = 80};
	int fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
	printf("%s\n", fifo ? "SCHED_FIFO 80:" : "(no SCHED_FIFO: not root; the figures below include other tasks' time)");
	static const long periods[] = {0, 100, 1000};
	for (int i = 0; i < 3; i++)
		after_sleep(periods[i], periods[i] >= 1000 ? 5000 : 20000);
	return 0;
}
