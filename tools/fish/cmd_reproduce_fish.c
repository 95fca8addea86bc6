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
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multimin.h>
#include <pthread.h>
#include <unistd.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180)
#define NEXP 4
/* a swim-up "reaches" 10 cm/s within 5 %: it stops at the first period at or
 * above 10 cm/s, so a robot that gets there reads 0.100 or a little more */
#define SWIM_UP_MPS 0.095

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
	int fit, fit_iter;  /* --fit [--fit-iter N] */
	int panel;          /* --panel: A and B again with the panel fidelity */
	int nset;           /* --set NAME=VALUE */
	int set_idx[32];
	double set_val[32];
} repro_opts;

#define MAX_CHECKS 64
static check checks[MAX_CHECKS];
static int nchecks;
static fish_exp_result res[NEXP][FISH_N_ROBOTS];
static fish_exp_result res_locked[FISH_N_ROBOTS]; /* from rest, tail locked (B-D) */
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

/* ---------------------------------------------------------- calibration
 * The shared coefficients that `--fit` adjusts (MODEL.md, "Calibration"),
 * each within a physical range; the fit works on log(value), bounded. */
typedef struct calib_param {
	const char *name, *what;
	double lo, hi;
	int fitted; /* 0: --set only (the panel fidelity's, which the fit does not run) */
} calib_param;

enum { CB_BODY_H, CB_CD_BODY, CB_CD_TAIL, CB_CD_AXIAL, CB_SHED, CB_SHED_U, CB_THRUST,
       CB_WAKE_TAU, CB_WAKE_ENT, CB_SPIN_TAU, CB_SPIN_ENT, CB_H_B, CB_H_C1, CB_TAIL_M,
       CB_REST, CB_HINGE_DAMP, CB_BODY_J, CB_PANEL_SPAN, CB_PANEL_DT, CB_N };

static const calib_param calib[CB_N] = {
	{"body_h_m", "effective draft of the body", 0.015, 0.06, 1},
	{"cd_normal_body", "body lateral drag coefficient", 0.5, 4, 1},
	{"cd_normal_tail", "tail plate normal drag coefficient", 0.5, 3, 1},
	{"cd_axial", "body axial drag coefficient", 0.05, 0.5, 1},
	{"shed_gain", "trailing-edge shedding gain", 0.05, 2, 1},
	{"shed_speed_gain", "weight of the TE tangential speed in the shedding", 0.2, 10, 1},
	{"thrust_gain", "reactive thrust gain", 0.3, 3, 1},
	{"wake_memory.tau_s", "near-wake time constant", 0.3, 8, 1},
	{"wake_memory.entrain", "near-wake entrainment", 0.1, 0.99, 1},
	{"spin_tau_s", "time constant of the fluid the body's yaw entrains", 0.1, 8, 1},
	{"spin_entrain", "share of the body's yaw rate the fluid takes up", 0.01, 0.95, 1},
	{"tail_depth_B_m", "depth of B's 10 cm plate", 0.008, 0.05, 1},
	{"tail_depth_C1_m", "depth of C's first segment", 0.01, 0.05, 1},
	{"tail_mass_scale", "tail segment masses against the defaults", 0.5, 2, 1},
	{"burst_rest_s", "rest between bursts (the paper: the wheel slowed to a stop)", 0.3, 1.5, 1},
	{"hinge_damp_nms", "viscous friction of each tail hinge [N m s/rad]", 1e-6, 3e-3, 1},
	{"body_j_scale", "body yaw inertia against the defaults' (a solid planform)", 0.3, 1.5, 1},
	{"panel_span_m", "panel fidelity: depth the 2-D loads act over (--panel)", 0.005, 0.2, 0},
	{"panel_dt_s", "panel fidelity: time between panel steps (--panel)", 0.001, 0.01, 0},
};

/* The calibrated values as the defaults hold them. */
static void calib_get(double *v)
{
	fish_params b, c;
	fish_exp_cfg e;
	fish_params_default(&b, FISH_B);
	fish_params_default(&c, FISH_C);
	fish_exp_cfg_default(&e, FISH_EXP_BURST);
	v[CB_BODY_H] = b.body_h_m, v[CB_CD_BODY] = b.cd_normal_body;
	v[CB_CD_TAIL] = b.cd_normal_tail, v[CB_CD_AXIAL] = b.cd_axial;
	v[CB_SHED] = b.shed_gain, v[CB_SHED_U] = b.shed_speed_gain, v[CB_THRUST] = b.thrust_gain;
	v[CB_WAKE_TAU] = b.ext.wake_tau_s, v[CB_WAKE_ENT] = b.ext.wake_entrain;
	v[CB_SPIN_TAU] = b.spin_tau_s, v[CB_SPIN_ENT] = b.spin_entrain;
	v[CB_H_B] = b.seg[0].h_root_m, v[CB_H_C1] = c.seg[0].h_root_m;
	v[CB_TAIL_M] = 1, v[CB_REST] = e.burst_off_s, v[CB_PANEL_SPAN] = b.panel_span_m;
	v[CB_HINGE_DAMP] = b.hinge_damp_nms;
	v[CB_BODY_J] = 1;
	v[CB_PANEL_DT] = b.panel_dt_s;
}

static void calib_apply(const double *v, fish_params *p, fish_exp_cfg *e)
{
	p->body_h_m = v[CB_BODY_H], p->cd_normal_body = v[CB_CD_BODY];
	p->cd_normal_tail = v[CB_CD_TAIL], p->cd_axial = v[CB_CD_AXIAL];
	p->shed_gain = v[CB_SHED], p->shed_speed_gain = v[CB_SHED_U], p->thrust_gain = v[CB_THRUST];
	p->ext.wake_tau_s = v[CB_WAKE_TAU], p->ext.wake_entrain = v[CB_WAKE_ENT];
	p->spin_tau_s = v[CB_SPIN_TAU], p->spin_entrain = v[CB_SPIN_ENT];
	if (p->robot == FISH_B)
		p->seg[0].h_root_m = p->seg[0].h_tip_m = v[CB_H_B];
	if (p->robot == FISH_C)
		p->seg[0].h_root_m = p->seg[0].h_tip_m = v[CB_H_C1];
	if (v[CB_TAIL_M] != 1 && p->n_seg) {
		double mt = 0;
		for (int i = 0; i < p->n_seg; i++) {
			p->seg[i].mass_kg *= v[CB_TAIL_M], p->seg[i].j_root_kgm2 *= v[CB_TAIL_M];
			mt += p->seg[i].mass_kg;
		}
		double m0 = p->body_mass_kg;
		p->body_mass_kg = p->mass_total_kg - p->rotor_mass_kg - mt;
		p->body_j_kgm2 *= p->body_mass_kg / m0; /* the same planform */
	}
	e->burst_off_s = v[CB_REST];
	p->hinge_damp_nms = v[CB_HINGE_DAMP];
	p->body_j_kgm2 *= v[CB_BODY_J];
	p->panel_span_m = v[CB_PANEL_SPAN];
	p->panel_dt_s = v[CB_PANEL_DT];
}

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
			int k = -1;
			for (int c = 0; eq && c < CB_N; c++)
				if (strlen(calib[c].name) == (size_t)(eq - a) &&
				    !strncmp(calib[c].name, a, eq - a))
					k = c;
			char *end = NULL;
			double v = eq ? strtod(eq + 1, &end) : NAN;
			if (k >= 0 && eq[1] && !*end && !(v >= calib[k].lo && v <= calib[k].hi)) {
				fprintf(stderr, "%s: --set %s: %g is outside [%g, %g] (%s)\n", argv[0],
					calib[k].name, v, calib[k].lo, calib[k].hi, calib[k].what);
				return -EINVAL;
			}
			if (k == CB_PANEL_DT && eq[1] && !*end &&
			    fabs(v * 1e3 - round(v * 1e3)) > 1e-6) {
				fprintf(stderr, "%s: --set panel_dt_s: %g s is not a whole number of the "
					"plant's 1 ms steps\n", argv[0], v);
				return -EINVAL;
			}
			if (k < 0 || !eq[1] || *end || o->nset >= 32) {
				fprintf(stderr, "%s: --set '%s': want NAME=VALUE, NAME one of:\n", argv[0], a);
				for (int c = 0; c < CB_N; c++)
					fprintf(stderr, "  %-22s %s, in [%g, %g]\n", calib[c].name, calib[c].what,
						calib[c].lo, calib[c].hi);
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
		if (k >= NEXP * FISH_N_ROBOTS + FISH_N_ROBOTS - 1)
			return NULL;
		/* the 16 experiments, then B-D from rest with the tail locked */
		int locked = k >= NEXP * FISH_N_ROBOTS;
		int e = locked ? 0 : k / FISH_N_ROBOTS;
		int r = locked ? k - NEXP * FISH_N_ROBOTS + 1 : k % FISH_N_ROBOTS;
		fish_params p;
		fish_exp_cfg c;
		fish_params_default(&p, (fish_robot)r);
		fish_exp_cfg_default(&c, (fish_exp_kind)e);
		if (j->calib)
			calib_apply(j->calib, &p, &c);
		if (locked)
			p.ext.tail_free = 0;
		int rc = fish_exp_run(&p, &c, locked ? &res_locked[r] : &res[e][r]);
		if (rc) {
			pthread_mutex_lock(&j->mu);
			j->rc = rc;
			pthread_mutex_unlock(&j->mu);
		}
	}
}

/* The 16 experiments (4 kinds x 4 robots) and the turns from rest of B-D
 * with the tail locked, on as many threads as the host has cores (each
 * experiment is deterministic and owns its state). */
static int run_plants_with(const double *cal)
{
	plant_job j = {cal, 0, 0, PTHREAD_MUTEX_INITIALIZER};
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

static double cur_cal[CB_N]; /* what run_plants and the ablations use */
static int have_cal;

static int run_plants(void)
{
	return run_plants_with(have_cal ? cur_cal : NULL);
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
	/* every robot swam up to 10 cm/s before its turn (Sec. V, Fig. 4; Sec. VI):
	 * the swim-up stops at the first period that reaches it, or at 60 s */
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "swim.%c.mean_speed_reaches_10cm/s", 'A' + r);
		add_check(nm, 1, res[1][r].v_start_mps >= SWIM_UP_MPS, "bool", 0, TOL_BOOL);
	}
	/* the paper's mechanism (Sec. IV-V, Fig. 8): the passive tail is what
	 * turns a tailed robot further; locked, the same robot is a rigid foil */
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "rest.%c.free_tail_beats_locked", 'A' + r);
		add_check(nm, 1, res[0][r].dtheta_deg > res_locked[r].dtheta_deg, "bool", 0, TOL_BOOL);
	}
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
			if (have_cal)
				calib_apply(cur_cal, &p, &c);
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
	{ /* the swim-ups before the turns from 10 cm/s: each period's mean speed */
		static double tu[FISH_N_ROBOTS][FISH_SWIM_UP_MAX], vu[FISH_N_ROBOTS][FISH_SWIM_UP_MAX];
		static double tt[2], vt[2] = {10, 10};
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

/* --panel: the four robots through the same experiments with the panel
 * fidelity, against the paper and the reduced model.  Not checks: the panel
 * fidelity is not calibrated (its one scale, the depth of the 2-D loads, is
 * the body's draft). */
static fish_exp_result pres[NEXP][FISH_N_ROBOTS];
static int have_panel;

static int run_panel(void)
{
	for (int e = 0; e < NEXP; e++)
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, (fish_exp_kind)e);
			if (have_cal)
				calib_apply(cur_cal, &p, &c);
			c.panel = 1;
			int rc = fish_exp_run(&p, &c, &pres[e][r]);
			if (rc && rc != -EDOM)
				return rc;
			/* a diverging run (t_fail_s) is shown as such, the rest go on */
		}
	have_panel = 1;
	return 0;
}

static void print_panel(void)
{
	fish_params p;
	fish_exp_cfg ec;
	fish_params_default(&p, FISH_A);
	fish_exp_cfg_default(&ec, FISH_EXP_REST);
	if (have_cal)
		calib_apply(cur_cal, &p, &ec);
	printf("\npanel fidelity (plant.fidelity: panel): the panel method's circulatory loads on "
	       "the planform,\n%d panels, a panel step every %.0f ms, wake of %d; loads per unit "
	       "depth x %.2f cm; not calibrated\n",
	       p.panel_n, 1e3 * p.panel_dt_s, p.panel_wake_max, 100 * p.panel_span_m);
	printf("%-6s %-6s %12s %12s %12s %10s %10s %10s\n", "robot", "exp", "paper_deg",
	       "reduced_deg", "panel_deg", "paper_t180", "reduced", "panel");
	int failed = 0;
	for (int e = 0; e < 3; e++)
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &pres[e][r];
			if (x->t_fail_s > 0) {
				printf("%-6c %-6s %12.0f %12.1f %12s %10.2f %10.2f   diverged at %.2f s",
				       'A' + r, exp_name[e], paper_turn[e][r][0], turn_of(e, &res[e][r]),
				       "-", paper_turn[e][r][1], res[e][r].t180_s, x->t_fail_s);
				if (x->t_swim_s > 0 && x->t_fail_s > x->t_swim_s)
					printf(", %.2f s after the swim-up", x->t_fail_s - x->t_swim_s);
				printf("\n");
				failed++;
				continue;
			}
			printf("%-6c %-6s %12.0f %12.1f %12.1f %10.2f %10.2f %10.2f\n", 'A' + r,
			       exp_name[e], paper_turn[e][r][0], turn_of(e, &res[e][r]),
			       turn_of(e, x), paper_turn[e][r][1], res[e][r].t180_s, x->t180_s);
		}
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		if (pres[3][r].t_fail_s > 0) {
			printf("%-6c %-6s %12s %12.1f %12s   diverged at %.2f s\n", 'A' + r, "swim",
			       "170-180", res[3][r].phase_tail_deg[r > 1], "-", pres[3][r].t_fail_s);
			failed++;
			continue;
		}
		printf("%-6c %-6s %12s %12.1f %12.1f   (last tail gyro against the body gyro, swimming)\n",
		       'A' + r, "swim", "170-180", res[3][r].phase_tail_deg[r > 1],
		       pres[3][r].phase_tail_deg[r > 1]);
	}
	printf("%-6s %-6s %12s %12.3f %12.3f   (mean speed, m/s)\n", "A", "swim", "-",
	       res[3][0].v_mean_mps, pres[3][0].v_mean_mps);
	if (failed)
		printf("%d panel-fidelity runs diverged (a step left the valid state, plant/fish/MODEL.md, "
		       "'Panel fidelity'); their figures are not shown\n", failed);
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
	fish_exp_cfg sc;
	fish_exp_cfg_default(&sc, FISH_EXP_SPEED);
	printf("\nswim-up to 10 cm/s before the turn (the speed experiment; at most %.0f s):\n",
	       sc.swim_max_s);
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		printf("  %c  %.3f m/s after %5.1f s%s\n", 'A' + r, res[1][r].v_start_mps,
		       res[1][r].t_swim_s, res[1][r].v_start_mps >= SWIM_UP_MPS ? "" : "  (never reached)");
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
	printf(" ],\n \"swim_up\": [\n");
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		printf("  {\"robot\": \"%c\", \"v_mps\": %.4g, \"t_s\": %.4g}%s\n", 'A' + r,
		       res[1][r].v_start_mps, res[1][r].t_swim_s, r + 1 < FISH_N_ROBOTS ? "," : "");
	printf(" ],\n \"ablations\": [\n");
	for (int i = 0; i < nabl; i++)
		printf("  {\"robot\": \"%c\", \"experiment\": \"rest\", \"neutral\": \"%s.%s\", "
		       "\"dtheta_deg\": %.4g, \"dtheta_full_deg\": %.4g, \"t180_s\": %.4g}%s\n",
		       abl[i].robot, abl[i].ext, abl[i].param, abl[i].dtheta, abl[i].dtheta_full,
		       abl[i].t180, i + 1 < nabl ? "," : "");
	printf(" ],\n");
	if (have_cal) {
		printf(" \"calibration\": {");
		for (int i = 0; i < CB_N; i++)
			printf("\"%s\": %.6g%s", calib[i].name, cur_cal[i], i + 1 < CB_N ? ", " : "");
		printf("},\n");
	}
	if (have_panel) {
		printf(" \"panel_fidelity\": [\n");
		for (int e = 0; e < 3; e++)
			for (int r = 0; r < FISH_N_ROBOTS; r++) {
				const fish_exp_result *x = &pres[e][r];
				printf("  {\"robot\": \"%c\", \"experiment\": \"%s\", \"paper_deg\": %.4g, "
				       "\"reduced_deg\": %.4g, ", 'A' + r, exp_name[e], paper_turn[e][r][0],
				       turn_of(e, &res[e][r]));
				if (x->t_fail_s > 0)
					printf("\"panel_deg\": null, \"panel_diverged_at_s\": %.4g, ",
					       x->t_fail_s);
				else
					printf("\"panel_deg\": %.4g, ", turn_of(e, x));
				printf("\"paper_t180_s\": %.4g, \"reduced_t180_s\": %.4g, ",
				       paper_turn[e][r][1], res[e][r].t180_s);
				if (x->t_fail_s > 0)
					printf("\"panel_t180_s\": null},\n");
				else
					printf("\"panel_t180_s\": %.4g},\n", x->t180_s);
			}
		for (int r = 1; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &pres[3][r];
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
	printf(" \"passed\": %d, \"failed\": %d\n}\n", pass, nchecks - pass);
}

/* ---------------------------------------------------------------- --fit */

/* Each check's deviation in units of its tolerance, squared, with a steep
 * wall beyond 0.8 of it, so the fit spends its effort on the checks near
 * their bound; capped at 25, so a check the model cannot meet does not
 * outweigh the rest; an ordering or a yes/no that fails counts as 2
 * tolerances. */
static double checks_cost(int *npass)
{
	double cost = 0;
	*npass = 0;
	for (int i = 0; i < nchecks; i++) {
		const check *c = &checks[i];
		double d;
		if (c->kind == TOL_REL)
			d = (c->model - c->paper) / (c->tol * fabs(c->paper));
		else if (c->kind == TOL_ABS)
			d = (c->model - c->paper) / c->tol;
		else
			d = c->pass ? 0 : 2;
		if (!isfinite(d))
			d = 3;
		double over = fabs(d) - 0.8, ci = d * d + (over > 0 ? 30 * over * over : 0);
		cost += ci < 25 ? ci : 25;
		*npass += c->pass;
	}
	/* the free_tail_beats_locked checks, smooth: the free tail's turn should
	 * exceed the locked one's by at least 3 % */
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		double lk = res_locked[r].dtheta_deg, m = lk > 0 ? res[0][r].dtheta_deg / lk - 1 : 0;
		if (m < 0.03)
			cost += (0.03 - m) / 0.03 * ((0.03 - m) / 0.03);
	}
	/* the swim-ups, smooth: 5 mm/s short of 10 cm/s costs one tolerance */
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		double m = (0.10 - res[1][r].v_start_mps) / 0.005;
		if (m > 0)
			cost += m * m < 25 ? m * m : 25;
	}
	return cost;
}

typedef struct fit_ctx {
	int evals, best_pass;
	double best_cost, best[CB_N];
	double base[CB_N]; /* the start: what is not fitted keeps it */
	int idx[CB_N], n;  /* the fitted coefficients */
} fit_ctx;

static void fit_decode(const fit_ctx *f, const gsl_vector *x, double *v)
{
	memcpy(v, f->base, sizeof f->base);
	for (int k = 0; k < f->n; k++) {
		int i = f->idx[k];
		double z = gsl_vector_get(x, k), u = 1 / (1 + exp(-z));
		v[i] = exp(log(calib[i].lo) + u * (log(calib[i].hi) - log(calib[i].lo)));
	}
}

static void fit_encode(const fit_ctx *f, const double *v, gsl_vector *x)
{
	for (int k = 0; k < f->n; k++) {
		int i = f->idx[k];
		double lv = log(v[i] < calib[i].lo ? calib[i].lo : v[i] > calib[i].hi ? calib[i].hi : v[i]);
		double u = (lv - log(calib[i].lo)) / (log(calib[i].hi) - log(calib[i].lo));
		u = u < 0.02 ? 0.02 : u > 0.98 ? 0.98 : u;
		gsl_vector_set(x, k, log(u / (1 - u)));
	}
}

static double fit_f(const gsl_vector *x, void *arg)
{
	fit_ctx *f = arg;
	double v[CB_N];
	fit_decode(f, x, v);
	nchecks = 0;
	if (run_plants_with(v))
		return 1e9;
	plant_checks();
	int np;
	double cost = checks_cost(&np);
	f->evals++;
	if (cost < f->best_cost) {
		f->best_cost = cost, f->best_pass = np;
		memcpy(f->best, v, sizeof f->best);
	}
	return cost;
}

static void print_calib(FILE *out, const double *v)
{
	for (int i = 0; i < CB_N; i++)
		fprintf(out, "  %-22s %10.5g   %s [%g, %g]\n", calib[i].name, v[i], calib[i].what,
			calib[i].lo, calib[i].hi);
}

static int run_fit(int max_iter, double *v)
{
	static fit_ctx f;
	memset(&f, 0, sizeof f);
	f.best_cost = INFINITY;
	memcpy(f.base, v, sizeof f.base); /* the start: the defaults with any --set */
	memcpy(f.best, v, sizeof f.best);
	for (int i = 0; i < CB_N; i++)
		if (calib[i].fitted)
			f.idx[f.n++] = i;
	gsl_vector *x = gsl_vector_alloc(f.n), *step = gsl_vector_alloc(f.n);
	fit_encode(&f, v, x);
	gsl_vector_set_all(step, 0.4);
	gsl_multimin_function fn = {fit_f, (size_t)f.n, &f};
	gsl_multimin_fminimizer *m =
		gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, (size_t)f.n);
	if (!m) {
		gsl_vector_free(x), gsl_vector_free(step);
		return -ENOMEM;
	}
	fprintf(stderr, "fit: %d coefficients, Nelder-Mead (GSL nmsimplex2) on bounded logs, "
			"restarted from the best point when the simplex collapses\n", f.n);
	int it = 0;
	for (int restart = 0; restart < 4 && it < max_iter; restart++) {
		if (restart) { /* a fresh simplex around the best point */
			fit_encode(&f, f.best, x);
			fprintf(stderr, "fit: restart %d from cost %.3f\n", restart, f.best_cost);
		}
		gsl_multimin_fminimizer_set(m, &fn, x, step);
		for (; it < max_iter; it++) {
			if (gsl_multimin_fminimizer_iterate(m))
				break;
			double size = gsl_multimin_fminimizer_size(m);
			if (it % 10 == 0)
				fprintf(stderr, "fit: iteration %4d, %5d runs of the 16 experiments, cost %.3f, "
						"%d of %d checks pass, simplex %.3g\n",
					it, f.evals, f.best_cost, f.best_pass, nchecks, size);
			if (it % 50 == 0) {
				fprintf(stderr, "fit: best so far:");
				for (int k = 0; k < f.n; k++)
					fprintf(stderr, " --set %s=%.5g", calib[f.idx[k]].name, f.best[f.idx[k]]);
				fprintf(stderr, "\n");
			}
			if (gsl_multimin_test_size(size, 2e-3) == GSL_SUCCESS)
				break;
		}
	}
	memcpy(v, f.best, sizeof f.best);
	gsl_multimin_fminimizer_free(m);
	gsl_vector_free(x), gsl_vector_free(step);
	fprintf(stderr, "fit: best cost %.3f after %d runs\n", f.best_cost, f.evals);
	return 0;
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
	int rc;
	calib_get(cur_cal);
	for (int i = 0; i < o.nset; i++)
		cur_cal[o.set_idx[i]] = o.set_val[i], have_cal = 1;
	if (o.fit) {
		if ((rc = run_fit(o.fit_iter ? o.fit_iter : 400, cur_cal))) {
			fprintf(stderr, "%s: the fit failed (%s)\n", argv[0], strerror(-rc));
			return HIL_EXIT_RUNTIME;
		}
		have_cal = 1;
	}
	if (have_cal && !o.json) {
		printf("calibration used (defaults are in fish_params_default):\n");
		print_calib(stdout, cur_cal);
		printf("\n");
	}
	nchecks = 0;
	rc = run_plants();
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
	if (o.panel && (rc = run_panel())) {
		fprintf(stderr, "%s: the panel fidelity failed (%s)\n", argv[0], strerror(-rc));
		return HIL_EXIT_RUNTIME;
	}
	if (o.json) {
		print_json();
	} else {
		print_table();
		if (o.panel)
			print_panel();
	}
	int failed = 0;
	for (int i = 0; i < nchecks; i++)
		failed += !checks[i].pass;
	return o.strict && failed ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
