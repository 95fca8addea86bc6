/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_reproduce_fish.c - `hil reproduce fish`: the experiments of the fish
 * paper (turning from rest, after reaching 10 cm/s, alternating spin and rest,
 * straight swimming, the prescribed oscillations of Figs. 10-14) on the
 * models, compared with the paper's figures.  The experiments, their checks
 * and the calibration fit are plant/fish/fish_fit.h's; this face parses the
 * options, spreads the experiments over threads, prints and plots.
 */
#include "hil_cmd.h"

#include "fish/fish_fit.h"
#include "fish_svg.h"

#include <errno.h>
#include <pthread.h>
#include <unistd.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define NEXP FISH_FIT_NEXP

typedef struct repro_opts {
	const char *out;
	int json, strict, quick;
	int fit, fit_iter;  /* --fit [--fit-iter N] */
	int panel;          /* --panel: A and B again with the panel fidelity */
	int nset;           /* --set NAME=VALUE */
	int set_idx[32];
	double set_val[32];
} repro_opts;

/* One run of the command: what it computed, for the printing and the plots. */
typedef struct repro {
	double cal[FISH_CB_N]; /* what the experiments and the ablations use ... */
	int have_cal;          /* ... when set (--set, --fit); else the defaults */
	fish_checks checks;
	fish_fit_runs runs;
	fish_ablations abl;
	fish_apm_sweep apm;
	panel_sim psim;
	fish_exp_result pres[NEXP][FISH_N_ROBOTS]; /* --panel */
	int have_panel;
} repro;

static const char *const colors[FISH_N_ROBOTS] = {"#1f77b4", "#000000", "#d62728", "#c000c0"};

static void usage(FILE *f, const char *name)
{
	fish_exp_cfg bc;
	fish_exp_cfg_default(&bc, FISH_EXP_BURST);
	fprintf(f,
		"usage: %s [--out DIR] [--json] [--quick] [--strict] [--panel]\n"
		"          [--set NAME=VALUE]... [--fit [--fit-iter N]]\n"
		"\n"
		"Runs the experiments of 'Passive appendages improve the maneuverability of\n"
		"fishlike robots' on the reduced-order plants of robots A-D (1 kHz, RK4) and\n"
		"the panel method, and compares them with the paper:\n"
		"  rest   wheel at 825 deg/s for 15 s from rest (Fig. 3)\n"
		"  speed  swim with w(t) = A sin(nu t) to 10 cm/s, then 825 deg/s for 15 s (Fig. 4)\n"
		"  burst  from 10 cm/s, %d x (%.1f s spin + %.2f s rest), then swim (Figs. 15-16)\n"
		"  swim   w(t) = A sin(nu t), A = 825 deg/s, nu = 2 pi: tail-body phase (Fig. 7)\n"
		"  AP_m   Figs. 10-14 with the panel method: rigid foil, tail 30/45 deg vs lag\n"
		"\n"
		"Prints a table (paper, model, deviation, tolerance).  Tolerances: angles 15 %%,\n"
		"times 25 %%, AP_m 0.1, orderings exact; each robot must swim up to 10 cm/s\n"
		"within 60 s, as the paper's did.  Then each swim-up's speed and time, and\n"
		"ablations: the turn from rest with one extension term (passive tail, wake\n"
		"memory, added mass) switched off.\n"
		"\n"
		"options:\n"
		"  --out DIR   write SVG plots there (heading_rest.svg, heading_speed.svg,\n"
		"              heading_burst.svg, path_burst.svg, path_speed.svg, swim_up.svg,\n"
		"              apm_lag.svg)\n"
		"  --json      one JSON document: {\"checks\": [{name, paper, model, unit,\n"
		"              tolerance, kind, pass}], \"passed\", \"failed\"}\n"
		"  --quick     AP_m sweep every 30 deg instead of 10 deg\n"
		"  --strict    exit status 1 if any check fails\n"
		"  --panel     also run the robots with the panel fidelity (the panel\n"
		"              method's circulatory loads on the moving planform, as\n"
		"              plant.fidelity: panel in a config) and print them beside the\n"
		"              reduced model and the paper (JSON: \"panel_fidelity\")\n"
		"\n"
		"calibration (MODEL.md, \"Calibration\"):\n"
		"  --set NAME=VALUE  run with one shared coefficient changed (repeatable);\n"
		"              a bad NAME lists them all with their ranges\n"
		"  --fit       re-fit the shared coefficients to the paper's figures: GSL\n"
		"              Nelder-Mead on their bounded logarithms, starting from the\n"
		"              defaults (and any --set), each check's deviation weighed by its\n"
		"              tolerance; progress on stderr, then the report at the best point\n"
		"              with the values to put in fish_params_default\n"
		"  --fit-iter N  iterations of the fit (default 400; about 1.2 runs of the 16\n"
		"              experiments each, a second a run on 2 cores)\n"
		"\n"
		"examples:\n"
		"  %s --out fish-plots --json > fish.json\n"
		"  %s --panel\n"
		"  %s --set spin_entrain=0.5 --set spin_tau_s=2\n",
		name, bc.bursts, bc.burst_on_s, bc.burst_off_s, name, name, name);
}

static int parse(int argc, char **argv, repro_opts *o)
{
	memset(o, 0, sizeof *o);
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--json"))
			o->json = 1;
		else if (!strcmp(argv[i], "--strict"))
			o->strict = 1;
		else if (!strcmp(argv[i], "--quick"))
			o->quick = 1;
		else if (!strcmp(argv[i], "--fit"))
			o->fit = 1;
		else if (!strcmp(argv[i], "--panel"))
			o->panel = 1;
		else if (!strcmp(argv[i], "--fit-iter")) {
			char *end;
			long n = i + 1 < argc ? strtol(argv[i + 1], &end, 10) : 0;
			if (i + 1 >= argc || *end || n < 1 || n > 100000) {
				fprintf(stderr, "%s: --fit-iter needs a count of iterations (1-100000)\n",
					argv[0]);
				return -EINVAL;
			}
			o->fit_iter = (int)n, i++;
		} else if (!strcmp(argv[i], "--set")) {
			const char *a = i + 1 < argc ? argv[++i] : "";
			const char *eq = strchr(a, '=');
			int k = eq ? fish_calib_find(a, (size_t)(eq - a)) : -1;
			char *end = NULL;
			double v = eq ? strtod(eq + 1, &end) : NAN;
			const fish_calib_param *cp = k >= 0 ? &fish_calib[k] : NULL;
			if (cp && eq[1] && !*end && !(v >= cp->lo && v <= cp->hi)) {
				fprintf(stderr, "%s: --set %s: %g is outside [%g, %g] (%s)\n", argv[0],
					cp->name, v, cp->lo, cp->hi, cp->what);
				return -EINVAL;
			}
			if (k == FISH_CB_PANEL_DT && eq[1] && !*end &&
			    fabs(v * 1e3 - round(v * 1e3)) > 1e-6) {
				fprintf(stderr, "%s: --set panel_dt_s: %g s is not a whole number of the "
					"plant's 1 ms steps\n", argv[0], v);
				return -EINVAL;
			}
			if (k < 0 || !eq[1] || *end || o->nset >= 32) {
				fprintf(stderr, "%s: --set '%s': want NAME=VALUE, NAME one of:\n", argv[0], a);
				for (int c = 0; c < FISH_CB_N; c++)
					fprintf(stderr, "  %-22s %s, in [%g, %g]\n", fish_calib[c].name,
						fish_calib[c].what, fish_calib[c].lo, fish_calib[c].hi);
				return -EINVAL;
			}
			o->set_idx[o->nset] = k, o->set_val[o->nset++] = v;
		} else if (!strcmp(argv[i], "--out")) {
			if (i + 1 >= argc) {
				fprintf(stderr, "%s: --out needs a directory\n", argv[0]);
				return -EINVAL;
			}
			o->out = argv[++i];
		} else {
			fprintf(stderr, "%s: unknown option '%s'; see --help\n", argv[0], argv[i]);
			return -EINVAL;
		}
	}
	return 0;
}

typedef struct plant_job {
	const double *calib; /* NULL: the defaults */
	fish_fit_runs *runs;
	int next, rc;
	pthread_mutex_t mu;
} plant_job;

static void *plant_worker(void *arg)
{
	plant_job *j = arg;
	for (;;) {
		pthread_mutex_lock(&j->mu);
		int k = j->next++;
		pthread_mutex_unlock(&j->mu);
		if (k >= FISH_FIT_NJOBS)
			return NULL;
		int rc = fish_fit_run_job(k, j->calib, j->runs);
		if (rc) {
			pthread_mutex_lock(&j->mu);
			j->rc = rc;
			pthread_mutex_unlock(&j->mu);
		}
	}
}

/* The 16 experiments (4 kinds x 4 robots) and the turns from rest of B-D
 * with the tail locked, on as many threads as the host has cores (each
 * experiment is deterministic and owns its state).  A fish_fit_runner. */
static int run_plants(void *ctx, const double *cal, fish_fit_runs *runs)
{
	(void)ctx;
	plant_job j = {cal, runs, 0, 0, PTHREAD_MUTEX_INITIALIZER};
	long nc = sysconf(_SC_NPROCESSORS_ONLN);
	int nt = nc < 1 ? 1 : nc > 8 ? 8 : (int)nc;
	pthread_t th[8];
	int started = 0;
	for (int i = 1; i < nt; i++)
		if (pthread_create(&th[started], NULL, plant_worker, &j) == 0)
			started++;
	plant_worker(&j);
	for (int i = 0; i < started; i++)
		pthread_join(th[i], NULL);
	return j.rc;
}

static int plots(const repro *R, const char *dir)
{
	const fish_exp_result(*res)[FISH_N_ROBOTS] = R->runs.res;
	char path[4096];
	int rc;
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	static const char *const titles[3] = {"Heading change, turning from rest (Fig. 3)",
					      "Heading change, turning from 10 cm/s (Fig. 4)",
					      "Heading change, spin bursts from 10 cm/s (Fig. 15)"};
	static const char *const files[3] = {"heading_rest.svg", "heading_speed.svg",
					     "heading_burst.svg"};
	char labels[2 * FISH_N_ROBOTS][32];
	double px[FISH_N_ROBOTS][2], py[FISH_N_ROBOTS][2];
	for (int e = 0; e < 3; e++) {
		fsvg_series s[2 * FISH_N_ROBOTS];
		int ns = 0;
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &res[e][r];
			snprintf(labels[2 * r], sizeof labels[0], "model %c", 'A' + r);
			s[ns++] = (fsvg_series){labels[2 * r], colors[r], x->n, x->t, x->dtheta, 0, 0};
			/* the paper's end value and 180-deg time as points */
			px[r][0] = x->t[x->n - 1], py[r][0] = fish_fit_paper_turn[e][r][0];
			px[r][1] = fish_fit_paper_turn[e][r][1];
			py[r][1] = fish_fit_paper_turn[e][r][1] > 0 ? 180 : NAN;
			snprintf(labels[2 * r + 1], sizeof labels[0], "paper %c", 'A' + r);
			s[ns++] = (fsvg_series){labels[2 * r + 1], colors[r], 2, px[r], py[r], 1, 0};
		}
		snprintf(path, sizeof path, "%s/%s", dir, files[e]);
		if ((rc = fsvg_plot(path, titles[e], "time [s]", "heading change [deg]", s, ns, 0)))
			return rc;
	}
	static const char *const pf[2] = {"path_speed.svg", "path_burst.svg"};
	for (int e = 1; e < 3; e++) {
		fsvg_series s[FISH_N_ROBOTS];
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			snprintf(labels[r], sizeof labels[0], "robot %c", 'A' + r);
			s[r] = (fsvg_series){labels[r], colors[r], res[e][r].n, res[e][r].x,
					     res[e][r].y, 0, 0};
		}
		snprintf(path, sizeof path, "%s/%s", dir, pf[e - 1]);
		if ((rc = fsvg_plot(path, e == 1 ? "Path while turning from 10 cm/s"
						 : "Path with spin bursts (Fig. 16)",
				    "x north [m]", "y east [m]", s, FISH_N_ROBOTS, 1)))
			return rc;
	}
	{ /* the swim-ups before the turns from 10 cm/s: each period's mean speed */
		double tu[FISH_N_ROBOTS][FISH_SWIM_UP_MAX], vu[FISH_N_ROBOTS][FISH_SWIM_UP_MAX];
		double tt[2], vt[2] = {10, 10};
		fish_exp_cfg sc;
		fish_exp_cfg_default(&sc, FISH_EXP_SPEED);
		double per = 2 * M_PI / sc.swim_nu_radps;
		fsvg_series s[FISH_N_ROBOTS + 1];
		tt[0] = 0, tt[1] = per;
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &res[1][r];
			for (int i = 0; i < x->n_up; i++)
				tu[r][i] = (i + 1) * per, vu[r][i] = 100 * x->v_up[i];
			if (x->n_up && tu[r][x->n_up - 1] > tt[1])
				tt[1] = tu[r][x->n_up - 1];
			snprintf(labels[r], sizeof labels[0], "robot %c", 'A' + r);
			s[r] = (fsvg_series){labels[r], colors[r], x->n_up, tu[r], vu[r], 0, 0};
		}
		s[FISH_N_ROBOTS] = (fsvg_series){"10 cm/s (the paper's)", "#000000", 2, tt, vt, 0, 1};
		snprintf(path, sizeof path, "%s/swim_up.svg", dir);
		if ((rc = fsvg_plot(path, "Swim-up before the turn from 10 cm/s (Fig. 4)", "time [s]",
				    "mean speed over each period [cm/s]", s, FISH_N_ROBOTS + 1, 0)))
			return rc;
	}
	static const double pl[1] = {180}, pa[1] = {0.46}, pr0[1] = {0}, pr1[1] = {0.03};
	fsvg_series s[4] = {
		{"model A_t=45", "#d62728", R->apm.n, R->apm.lag_deg, R->apm.apm45, 0, 0},
		{"model A_t=30", "#1f77b4", R->apm.n, R->apm.lag_deg, R->apm.apm30, 0, 1},
		{"paper 45, 180", "#d62728", 1, pl, pa, 1, 0},
		{"paper rigid", "#000000", 1, pr0, pr1, 1, 0},
	};
	snprintf(path, sizeof path, "%s/apm_lag.svg", dir);
	return fsvg_plot(path, "AP_m against tail phase lag (Fig. 14)", "tail phase lag [deg]",
			 "AP_m", s, 4, 0);
}

static void print_panel(const repro *R)
{
	const fish_exp_result(*res)[FISH_N_ROBOTS] = R->runs.res;
	fish_params p;
	fish_exp_cfg ec;
	fish_params_default(&p, FISH_A);
	fish_exp_cfg_default(&ec, FISH_EXP_REST);
	if (R->have_cal)
		fish_calib_apply(R->cal, &p, &ec);
	printf("\npanel fidelity (plant.fidelity: panel): the panel method's circulatory loads on "
	       "the planform,\n%d panels, a panel step every %.0f ms, wake of %d; loads per unit "
	       "depth x %.2f cm; not calibrated\n",
	       p.panel_n, 1e3 * p.panel_dt_s, p.panel_wake_max, 100 * p.panel_span_m);
	printf("%-6s %-6s %12s %12s %12s %10s %10s %10s\n", "robot", "exp", "paper_deg",
	       "reduced_deg", "panel_deg", "paper_t180", "reduced", "panel");
	int failed = 0;
	for (int e = 0; e < 3; e++)
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &R->pres[e][r];
			const double *pt = fish_fit_paper_turn[e][r];
			const char *en = fish_fit_exp_name[e];
			if (x->t_fail_s > 0) {
				printf("%-6c %-6s %12.0f %12.1f %12s %10.2f %10.2f   diverged at %.2f s",
				       'A' + r, en, pt[0], fish_fit_turn(e, &res[e][r]), "-", pt[1],
				       res[e][r].t180_s, x->t_fail_s);
				if (x->t_swim_s > 0 && x->t_fail_s > x->t_swim_s)
					printf(", %.2f s after the swim-up", x->t_fail_s - x->t_swim_s);
				printf("\n");
				failed++;
				continue;
			}
			printf("%-6c %-6s %12.0f %12.1f %12.1f %10.2f %10.2f %10.2f\n", 'A' + r, en,
			       pt[0], fish_fit_turn(e, &res[e][r]), fish_fit_turn(e, x), pt[1],
			       res[e][r].t180_s, x->t180_s);
		}
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		if (R->pres[3][r].t_fail_s > 0) {
			printf("%-6c %-6s %12s %12.1f %12s   diverged at %.2f s\n", 'A' + r, "swim",
			       "170-180", res[3][r].phase_tail_deg[r > 1], "-", R->pres[3][r].t_fail_s);
			failed++;
			continue;
		}
		printf("%-6c %-6s %12s %12.1f %12.1f   (last tail gyro against the body gyro, swimming)\n",
		       'A' + r, "swim", "170-180", res[3][r].phase_tail_deg[r > 1],
		       R->pres[3][r].phase_tail_deg[r > 1]);
	}
	printf("%-6s %-6s %12s %12.3f %12.3f   (mean speed, m/s)\n", "A", "swim", "-",
	       res[3][0].v_mean_mps, R->pres[3][0].v_mean_mps);
	if (failed)
		printf("%d panel-fidelity runs diverged (a step left the valid state, plant/fish/MODEL.md, "
		       "'Panel fidelity'); their figures are not shown\n", failed);
}

static void print_table(const repro *R)
{
	const fish_exp_result(*res)[FISH_N_ROBOTS] = R->runs.res;
	int pass = 0;
	printf("%-40s %10s %10s %6s %10s %9s %s\n", "check", "paper", "model", "unit", "deviation",
	       "tolerance", "");
	for (int i = 0; i < R->checks.n; i++) {
		const fish_check *c = &R->checks.c[i];
		char dev[32] = "", tol[32] = "exact";
		if (c->kind == FISH_TOL_REL) {
			snprintf(dev, sizeof dev, "%+.1f%%", 100 * (c->model - c->paper) / c->paper);
			snprintf(tol, sizeof tol, "%.0f%%", 100 * c->tol);
		} else if (c->kind == FISH_TOL_ABS) {
			snprintf(dev, sizeof dev, "%+.3g", c->model - c->paper);
			snprintf(tol, sizeof tol, "%.3g", c->tol);
		}
		printf("%-40s %10.4g %10.4g %6s %10s %9s %s\n", c->name, c->paper, c->model, c->unit,
		       dev, tol, c->pass ? "ok" : "FAIL");
		pass += c->pass;
	}
	printf("%d passed, %d failed\n", pass, R->checks.n - pass);
	fish_exp_cfg sc;
	fish_exp_cfg_default(&sc, FISH_EXP_SPEED);
	printf("\nswim-up to 10 cm/s before the turn (the speed experiment; at most %.0f s):\n",
	       sc.swim_max_s);
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		printf("  %c  %.3f m/s after %5.1f s%s\n", 'A' + r, res[1][r].v_start_mps,
		       res[1][r].t_swim_s,
		       res[1][r].v_start_mps >= FISH_FIT_SWIM_UP_MPS ? "" : "  (never reached)");
	printf("\nablations, turning from rest (one extension term at its neutral value):\n");
	printf("%-6s %-26s %12s %12s %10s\n", "robot", "term off", "dtheta_deg", "full_model", "t180_s");
	for (int i = 0; i < R->abl.n; i++) {
		const fish_ablation *a = &R->abl.a[i];
		char t[48];
		snprintf(t, sizeof t, "%s.%s=0", a->ext, a->param);
		printf("%-6c %-26s %12.1f %12.1f %10.2f\n", a->robot, t, a->dtheta, a->dtheta_full,
		       a->t180);
	}
}

static void print_json(const repro *R)
{
	const fish_exp_result(*res)[FISH_N_ROBOTS] = R->runs.res;
	int pass = 0;
	static const char *const kinds[] = {"relative", "absolute", "exact"};
	printf("{\"paper\": \"Passive appendages improve the maneuverability of fishlike robots\",\n"
	       " \"checks\": [\n");
	for (int i = 0; i < R->checks.n; i++) {
		const fish_check *c = &R->checks.c[i];
		printf("  {\"name\": \"%s\", \"paper\": %.6g, ", c->name, c->paper);
		if (isfinite(c->model))
			printf("\"model\": %.6g, ", c->model);
		else
			printf("\"model\": null, ");
		printf("\"unit\": \"%s\", \"tolerance\": %.6g, \"kind\": \"%s\", \"pass\": %s}%s\n",
		       c->unit, c->tol, kinds[c->kind], c->pass ? "true" : "false",
		       i + 1 < R->checks.n ? "," : "");
		pass += c->pass;
	}
	printf(" ],\n \"swim_up\": [\n");
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		printf("  {\"robot\": \"%c\", \"v_mps\": %.4g, \"t_s\": %.4g}%s\n", 'A' + r,
		       res[1][r].v_start_mps, res[1][r].t_swim_s, r + 1 < FISH_N_ROBOTS ? "," : "");
	printf(" ],\n \"ablations\": [\n");
	for (int i = 0; i < R->abl.n; i++) {
		const fish_ablation *a = &R->abl.a[i];
		printf("  {\"robot\": \"%c\", \"experiment\": \"rest\", \"neutral\": \"%s.%s\", "
		       "\"dtheta_deg\": %.4g, \"dtheta_full_deg\": %.4g, \"t180_s\": %.4g}%s\n",
		       a->robot, a->ext, a->param, a->dtheta, a->dtheta_full, a->t180,
		       i + 1 < R->abl.n ? "," : "");
	}
	printf(" ],\n");
	if (R->have_cal) {
		printf(" \"calibration\": {");
		for (int i = 0; i < FISH_CB_N; i++)
			printf("\"%s\": %.6g%s", fish_calib[i].name, R->cal[i],
			       i + 1 < FISH_CB_N ? ", " : "");
		printf("},\n");
	}
	if (R->have_panel) {
		printf(" \"panel_fidelity\": [\n");
		for (int e = 0; e < 3; e++)
			for (int r = 0; r < FISH_N_ROBOTS; r++) {
				const fish_exp_result *x = &R->pres[e][r];
				const double *pt = fish_fit_paper_turn[e][r];
				printf("  {\"robot\": \"%c\", \"experiment\": \"%s\", \"paper_deg\": %.4g, "
				       "\"reduced_deg\": %.4g, ", 'A' + r, fish_fit_exp_name[e], pt[0],
				       fish_fit_turn(e, &res[e][r]));
				if (x->t_fail_s > 0)
					printf("\"panel_deg\": null, \"panel_diverged_at_s\": %.4g, ",
					       x->t_fail_s);
				else
					printf("\"panel_deg\": %.4g, ", fish_fit_turn(e, x));
				printf("\"paper_t180_s\": %.4g, \"reduced_t180_s\": %.4g, ",
				       pt[1], res[e][r].t180_s);
				if (x->t_fail_s > 0)
					printf("\"panel_t180_s\": null},\n");
				else
					printf("\"panel_t180_s\": %.4g},\n", x->t180_s);
			}
		for (int r = 1; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &R->pres[3][r];
			printf("  {\"robot\": \"%c\", \"experiment\": \"swim\", \"reduced_tail_phase_deg\": "
			       "%.4g, ", 'A' + r, res[3][r].phase_tail_deg[r > 1]);
			if (x->t_fail_s > 0)
				printf("\"panel_tail_phase_deg\": null, \"panel_diverged_at_s\": %.4g}", x->t_fail_s);
			else
				printf("\"panel_tail_phase_deg\": %.4g}", x->phase_tail_deg[r > 1]);
			printf("%s\n", r + 1 < FISH_N_ROBOTS ? "," : "");
		}
		printf(" ],\n");
	}
	printf(" \"passed\": %d, \"failed\": %d\n}\n", pass, R->checks.n - pass);
}

static void print_calib(FILE *out, const double *v)
{
	for (int i = 0; i < FISH_CB_N; i++)
		fprintf(out, "  %-22s %10.5g   %s [%g, %g]\n", fish_calib[i].name, v[i],
			fish_calib[i].what, fish_calib[i].lo, fish_calib[i].hi);
}

/* ---------------------------------------------------------------- --fit */
/* The fit's progress on stderr: every 10th iteration, the best point every 50th. */
static void fit_progress(void *ctx, fish_fit_event ev, const fish_fit_progress *p)
{
	(void)ctx;
	switch (ev) {
	case FISH_FIT_START:
		fprintf(stderr, "fit: %d coefficients, Nelder-Mead (GSL nmsimplex2) on bounded logs, "
				"restarted from the best point when the simplex collapses\n", p->n);
		break;
	case FISH_FIT_RESTART:
		fprintf(stderr, "fit: restart %d from cost %.3f\n", p->restart, p->best_cost);
		break;
	case FISH_FIT_ITER:
		if (p->iteration % 10 == 0)
			fprintf(stderr, "fit: iteration %4d, %5d runs of the 16 experiments, cost %.3f, "
					"%d of %d checks pass, simplex %.3g\n",
				p->iteration, p->evals, p->best_cost, p->best_pass, p->nchecks, p->simplex);
		if (p->iteration % 50 == 0) {
			fprintf(stderr, "fit: best so far:");
			for (int k = 0; k < p->n; k++)
				fprintf(stderr, " --set %s=%.5g", fish_calib[p->idx[k]].name, p->best[p->idx[k]]);
			fprintf(stderr, "\n");
		}
		break;
	case FISH_FIT_DONE:
		fprintf(stderr, "fit: best cost %.3f after %d runs\n", p->best_cost, p->evals);
		break;
	}
}

static int run(repro *R, const repro_opts *o, const char *argv0)
{
	int rc;
	fish_calib_get(R->cal);
	for (int i = 0; i < o->nset; i++)
		R->cal[o->set_idx[i]] = o->set_val[i], R->have_cal = 1;
	if (o->fit) {
		fish_fit_cfg fc = {.max_iter = o->fit_iter ? o->fit_iter : 400, .run = run_plants,
				   .progress = fit_progress, .work = &R->runs};
		if ((rc = fish_fit_run(&fc, R->cal))) {
			fprintf(stderr, "%s: the fit failed (%s)\n", argv0, strerror(-rc));
			return HIL_EXIT_RUNTIME;
		}
		R->have_cal = 1;
	}
	if (R->have_cal && !o->json) {
		printf("calibration used (defaults are in fish_params_default):\n");
		print_calib(stdout, R->cal);
		printf("\n");
	}
	const double *cal = R->have_cal ? R->cal : NULL;
	R->checks.n = 0;
	rc = run_plants(NULL, cal, &R->runs);
	if (rc) {
		fprintf(stderr, "%s: plant integration failed (%s)\n", argv0, strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	fish_fit_plant_checks(&R->runs, &R->checks);
	if ((rc = fish_fit_ablations(cal, &R->runs, &R->abl))) {
		fprintf(stderr, "%s: plant integration failed (%s)\n", argv0, strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	if ((rc = fish_fit_apm_sweep(&R->psim, o->quick ? 30 : 10, &R->apm))) {
		fprintf(stderr, "%s: panel method failed (%s)\n", argv0, strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	fish_fit_apm_checks(&R->apm, &R->checks);
	if (o->out && (rc = plots(R, o->out))) {
		fprintf(stderr, "%s: --out '%s': cannot write the plots: %s\n", argv0, o->out,
			strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	/* --panel: the four robots through the same experiments with the panel
	 * fidelity, against the paper and the reduced model.  Not checks: the
	 * panel fidelity is not calibrated (its one scale, the depth of the 2-D
	 * loads, is the body's draft). */
	if (o->panel) {
		if ((rc = fish_fit_run_panel(cal, R->pres))) {
			fprintf(stderr, "%s: the panel fidelity failed (%s)\n", argv0, strerror(-rc));
			return HIL_EXIT_RUNTIME;
		}
		R->have_panel = 1;
	}
	if (o->json) {
		print_json(R);
	} else {
		print_table(R);
		if (o->panel)
			print_panel(R);
	}
	int failed = 0;
	for (int i = 0; i < R->checks.n; i++)
		failed += !R->checks.c[i].pass;
	return o->strict && failed ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}

int cmd_reproduce_fish(int argc, char **argv)
{
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
			usage(stdout, argv[0]);
			return HIL_EXIT_OK;
		}
	repro_opts o;
	if (parse(argc, argv, &o))
		return HIL_EXIT_BADINPUT;
	repro *R = calloc(1, sizeof *R); /* large: 36 traced experiments and a panel sim */
	if (!R) {
		fprintf(stderr, "%s: out of memory\n", argv[0]);
		return HIL_EXIT_RUNTIME;
	}
	int rc = run(R, &o, argv[0]);
	free(R);
	return rc;
}
