/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fish_fit.h - the fish paper's results as checks on the reduced plant, and
 * the calibration of its shared coefficients against them (MODEL.md,
 * "Calibration"); deterministic, no printing.
 *
 * Takes: a vector v[FISH_CB_N] of the shared coefficients (fish_calib_get
 * gives the defaults', fish_calib_apply puts it into one robot's params and
 * experiment config; NULL wherever a vector is taken runs the defaults as
 * fish_params_default holds them), and caller-owned result structs (they are
 * large: a fish_fit_runs holds 19 traced experiments).
 * Gives: the 16 experiments (4 kinds x 4 robots) and the turns from rest of
 * B-D with the tail locked (fish_fit_run_job, one at a time, so a caller may
 * spread them over threads; fish_fit_run_all runs them in turn); the checks
 * against the paper (fish_fit_plant_checks, fish_fit_apm_checks), each with
 * its tolerance and verdict; the ablations; the AP_m sweep of Fig. 14; the
 * same experiments with the panel fidelity; and the fit (fish_fit_run):
 * GSL Nelder-Mead on the bounded logarithms of the coefficients, each
 * check's deviation weighed by its tolerance (fish_fit_cost).  Progress goes
 * to a callback.  Links GSL (the fit alone).
 */
#ifndef FISH_FISH_FIT_H
#define FISH_FISH_FIT_H

#include "fish/fish_exp.h"
#include "fish/panel.h"

#include <stddef.h>

#define FISH_FIT_NEXP 4 /* the kinds of fish_exp_kind: rest, speed, burst, swim */
/* a swim-up "reaches" 10 cm/s within 5 %: it stops at the first period at or
 * above 10 cm/s, so a robot that gets there reads 0.100 or a little more */
#define FISH_FIT_SWIM_UP_MPS 0.095

/* "rest", "speed", "burst", "swim": the experiments' names in the checks */
extern const char *const fish_fit_exp_name[FISH_FIT_NEXP];
/* the paper: total turn [deg] and time to 180 deg [s] (< 0: never) of the
 * rest, speed and burst experiments (Figs. 3, 4, 15) */
extern const double fish_fit_paper_turn[3][FISH_N_ROBOTS][2];
/* the paper: turning displacement before 180 deg from 10 cm/s, body lengths
 * (Sec. IV-B; NAN for A) */
extern const double fish_fit_paper_disp[FISH_N_ROBOTS];

/* ---------------------------------------------------------------- checks */
typedef enum fish_tol_kind { FISH_TOL_REL = 0, FISH_TOL_ABS, FISH_TOL_BOOL } fish_tol_kind;

typedef struct fish_check {
	char name[64];
	double paper, model;
	const char *unit;  /* a string literal */
	double tol;        /* relative, absolute in unit, or 0 for an exact yes/no */
	fish_tol_kind kind;
	int pass;
} fish_check;

#define FISH_FIT_MAX_CHECKS 64
typedef struct fish_checks {
	fish_check c[FISH_FIT_MAX_CHECKS];
	int n;
} fish_checks;

/* Appends one check with its verdict (dropped when the list is full). */
void fish_check_add(fish_checks *cs, const char *name, double paper, double model,
		    const char *unit, double tol, fish_tol_kind kind);

/* ----------------------------------------------------------- calibration
 * The shared coefficients that the fit adjusts, each within a physical range;
 * the fit works on log(value), bounded. */
typedef struct fish_calib_param {
	const char *name, *what;
	double lo, hi;
	int fitted; /* 0: set by hand only (the panel fidelity's, which the fit does not run) */
} fish_calib_param;

enum { FISH_CB_BODY_H, FISH_CB_CD_BODY, FISH_CB_CD_TAIL, FISH_CB_CD_AXIAL, FISH_CB_SHED,
       FISH_CB_SHED_U, FISH_CB_THRUST, FISH_CB_WAKE_TAU, FISH_CB_WAKE_ENT, FISH_CB_SPIN_TAU,
       FISH_CB_SPIN_ENT, FISH_CB_H_B, FISH_CB_H_C1, FISH_CB_TAIL_M, FISH_CB_REST,
       FISH_CB_HINGE_DAMP, FISH_CB_BODY_J, FISH_CB_PANEL_SPAN, FISH_CB_PANEL_DT, FISH_CB_N };

extern const fish_calib_param fish_calib[FISH_CB_N];

/* The index of the coefficient named by the len characters at name, or -1. */
int fish_calib_find(const char *name, size_t len);
/* The calibrated values as fish_params_default and fish_exp_cfg_default hold them. */
void fish_calib_get(double v[FISH_CB_N]);
/* Puts v into robot p (its robot and tail already set) and experiment config e. */
void fish_calib_apply(const double v[FISH_CB_N], fish_params *p, fish_exp_cfg *e);

/* ------------------------------------------------------------ experiments */
typedef struct fish_fit_runs {
	fish_exp_result res[FISH_FIT_NEXP][FISH_N_ROBOTS];
	fish_exp_result locked[FISH_N_ROBOTS]; /* from rest, tail locked (B-D; A's unused) */
} fish_fit_runs;

/* The 16 experiments, then B-D from rest with the tail locked. */
#define FISH_FIT_NJOBS (FISH_FIT_NEXP * FISH_N_ROBOTS + FISH_N_ROBOTS - 1)

/* Runs job k (0 <= k < FISH_FIT_NJOBS) into its slot of runs; each job owns
 * its state and slot, so different jobs may run at once.  0 or a negative
 * errno. */
int fish_fit_run_job(int k, const double *cal, fish_fit_runs *runs);
/* Runs every job on one thread.  0, or the last job's error (the rest still run). */
int fish_fit_run_all(const double *cal, fish_fit_runs *runs);

/* How the fit runs the jobs of one evaluation: fish_fit_run_all's contract. */
typedef int (*fish_fit_runner)(void *ctx, const double *cal, fish_fit_runs *runs);

/* Total turn of experiment e: at the end, or for the bursts (the robot turns
 * back at every rest) the largest reached. */
double fish_fit_turn(int e, const fish_exp_result *x);

/* The checks of the plant experiments: turns and times to 180 deg, the
 * orderings of the robots, the displacements, the swimming tail phases, the
 * swim-ups, the free tail against the locked one. */
void fish_fit_plant_checks(const fish_fit_runs *runs, fish_checks *cs);

/* Each check's deviation in units of its tolerance, squared with a steep
 * wall beyond 0.8 of it and capped, plus smooth terms for the free tail's
 * margin over the locked one and for the swim-ups; *npass the checks passed. */
double fish_fit_cost(const fish_checks *cs, const fish_fit_runs *runs, int *npass);

/* Ablations: the rest turn of each robot with one extension term at its
 * neutral value, against the full model's (runs->res[FISH_EXP_REST]). */
typedef struct fish_ablation {
	char robot;
	const char *ext, *param;
	double dtheta, t180, dtheta_full;
} fish_ablation;

#define FISH_FIT_MAX_ABL 16
typedef struct fish_ablations {
	fish_ablation a[FISH_FIT_MAX_ABL];
	int n;
} fish_ablations;

int fish_fit_ablations(const double *cal, const fish_fit_runs *runs, fish_ablations *out);

/* The AP_m sweep of Figs. 10-14 with the panel method: the rigid foil and
 * the 30 and 45 deg tails at lags 0..180 deg every step_deg. */
#define FISH_FIT_NLAG_MAX 19
typedef struct fish_apm_sweep {
	double rigid;
	int n;
	double lag_deg[FISH_FIT_NLAG_MAX], apm30[FISH_FIT_NLAG_MAX], apm45[FISH_FIT_NLAG_MAX];
} fish_apm_sweep;

/* step_deg 10 or more; scratch the panel method's (large) state. */
int fish_fit_apm_sweep(panel_sim *scratch, int step_deg, fish_apm_sweep *out);
void fish_fit_apm_checks(const fish_apm_sweep *s, fish_checks *cs);

/* The 16 experiments with the panel fidelity (not checks: it is not
 * calibrated).  A run that diverges is kept as such (its t_fail_s); 0 or
 * another error. */
int fish_fit_run_panel(const double *cal, fish_exp_result pres[FISH_FIT_NEXP][FISH_N_ROBOTS]);

/* -------------------------------------------------------------------- fit */
typedef enum fish_fit_event {
	FISH_FIT_START,   /* before the first simplex */
	FISH_FIT_RESTART, /* a fresh simplex around the best point (restart >= 1) */
	FISH_FIT_ITER,    /* after an iteration (iteration, simplex valid) */
	FISH_FIT_DONE,    /* the best point is in v */
} fish_fit_event;

typedef struct fish_fit_progress {
	int n, idx[FISH_CB_N]; /* the fitted coefficients */
	int restart, iteration;
	int evals;             /* runs of the 16 experiments so far */
	double best_cost;
	int best_pass;         /* checks passed at the best point */
	int nchecks;           /* checks of the last run */
	double simplex;        /* the simplex's size */
	const double *best;    /* [FISH_CB_N] */
} fish_fit_progress;

typedef void (*fish_fit_progress_fn)(void *ctx, fish_fit_event ev, const fish_fit_progress *p);

typedef struct fish_fit_cfg {
	int max_iter;                 /* iterations over all restarts */
	fish_fit_runner run;          /* NULL: fish_fit_run_all */
	void *run_ctx;
	fish_fit_progress_fn progress; /* NULL: none */
	void *progress_ctx;
	fish_fit_runs *work;          /* the runs of each evaluation (caller-owned) */
} fish_fit_cfg;

/* Fits the coefficients marked fitted, starting from v (the others keep
 * theirs), restarting from the best point up to three times when the simplex
 * collapses; the best point is left in v.  0 or a negative errno. */
int fish_fit_run(const fish_fit_cfg *cfg, double v[FISH_CB_N]);

#endif
