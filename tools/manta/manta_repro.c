/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_repro.c - the paper's experiments, their checks and figures. */
#include "manta_repro.h"
#include "svg.h"
#include "manta/manta_exp.h"
#include "manta/manta_fit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#define D2R 0.017453292519943295
#define MAX_CHECKS 32
#define TRACE_MAX 2000

typedef struct repro {
	repro_opts o;
	manta_params p;
	repro_check c[MAX_CHECKS];
	int n;
	int err;
} repro;

/* A time series recorded at 100 Hz: 0 horizontal speed, 1 pitch [deg]. */
typedef struct trace {
	double t[TRACE_MAX], y[TRACE_MAX];
	int n, what;
} trace;

static void rec_cb(void *ctx, const manta_outputs *y, const manta_inputs *u)
{
	trace *tr = ctx;
	(void)u;
	if (tr->n >= TRACE_MAX)
		return;
	tr->t[tr->n] = y->t_s;
	tr->y[tr->n] = tr->what ? manta_exp_pitch_full(y) / D2R : manta_exp_horiz_speed(y);
	tr->n++;
}

static void check(repro *r, const char *name, double paper, double model, const char *unit,
		  double tol)
{
	if (r->n < MAX_CHECKS)
		r->c[r->n++] = (repro_check){name, paper, model, unit, tol};
}

static int check_pass(const repro_check *c)
{
	return isfinite(c->model) && fabs(c->model - c->paper) <= c->tolerance + 1e-12;
}

static void figure(repro *r, const char *file, const svg_plot *pl, const svg_series *s, int ns)
{
	char path[1024];
	if (!r->o.out_dir)
		return;
	snprintf(path, sizeof path, "%s/%s", r->o.out_dir, file);
	if (svg_write(path, pl, s, ns)) {
		fprintf(stderr, "hil reproduce manta: cannot write %s\n", path);
		r->err = 1;
	}
}

static int run(const repro *r, manta_exp_cfg *c, manta_exp_result *res, trace *tr)
{
	if (tr) {
		c->rec = rec_cb, c->rec_ctx = tr, c->rec_every = 10;
	}
	return manta_exp_run(&r->p, c, res);
}

/* Autocorrelation of the series after sample k0 at a lag (samples). */
static double autocorr(const trace *tr, int k0, double mean, int lag)
{
	double a = 0;
	for (int k = k0; k + lag < tr->n; k++)
		a += (tr->y[k] - mean) * (tr->y[k + lag] - mean);
	return a / (tr->n - k0 - lag);
}

/* Fundamental period of a series after t0 [s]: the shortest lag in 0.3-3 s
 * whose autocorrelation is a local maximum within 80 % of the largest. */
static double period_of(const trace *tr, double t0)
{
	int k0 = 0;
	while (k0 < tr->n && tr->t[k0] < t0)
		k0++;
	int n = tr->n - k0;
	if (n < 400)
		return NAN;
	double dt = tr->t[k0 + 1] - tr->t[k0], mean = 0, best = 0;
	static double ac[TRACE_MAX];
	int l0 = (int)(0.3 / dt), l1 = (int)(3.0 / dt);
	for (int k = k0; k < tr->n; k++)
		mean += tr->y[k] / n;
	for (int lag = l0 - 1; lag <= l1 + 1; lag++) {
		ac[lag] = autocorr(tr, k0, mean, lag);
		if (lag >= l0 && lag <= l1)
			best = fmax(best, ac[lag]);
	}
	for (int lag = l0; lag <= l1; lag++)
		if (ac[lag] >= 0.8 * best && ac[lag] >= ac[lag - 1] && ac[lag] >= ac[lag + 1])
			return lag * dt;
	return NAN;
}

/* Fig. 10 and the headline speeds. */
static void exp_linear(repro *r)
{
	static trace tr;
	manta_exp_cfg c;
	manta_exp_result res;
	tr.n = 0, tr.what = 0;
	manta_exp_cfg_default(&c, 0.8, 60 * D2R);
	run(r, &c, &res, &tr);
	check(r, "fig10_fluctuation_period", 1.25, period_of(&tr, 4.0), "s", 0.1);
	svg_series s = {"model", tr.t, tr.y, tr.n, 0, 0};
	svg_plot pl = {"Fig. 10: forward swimming, f = 0.8 Hz, beta = 60 deg", "t [s]",
		       "speed [m/s]", 0, 0};
	figure(r, "fig10.svg", &pl, &s, 1);
	manta_exp_cfg_default(&c, 1.0, 45 * D2R);
	run(r, &c, &res, NULL);
	check(r, "speed_mean_1.0Hz_45deg", 0.37, res.u_mean_mps, "m/s", 0.037);
	check(r, "speed_max_1.0Hz_45deg", 0.42, res.u_max_mps, "m/s", 0.042);
}

/* Fig. 11: stable speed against beta at each f. */
static void exp_fig11(repro *r)
{
	static const double fs[] = {0.6, 0.7, 0.8, 0.9, 1.0};
	double bq[] = {15, 30, 45, 60, 75, 90}, bf[] = {15, 30, 45, 60, 75, 90};
	const double *betas = r->o.quick ? (double[]){15, 45, 90} : bf;
	int nb = r->o.quick ? 3 : 6, nf = 5;
	static double u[5][6];
	(void)bq;
	for (int i = 0; i < nf; i++)
		for (int j = 0; j < nb; j++) {
			manta_exp_cfg c;
			manta_exp_result res;
			manta_exp_cfg_default(&c, fs[i], betas[j] * D2R);
			run(r, &c, &res, NULL);
			u[i][j] = res.u_mean_mps;
		}
	int rising = 1, interior = 1, jbest = 0;
	for (int j = 0; j < nb; j++)
		for (int i = 1; i < nf; i++)
			rising &= u[i][j] > u[i - 1][j];
	for (int i = 0; i < nf; i++) {
		int jb = 0;
		for (int j = 1; j < nb; j++)
			if (u[i][j] > u[i][jb])
				jb = j;
		interior &= jb > 0 && jb < nb - 1;
		if (i == nf - 1)
			jbest = jb;
	}
	check(r, "fig11_speed_rises_with_f", 1, rising, "bool", 0);
	check(r, "fig11_optimum_beta_interior", 1, interior, "bool", 0);
	/* the optimum between the grid's points: the vertex of the parabola through
	 * the best point and its neighbours (the grid point itself at an end) */
	double bopt = betas[jbest];
	if (jbest > 0 && jbest < nb - 1) {
		const double *y = u[nf - 1];
		double d2 = y[jbest - 1] - 2 * y[jbest] + y[jbest + 1];
		double h = betas[jbest + 1] - betas[jbest];
		if (d2 < 0)
			bopt += -0.5 * (y[jbest + 1] - y[jbest - 1]) / d2 * h;
	}
	check(r, "fig11_optimum_beta_1.0Hz", 45, bopt, "deg", 15);
	svg_series s[5];
	char lab[5][32];
	for (int i = 0; i < nf; i++) {
		snprintf(lab[i], sizeof lab[i], "model f = %.1f Hz", fs[i]);
		s[i] = (svg_series){lab[i], betas, u[i], nb, 1, 1};
	}
	svg_plot pl = {"Fig. 11: stable speed (mean of last 3 cycles)", "beta [deg]", "speed [m/s]", 0, 0};
	figure(r, "fig11.svg", &pl, s, nf);
}

static void exp_yaw(repro *r)
{
	manta_exp_cfg c;
	manta_exp_result res;
	manta_exp_cfg_default(&c, 1.0, 60 * D2R);
	c.beta_rad[1] = -60 * D2R;
	run(r, &c, &res, NULL);
	check(r, "pivot_yaw_rate_1.0Hz_60deg", 68.9, fabs(res.yaw_rate_radps) / D2R, "deg/s", 68.9 * 0.15);
}

static void pitch_cfg(manta_exp_cfg *c, double f, double psib_deg, double t_end)
{
	manta_exp_cfg_default(c, f, 60 * D2R);
	c->psi_m_rad = 40 * D2R;
	c->psi_b_rad = psib_deg * D2R;
	c->t_end_s = t_end;
}

static double mean_between(const trace *tr, double t0, double t1)
{
	double s = 0;
	int n = 0;
	for (int k = 0; k < tr->n; k++)
		if (tr->t[k] >= t0 && tr->t[k] < t1)
			s += tr->y[k], n++;
	return n ? s / n : NAN;
}

/* Fig. 12: psi_b 280 deg, then 80 deg. */
static void exp_fig12(repro *r)
{
	static trace tr;
	manta_exp_cfg c;
	manta_exp_result res;
	tr.n = 0, tr.what = 1;
	pitch_cfg(&c, 0.8, 280, 13.0);
	c.n_switch = 1, c.switch_t_s[0] = 6.5, c.switch_psi_b_rad[0] = 80 * D2R;
	run(r, &c, &res, &tr);
	double dive = mean_between(&tr, 6.5 - 3 / 0.8, 6.5), asc = res.pitch_mean_rad / D2R;
	check(r, "fig12_dive_at_psib_280", 1, dive < 0, "bool", 0);
	check(r, "fig12_ascent_at_psib_80", 1, asc > 0, "bool", 0);
	svg_series s = {"model", tr.t, tr.y, tr.n, 0, 0};
	svg_plot pl = {"Fig. 12: pitch, psi_b 280 -> 80 deg at 6.5 s (0.8 Hz)", "t [s]",
		       "pitch [deg]", 0, 0};
	figure(r, "fig12.svg", &pl, &s, 1);
}

/* Fig. 15: stable pitch against psi_b at 0.6, 0.8, 1.0 Hz.  Each case runs
 * 30 s: next to the roll threshold the pitch passes the vertical slowly (the
 * bottleneck of a roll whose fin moment barely exceeds the buoyancy moment
 * takes 15-25 s), so a shorter run reads a roll in progress as a "stable"
 * pitch beyond the vertical, which has no equilibrium there (MODEL.md). */
#define FIG15_T_END_S 30.0
static void exp_fig15(repro *r)
{
	static const double fs[] = {0.6, 0.8, 1.0};
	static double psib[18], pitch[3][18];
	static int rolled[3][18];
	int step = r->o.quick ? 40 : 20, nb = 360 / step;
	for (int j = 0; j < nb; j++)
		psib[j] = j * step;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < nb; j++) {
			manta_exp_cfg c;
			manta_exp_result res;
			pitch_cfg(&c, fs[i], psib[j], FIG15_T_END_S);
			run(r, &c, &res, NULL);
			pitch[i][j] = res.pitch_mean_rad / D2R;
			/* over the top (-1 forward, +1 backward): the mean pitch means nothing */
			rolled[i][j] = res.rolled ? (res.pitch_turn_rad < 0 ? -1 : 1) : 0;
		}
	double jump = 0, mag[3] = {0, 0, 0};
	int roll_band = 1, roll_elsewhere = 0;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < nb; j++) {
			mag[i] += fabs(pitch[i][j]) / nb;
			if (!rolled[i][j] && !rolled[i][(j + 1) % nb])
				jump = fmax(jump, fabs(pitch[i][(j + 1) % nb] - pitch[i][j]) * 20.0 / step);
		}
	for (int j = 0; j < nb; j++) {
		int band = psib[j] >= 240 && psib[j] <= 260;
		int beyond = rolled[2][j] || fabs(pitch[2][j]) > 90;
		if (band)
			roll_band &= rolled[2][j] < 0 || (!rolled[2][j] && pitch[2][j] < -90);
		else
			roll_elsewhere |= beyond;
	}
	check(r, "fig15_continuous_in_psib", 1, jump < 35, "bool", 0);
	check(r, "fig15_pitch_grows_with_f", 1, mag[1] > mag[0] && mag[2] > mag[1], "bool", 0);
	check(r, "fig15_beyond_90deg_at_240_260_1.0Hz", 1, roll_band, "bool", 0);
	check(r, "fig15_within_90deg_elsewhere", 1, !roll_elsewhere, "bool", 0);
	svg_series s[3];
	char lab[3][32];
	for (int i = 0; i < 3; i++) {
		snprintf(lab[i], sizeof lab[i], "model f = %.1f Hz", fs[i]);
		s[i] = (svg_series){lab[i], psib, pitch[i], nb, 1, 1};
	}
	svg_plot pl = {"Fig. 15: stable pitch (beta 60 deg, psi_m 40 deg)", "psi_b [deg]",
		       "pitch [deg]", 0, 0};
	figure(r, "fig15.svg", &pl, s, 3);
}

/* Fig. 16: 1.0 Hz, psi_b 260 -> 80 -> 260 deg; the roll of phase III. */
static void exp_fig16(repro *r)
{
	static trace tr;
	manta_exp_cfg c;
	manta_exp_result res;
	tr.n = 0, tr.what = 1;
	pitch_cfg(&c, 1.0, 260, 18.0);
	c.n_switch = 2;
	c.switch_t_s[0] = 6.0, c.switch_psi_b_rad[0] = 80 * D2R;
	c.switch_t_s[1] = 12.0, c.switch_psi_b_rad[1] = 260 * D2R;
	c.metric_t0_s = 12.0;
	run(r, &c, &res, &tr);
	check(r, "fig16_pitch_rate_max_phase3", 72.3, res.pitch_rate_down_max_radps / D2R, "deg/s", 72.3 * 0.2);
	check(r, "fig16_pitch_radius_min_phase3", 0.205, res.pitch_radius_min_m, "m", 0.205 * 0.2);
	svg_series s = {"model", tr.t, tr.y, tr.n, 0, 0};
	svg_plot pl = {"Fig. 16: pitch, psi_b 260 / 80 / 260 deg (1.0 Hz)", "t [s]", "pitch [deg]", 0, 0};
	figure(r, "fig16.svg", &pl, &s, 1);
}

static void print_table(const repro *r)
{
	int pass = 0;
	printf("%-38s %9s %9s %-6s %9s %6s  %s\n", "check", "paper", "model", "unit", "deviation",
	       "tol", "ok");
	for (int i = 0; i < r->n; i++) {
		const repro_check *c = &r->c[i];
		double dev = c->model - c->paper;
		char rel[32] = "";
		if (strcmp(c->unit, "bool") && c->paper != 0)
			snprintf(rel, sizeof rel, " (%+.1f %%)", 100 * dev / c->paper);
		printf("%-38s %9.4g %9.4g %-6s %+9.3g %6.3g  %s%s\n", c->name, c->paper, c->model,
		       c->unit, dev, c->tolerance, check_pass(c) ? "yes" : "NO", rel);
		pass += check_pass(c);
	}
	printf("%d of %d checks within tolerance (film strips per fin: %d)\n", pass, r->n,
	       r->p.fin.n_strips);
}

static void print_json(const repro *r)
{
	printf("{\"model\": \"manta\", \"n_strips\": %d, \"checks\": [", r->p.fin.n_strips);
	for (int i = 0; i < r->n; i++) {
		const repro_check *c = &r->c[i];
		char model[32] = "null";   /* JSON has no NaN */
		if (isfinite(c->model))
			snprintf(model, sizeof model, "%.6g", c->model);
		printf("%s\n  {\"name\": \"%s\", \"paper\": %.6g, \"model\": %s, \"unit\": \"%s\", "
		       "\"tolerance\": %.6g, \"pass\": %s}",
		       i ? "," : "", c->name, c->paper, model, c->unit, c->tolerance,
		       check_pass(c) ? "true" : "false");
	}
	printf("\n]}\n");
}

int repro_all(const repro_opts *o)
{
	static repro r;
	memset(&r, 0, sizeof r);
	r.o = *o;
	manta_params_default(&r.p);
	if (o->strips)
		r.p.fin.n_strips = o->strips;
	exp_linear(&r);
	exp_fig11(&r);
	exp_yaw(&r);
	exp_fig12(&r);
	exp_fig15(&r);
	exp_fig16(&r);
	if (o->json)
		print_json(&r);
	else
		print_table(&r);
	return r.err;
}

int repro_fit(const repro_opts *o)
{
	manta_params p;
	manta_fit_report rep;
	manta_params_default(&p);
	if (o->strips)
		p.fin.n_strips = o->strips;
	if (manta_fit_run(&p, 200, stdout, &rep))
		return -1;
	printf("\nfitted (%d evaluations, cost %.4f):\n", rep.evals, rep.cost);
	printf("  .cn = {%.4g, %.4g}, .cp = {1, 1}, .ce = {%.4g, %.4g}, .cr = {%.4g, %.4g}\n",
	       p.fin.cn[0], p.fin.cn[1], p.fin.ce[0], p.fin.ce[1], p.fin.cr[0], p.fin.cr[1]);
	printf("  .cb = %.4g, .cm_nms[2] = %.4g\n", p.body.cb, p.body.cm_nms[2]);
	printf("  u(1.0 Hz, 45) %.4f m/s, max %.4f m/s, u(30) %.4f, u(60) %.4f, yaw %.2f deg/s\n",
	       rep.u45_mps, rep.umax45_mps, rep.u30_mps, rep.u60_mps, rep.yaw_degps);
	return 0;
}

int repro_convergence(const repro_opts *o)
{
	static const int ns[] = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 64};
	double u[11], y[11], us[11];
	(void)o;
	for (int i = 0; i < 11; i++) {
		manta_params p;
		manta_exp_cfg c;
		manta_exp_result res;
		struct timespec t0, t1;
		manta_params_default(&p);
		p.fin.n_strips = ns[i];
		manta_exp_cfg_default(&c, 1.0, 45 * D2R);
		clock_gettime(CLOCK_MONOTONIC, &t0);
		manta_exp_run(&p, &c, &res);
		clock_gettime(CLOCK_MONOTONIC, &t1);
		u[i] = res.u_mean_mps;
		us[i] = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / 1e3 / 1e4;
		c.beta_rad[1] = -60 * D2R, c.beta_rad[0] = 60 * D2R;
		manta_exp_run(&p, &c, &res);
		y[i] = fabs(res.yaw_rate_radps) / D2R;
	}
	printf("%6s %10s %9s %12s %9s %10s\n", "strips", "u [m/s]", "du/u64", "yaw [deg/s]", "dy/y64",
	       "us/step*");
	for (int i = 0; i < 11; i++)
		printf("%6d %10.5f %+8.2f%% %12.3f %+8.2f%% %10.1f\n", ns[i], u[i],
		       100 * (u[i] / u[10] - 1), y[i], 100 * (y[i] / y[10] - 1), us[i]);
	printf("* wall time of the 10 s experiment per 1 ms tick, controller included\n");
	return 0;
}
