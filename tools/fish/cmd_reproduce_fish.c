/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_reproduce_fish.c - `hil reproduce fish`: the experiments of the fish
 * paper (turning from rest, after reaching 10 cm/s, alternating spin and rest,
 * straight swimming, the prescribed oscillations of Figs. 10-14) on the
 * models, compared with the paper's figures.
 */
#include "hil_cmd.h"

#include "fish/fish_exp.h"
#include "fish/panel.h"
#include "fish_svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180)
#define NEXP 4

typedef enum { TOL_REL = 0, TOL_ABS, TOL_BOOL } tol_kind;

typedef struct check {
	char name[64];
	double paper, model;
	const char *unit;
	double tol;
	tol_kind kind;
	int pass;
} check;

typedef struct repro_opts {
	const char *out;
	int json, strict, quick;
} repro_opts;

#define MAX_CHECKS 64
static check checks[MAX_CHECKS];
static int nchecks;
static fish_exp_result res[NEXP][FISH_N_ROBOTS];
static panel_sim psim;

static const char *exp_name[NEXP] = {"rest", "speed", "burst", "swim"};
static const char *colors[FISH_N_ROBOTS] = {"#1f77b4", "#000000", "#d62728", "#c000c0"};

/* paper: total turn [deg] and time to 180 deg [s] (< 0: never) */
static const double paper_turn[3][FISH_N_ROBOTS][2] = {
	{{155, -1}, {225, 10.4}, {235, 8.3}, {250, 4.9}},
	{{110, -1}, {204, 11.79}, {224, 7.38}, {295, 4.1}},
	{{110, -1}, {245, 7.5}, {290, 6.3}, {350, 5.6}},
};
/* turning displacement before 180 deg from 10 cm/s, body lengths (Sec. IV-B) */
static const double paper_disp[FISH_N_ROBOTS] = {NAN, 0.97, 0.72, 0.53};

static void add_check(const char *name, double paper, double model, const char *unit,
		      double tol, tol_kind kind)
{
	if (nchecks >= MAX_CHECKS)
		return;
	check *c = &checks[nchecks++];
	snprintf(c->name, sizeof c->name, "%s", name);
	c->paper = paper, c->model = model, c->unit = unit, c->tol = tol, c->kind = kind;
	if (kind == TOL_REL)
		c->pass = isfinite(model) && fabs(model - paper) <= tol * fabs(paper);
	else if (kind == TOL_ABS)
		c->pass = isfinite(model) && fabs(model - paper) <= tol;
	else
		c->pass = model == paper;
}

static void usage(FILE *f, const char *name)
{
	fprintf(f,
		"usage: %s [--out DIR] [--json] [--quick] [--strict]\n"
		"\n"
		"Runs the experiments of 'Passive appendages improve the maneuverability of\n"
		"fishlike robots' on the reduced-order plants of robots A-D (1 kHz, RK4) and\n"
		"the panel method, and compares them with the paper:\n"
		"  rest   wheel at 825 deg/s for 15 s from rest (Fig. 3)\n"
		"  speed  swim with w(t) = A sin(nu t) to 10 cm/s, then 825 deg/s for 15 s (Fig. 4)\n"
		"  burst  from 10 cm/s, 3 x (3.5 s spin + 0.49 s rest), then swim (Figs. 15-16)\n"
		"  swim   w(t) = A sin(nu t), A = 825 deg/s, nu = 2 pi: tail-body phase (Fig. 7)\n"
		"  AP_m   Figs. 10-14 with the panel method: rigid foil, tail 30/45 deg vs lag\n"
		"\n"
		"Prints a table (paper, model, deviation, tolerance).  Tolerances: angles 15 %%,\n"
		"times 25 %%, AP_m 0.1, orderings exact.  Then ablations: the turn from rest\n"
		"with one extension term (passive tail, wake memory, added mass) switched off.\n"
		"\n"
		"options:\n"
		"  --out DIR   write SVG plots there (heading_rest.svg, heading_speed.svg,\n"
		"              heading_burst.svg, path_burst.svg, path_speed.svg, apm_lag.svg)\n"
		"  --json      one JSON document: {\"checks\": [{name, paper, model, unit,\n"
		"              tolerance, kind, pass}], \"passed\", \"failed\"}\n"
		"  --quick     AP_m sweep every 30 deg instead of 10 deg\n"
		"  --strict    exit status 1 if any check fails\n"
		"\n"
		"example:\n"
		"  %s --out fish-plots --json > fish.json\n",
		name, name);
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
		else if (!strcmp(argv[i], "--out")) {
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

static int run_plants(void)
{
	for (int e = 0; e < NEXP; e++)
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, (fish_exp_kind)e);
			int rc = fish_exp_run(&p, &c, &res[e][r]);
			if (rc)
				return rc;
		}
	return 0;
}

/* Total turn of an experiment: at the end, or for bursts (the robot turns
 * back at every rest) the largest reached. */
static double turn_of(int e, const fish_exp_result *x)
{
	return e == 2 ? x->dtheta_max_deg : x->dtheta_deg;
}

static void plant_checks(void)
{
	char nm[64];
	for (int e = 0; e < 3; e++) {
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &res[e][r];
			snprintf(nm, sizeof nm, "%s.%c.dtheta", exp_name[e], 'A' + r);
			add_check(nm, paper_turn[e][r][0], turn_of(e, x), "deg", 0.15, TOL_REL);
			if (paper_turn[e][r][1] > 0) {
				snprintf(nm, sizeof nm, "%s.%c.t180", exp_name[e], 'A' + r);
				add_check(nm, paper_turn[e][r][1], x->t180_s, "s", 0.25, TOL_REL);
			} else {
				snprintf(nm, sizeof nm, "%s.%c.reaches_180", exp_name[e], 'A' + r);
				add_check(nm, 0, x->t180_s >= 0, "bool", 0, TOL_BOOL);
			}
		}
		const fish_exp_result *b = &res[e][1], *c = &res[e][2], *d = &res[e][3];
		snprintf(nm, sizeof nm, "%s.order.t180_D<C<B", exp_name[e]);
		add_check(nm, 1,
			  d->t180_s > 0 && c->t180_s > d->t180_s && (b->t180_s > c->t180_s || b->t180_s < 0),
			  "bool", 0, TOL_BOOL);
		snprintf(nm, sizeof nm, "%s.order.dtheta_D>C>B>A", exp_name[e]);
		double tb = turn_of(e, b), tc = turn_of(e, c), td = turn_of(e, d);
		add_check(nm, 1, td > tc && tc > tb && tb > turn_of(e, &res[e][0]), "bool", 0, TOL_BOOL);
	}
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "speed.%c.turn_displacement", 'A' + r);
		add_check(nm, paper_disp[r], res[1][r].disp_bl, "BL", 0.25, TOL_REL);
	}
	add_check("speed.order.turn_displacement_D<C<B", 1,
		  res[1][3].disp_bl < res[1][2].disp_bl && res[1][2].disp_bl < res[1][1].disp_bl,
		  "bool", 0, TOL_BOOL);
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		const fish_exp_result *x = &res[3][r];
		snprintf(nm, sizeof nm, "swim.%c.tail_phase", 'A' + r);
		add_check(nm, 175, x->phase_tail_deg[x == &res[3][1] ? 0 : 1], "deg", 15, TOL_ABS);
	}
	add_check("swim.A.mean_speed_reaches_10cm/s", 1, res[1][0].v_start_mps >= 0.095, "bool", 0,
		  TOL_BOOL);
}

/* Ablations: the rest turn of each tailed robot with one extension term set
 * to its neutral value, against the full model. */
typedef struct ablation {
	char robot;
	const char *ext, *param;
	double dtheta, t180, dtheta_full;
} ablation;
#define MAX_ABL 16
static ablation abl[MAX_ABL];
static int nabl;

static int run_ablations(void)
{
	static const char *ext[][2] = {
		{"passive_tail", "free"}, {"wake_memory", "tau_s"}, {"added_mass", "scale"}};
	static fish_exp_result x;
	nabl = 0;
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		for (int k = 0; k < 3; k++) {
			if (r == 0 && k == 0)
				continue; /* A has no tail */
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, FISH_EXP_REST);
			fish_ext_set(&p, ext[k][0], ext[k][1], 0);
			int rc = fish_exp_run(&p, &c, &x);
			if (rc)
				return rc;
			if (nabl < MAX_ABL)
				abl[nabl++] = (ablation){(char)('A' + r), ext[k][0], ext[k][1], x.dtheta_deg,
							 x.t180_s, res[0][r].dtheta_deg};
		}
	return 0;
}

#define NLAG_MAX 19
static double lag_deg[NLAG_MAX], apm30[NLAG_MAX], apm45[NLAG_MAX];
static int nlag;

static int run_apm(const repro_opts *o, double *rigid)
{
	panel_apm_result r;
	int rc, step = o->quick ? 30 : 10, n = 64, spp = 100;
	if ((rc = panel_bodytail_apm(&psim, 0, 0, n, spp, &r)))
		return rc;
	*rigid = r.apm;
	nlag = 0;
	for (int lag = 0; lag <= 180; lag += step) {
		lag_deg[nlag] = lag;
		if ((rc = panel_bodytail_apm(&psim, 30 * DEG, lag * DEG, n, spp, &r)))
			return rc;
		apm30[nlag] = r.apm;
		if ((rc = panel_bodytail_apm(&psim, 45 * DEG, lag * DEG, n, spp, &r)))
			return rc;
		apm45[nlag] = r.apm;
		nlag++;
	}
	return 0;
}

static void apm_checks(double rigid)
{
	add_check("apm.rigid", 0.03, rigid, "1", 0.1, TOL_ABS);
	add_check("apm.tail45.lag180", 0.46, apm45[nlag - 1], "1", 0.1, TOL_ABS);
	/* peak over the upper half of the sweep (Fig. 14 rises from 90 deg) */
	int best = 0;
	for (int i = 0; i < nlag; i++)
		if (lag_deg[i] >= 90 && (lag_deg[best] < 90 || apm45[i] > apm45[best]))
			best = i;
	add_check("apm.tail45.peak_lag", 160, lag_deg[best], "deg", 20, TOL_ABS);
	/* Fig. 14: a larger tail amplitude gives more AP_m for lags above 50 deg */
	int n = 0, up = 0;
	for (int i = 0; i < nlag; i++)
		if (lag_deg[i] > 50)
			n++, up += apm45[i] >= apm30[i];
	add_check("apm.share_of_lags>50_with_45_above_30", 1, n ? (double)up / n : 0, "1", 0,
		  TOL_BOOL);
}

static int plots(const char *dir)
{
	char path[4096];
	int rc;
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	static const char *titles[3] = {"Heading change, turning from rest (Fig. 3)",
					"Heading change, turning from 10 cm/s (Fig. 4)",
					"Heading change, spin bursts from 10 cm/s (Fig. 15)"};
	static const char *files[3] = {"heading_rest.svg", "heading_speed.svg",
				       "heading_burst.svg"};
	static char labels[2 * FISH_N_ROBOTS][32];
	static double px[FISH_N_ROBOTS][2], py[FISH_N_ROBOTS][2];
	for (int e = 0; e < 3; e++) {
		fsvg_series s[2 * FISH_N_ROBOTS];
		int ns = 0;
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &res[e][r];
			snprintf(labels[2 * r], sizeof labels[0], "model %c", 'A' + r);
			s[ns++] = (fsvg_series){labels[2 * r], colors[r], x->n, x->t, x->dtheta, 0, 0};
			/* the paper's end value and 180-deg time as points */
			px[r][0] = x->t[x->n - 1], py[r][0] = paper_turn[e][r][0];
			px[r][1] = paper_turn[e][r][1], py[r][1] = paper_turn[e][r][1] > 0 ? 180 : NAN;
			snprintf(labels[2 * r + 1], sizeof labels[0], "paper %c", 'A' + r);
			s[ns++] = (fsvg_series){labels[2 * r + 1], colors[r], 2, px[r], py[r], 1, 0};
		}
		snprintf(path, sizeof path, "%s/%s", dir, files[e]);
		if ((rc = fsvg_plot(path, titles[e], "time [s]", "heading change [deg]", s, ns, 0)))
			return rc;
	}
	static const char *pf[2] = {"path_speed.svg", "path_burst.svg"};
	for (int e = 1; e < 3; e++) {
		fsvg_series s[FISH_N_ROBOTS];
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			snprintf(labels[r], sizeof labels[0], "robot %c", 'A' + r);
			s[r] = (fsvg_series){labels[r], colors[r], res[e][r].n, res[e][r].x, res[e][r].y,
					     0, 0};
		}
		snprintf(path, sizeof path, "%s/%s", dir, pf[e - 1]);
		if ((rc = fsvg_plot(path, e == 1 ? "Path while turning from 10 cm/s"
						 : "Path with spin bursts (Fig. 16)",
				    "x north [m]", "y east [m]", s, FISH_N_ROBOTS, 1)))
			return rc;
	}
	static double pl[1] = {180}, pa[1] = {0.46}, pr0[1] = {0}, pr1[1] = {0.03};
	fsvg_series s[4] = {
		{"model A_t=45", "#d62728", nlag, lag_deg, apm45, 0, 0},
		{"model A_t=30", "#1f77b4", nlag, lag_deg, apm30, 0, 1},
		{"paper 45, 180", "#d62728", 1, pl, pa, 1, 0},
		{"paper rigid", "#000000", 1, pr0, pr1, 1, 0},
	};
	snprintf(path, sizeof path, "%s/apm_lag.svg", dir);
	return fsvg_plot(path, "AP_m against tail phase lag (Fig. 14)", "tail phase lag [deg]",
			 "AP_m", s, 4, 0);
}

static void print_table(void)
{
	int pass = 0;
	printf("%-40s %10s %10s %6s %10s %9s %s\n", "check", "paper", "model", "unit", "deviation",
	       "tolerance", "");
	for (int i = 0; i < nchecks; i++) {
		const check *c = &checks[i];
		char dev[32] = "", tol[32] = "exact";
		if (c->kind == TOL_REL) {
			snprintf(dev, sizeof dev, "%+.1f%%", 100 * (c->model - c->paper) / c->paper);
			snprintf(tol, sizeof tol, "%.0f%%", 100 * c->tol);
		} else if (c->kind == TOL_ABS) {
			snprintf(dev, sizeof dev, "%+.3g", c->model - c->paper);
			snprintf(tol, sizeof tol, "%.3g", c->tol);
		}
		printf("%-40s %10.4g %10.4g %6s %10s %9s %s\n", c->name, c->paper, c->model, c->unit,
		       dev, tol, c->pass ? "ok" : "FAIL");
		pass += c->pass;
	}
	printf("%d passed, %d failed\n", pass, nchecks - pass);
	printf("\nablations, turning from rest (one extension term at its neutral value):\n");
	printf("%-6s %-26s %12s %12s %10s\n", "robot", "term off", "dtheta_deg", "full_model", "t180_s");
	for (int i = 0; i < nabl; i++) {
		char t[48];
		snprintf(t, sizeof t, "%s.%s=0", abl[i].ext, abl[i].param);
		printf("%-6c %-26s %12.1f %12.1f %10.2f\n", abl[i].robot, t, abl[i].dtheta,
		       abl[i].dtheta_full, abl[i].t180);
	}
}

static void print_json(void)
{
	int pass = 0;
	static const char *kinds[] = {"relative", "absolute", "exact"};
	printf("{\"paper\": \"Passive appendages improve the maneuverability of fishlike robots\",\n"
	       " \"checks\": [\n");
	for (int i = 0; i < nchecks; i++) {
		const check *c = &checks[i];
		printf("  {\"name\": \"%s\", \"paper\": %.6g, ", c->name, c->paper);
		if (isfinite(c->model))
			printf("\"model\": %.6g, ", c->model);
		else
			printf("\"model\": null, ");
		printf("\"unit\": \"%s\", \"tolerance\": %.6g, \"kind\": \"%s\", \"pass\": %s}%s\n",
		       c->unit, c->tol, kinds[c->kind], c->pass ? "true" : "false",
		       i + 1 < nchecks ? "," : "");
		pass += c->pass;
	}
	printf(" ],\n \"ablations\": [\n");
	for (int i = 0; i < nabl; i++)
		printf("  {\"robot\": \"%c\", \"experiment\": \"rest\", \"neutral\": \"%s.%s\", "
		       "\"dtheta_deg\": %.4g, \"dtheta_full_deg\": %.4g, \"t180_s\": %.4g}%s\n",
		       abl[i].robot, abl[i].ext, abl[i].param, abl[i].dtheta, abl[i].dtheta_full,
		       abl[i].t180, i + 1 < nabl ? "," : "");
	printf(" ],\n \"passed\": %d, \"failed\": %d\n}\n", pass, nchecks - pass);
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
	nchecks = 0;
	int rc = run_plants();
	if (rc) {
		fprintf(stderr, "%s: plant integration failed (%s)\n", argv[0], strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	plant_checks();
	if ((rc = run_ablations())) {
		fprintf(stderr, "%s: plant integration failed (%s)\n", argv[0], strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	double rigid;
	if ((rc = run_apm(&o, &rigid))) {
		fprintf(stderr, "%s: panel method failed (%s)\n", argv[0], strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	apm_checks(rigid);
	if (o.out && (rc = plots(o.out))) {
		fprintf(stderr, "%s: --out '%s': cannot write the plots: %s\n", argv[0], o.out,
			strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	if (o.json)
		print_json();
	else
		print_table();
	int failed = 0;
	for (int i = 0; i < nchecks; i++)
		failed += !checks[i].pass;
	return o.strict && failed ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
