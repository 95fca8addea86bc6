/* SPDX-License-Identifier: GPL-3.0-or-later */
/* fish_fit.c - the fish paper's checks and the calibration fit (see
 * fish_fit.h, MODEL.md "Calibration"). */
#include "fish/fish_fit.h"

#include <errno.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multimin.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180)

const char *const fish_fit_exp_name[FISH_FIT_NEXP] = {"rest", "speed", "burst", "swim"};

const double fish_fit_paper_turn[3][FISH_N_ROBOTS][2] = {
	{{155, -1}, {225, 10.4}, {235, 8.3}, {250, 4.9}},
	{{110, -1}, {204, 11.79}, {224, 7.38}, {295, 4.1}},
	{{110, -1}, {245, 7.5}, {290, 6.3}, {350, 5.6}},
};

const double fish_fit_paper_disp[FISH_N_ROBOTS] = {NAN, 0.97, 0.72, 0.53};

void fish_check_add(fish_checks *cs, const char *name, double paper, double model,
		    const char *unit, double tol, fish_tol_kind kind)
{
	if (cs->n >= FISH_FIT_MAX_CHECKS)
		return;
	fish_check *c = &cs->c[cs->n++];
	snprintf(c->name, sizeof c->name, "%s", name);
	c->paper = paper, c->model = model, c->unit = unit, c->tol = tol, c->kind = kind;
	if (kind == FISH_TOL_REL)
		c->pass = isfinite(model) && fabs(model - paper) <= tol * fabs(paper);
	else if (kind == FISH_TOL_ABS)
		c->pass = isfinite(model) && fabs(model - paper) <= tol;
	else
		c->pass = model == paper;
}

/* ---------------------------------------------------------- calibration */
const fish_calib_param fish_calib[FISH_CB_N] = {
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

int fish_calib_find(const char *name, size_t len)
{
	int k = -1;
	for (int c = 0; c < FISH_CB_N; c++)
		if (strlen(fish_calib[c].name) == len && !strncmp(fish_calib[c].name, name, len))
			k = c;
	return k;
}

void fish_calib_get(double v[FISH_CB_N])
{
	fish_params b, c;
	fish_exp_cfg e;
	fish_params_default(&b, FISH_B);
	fish_params_default(&c, FISH_C);
	fish_exp_cfg_default(&e, FISH_EXP_BURST);
	v[FISH_CB_BODY_H] = b.body_h_m, v[FISH_CB_CD_BODY] = b.cd_normal_body;
	v[FISH_CB_CD_TAIL] = b.cd_normal_tail, v[FISH_CB_CD_AXIAL] = b.cd_axial;
	v[FISH_CB_SHED] = b.shed_gain, v[FISH_CB_SHED_U] = b.shed_speed_gain;
	v[FISH_CB_THRUST] = b.thrust_gain;
	v[FISH_CB_WAKE_TAU] = b.ext.wake_tau_s, v[FISH_CB_WAKE_ENT] = b.ext.wake_entrain;
	v[FISH_CB_SPIN_TAU] = b.spin_tau_s, v[FISH_CB_SPIN_ENT] = b.spin_entrain;
	v[FISH_CB_H_B] = b.seg[0].h_root_m, v[FISH_CB_H_C1] = c.seg[0].h_root_m;
	v[FISH_CB_TAIL_M] = 1, v[FISH_CB_REST] = e.burst_off_s;
	v[FISH_CB_PANEL_SPAN] = b.panel_span_m;
	v[FISH_CB_HINGE_DAMP] = b.hinge_damp_nms;
	v[FISH_CB_BODY_J] = 1;
	v[FISH_CB_PANEL_DT] = b.panel_dt_s;
}

void fish_calib_apply(const double v[FISH_CB_N], fish_params *p, fish_exp_cfg *e)
{
	p->body_h_m = v[FISH_CB_BODY_H], p->cd_normal_body = v[FISH_CB_CD_BODY];
	p->cd_normal_tail = v[FISH_CB_CD_TAIL], p->cd_axial = v[FISH_CB_CD_AXIAL];
	p->shed_gain = v[FISH_CB_SHED], p->shed_speed_gain = v[FISH_CB_SHED_U];
	p->thrust_gain = v[FISH_CB_THRUST];
	p->ext.wake_tau_s = v[FISH_CB_WAKE_TAU], p->ext.wake_entrain = v[FISH_CB_WAKE_ENT];
	p->spin_tau_s = v[FISH_CB_SPIN_TAU], p->spin_entrain = v[FISH_CB_SPIN_ENT];
	if (p->robot == FISH_B)
		p->seg[0].h_root_m = p->seg[0].h_tip_m = v[FISH_CB_H_B];
	if (p->robot == FISH_C)
		p->seg[0].h_root_m = p->seg[0].h_tip_m = v[FISH_CB_H_C1];
	if (v[FISH_CB_TAIL_M] != 1 && p->n_seg) {
		double mt = 0;
		for (int i = 0; i < p->n_seg; i++) {
			p->seg[i].mass_kg *= v[FISH_CB_TAIL_M];
			p->seg[i].j_root_kgm2 *= v[FISH_CB_TAIL_M];
			mt += p->seg[i].mass_kg;
		}
		double m0 = p->body_mass_kg;
		p->body_mass_kg = p->mass_total_kg - p->rotor_mass_kg - mt;
		p->body_j_kgm2 *= p->body_mass_kg / m0; /* the same planform */
	}
	e->burst_off_s = v[FISH_CB_REST];
	p->hinge_damp_nms = v[FISH_CB_HINGE_DAMP];
	p->body_j_kgm2 *= v[FISH_CB_BODY_J];
	p->panel_span_m = v[FISH_CB_PANEL_SPAN];
	p->panel_dt_s = v[FISH_CB_PANEL_DT];
}

/* ------------------------------------------------------------ experiments */
int fish_fit_run_job(int k, const double *cal, fish_fit_runs *runs)
{
	if (k < 0 || k >= FISH_FIT_NJOBS)
		return -EINVAL;
	int locked = k >= FISH_FIT_NEXP * FISH_N_ROBOTS;
	int e = locked ? 0 : k / FISH_N_ROBOTS;
	int r = locked ? k - FISH_FIT_NEXP * FISH_N_ROBOTS + 1 : k % FISH_N_ROBOTS;
	fish_params p;
	fish_exp_cfg c;
	fish_params_default(&p, (fish_robot)r);
	fish_exp_cfg_default(&c, (fish_exp_kind)e);
	if (cal)
		fish_calib_apply(cal, &p, &c);
	if (locked)
		p.ext.tail_free = 0;
	return fish_exp_run(&p, &c, locked ? &runs->locked[r] : &runs->res[e][r]);
}

int fish_fit_run_all(const double *cal, fish_fit_runs *runs)
{
	int rc = 0;
	for (int k = 0; k < FISH_FIT_NJOBS; k++) {
		int e = fish_fit_run_job(k, cal, runs);
		if (e)
			rc = e;
	}
	return rc;
}

double fish_fit_turn(int e, const fish_exp_result *x)
{
	return e == FISH_EXP_BURST ? x->dtheta_max_deg : x->dtheta_deg;
}

void fish_fit_plant_checks(const fish_fit_runs *runs, fish_checks *cs)
{
	const fish_exp_result(*res)[FISH_N_ROBOTS] = runs->res;
	char nm[64];
	for (int e = 0; e < 3; e++) {
		const char *en = fish_fit_exp_name[e];
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			const fish_exp_result *x = &res[e][r];
			const double *pt = fish_fit_paper_turn[e][r];
			snprintf(nm, sizeof nm, "%s.%c.dtheta", en, 'A' + r);
			fish_check_add(cs, nm, pt[0], fish_fit_turn(e, x), "deg", 0.15, FISH_TOL_REL);
			if (pt[1] > 0) {
				snprintf(nm, sizeof nm, "%s.%c.t180", en, 'A' + r);
				fish_check_add(cs, nm, pt[1], x->t180_s, "s", 0.25, FISH_TOL_REL);
			} else {
				snprintf(nm, sizeof nm, "%s.%c.reaches_180", en, 'A' + r);
				fish_check_add(cs, nm, 0, x->t180_s >= 0, "bool", 0, FISH_TOL_BOOL);
			}
		}
		const fish_exp_result *b = &res[e][1], *c = &res[e][2], *d = &res[e][3];
		snprintf(nm, sizeof nm, "%s.order.t180_D<C<B", en);
		fish_check_add(cs, nm, 1,
			       d->t180_s > 0 && c->t180_s > d->t180_s &&
				       (b->t180_s > c->t180_s || b->t180_s < 0),
			       "bool", 0, FISH_TOL_BOOL);
		snprintf(nm, sizeof nm, "%s.order.dtheta_D>C>B>A", en);
		double tb = fish_fit_turn(e, b), tc = fish_fit_turn(e, c), td = fish_fit_turn(e, d);
		fish_check_add(cs, nm, 1, td > tc && tc > tb && tb > fish_fit_turn(e, &res[e][0]),
			       "bool", 0, FISH_TOL_BOOL);
	}
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "speed.%c.turn_displacement", 'A' + r);
		fish_check_add(cs, nm, fish_fit_paper_disp[r], res[1][r].disp_bl, "BL", 0.25,
			       FISH_TOL_REL);
	}
	fish_check_add(cs, "speed.order.turn_displacement_D<C<B", 1,
		       res[1][3].disp_bl < res[1][2].disp_bl && res[1][2].disp_bl < res[1][1].disp_bl,
		       "bool", 0, FISH_TOL_BOOL);
	/* the last tail's phase: B has one segment, C and D two */
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "swim.%c.tail_phase", 'A' + r);
		fish_check_add(cs, nm, 175, res[3][r].phase_tail_deg[r == 1 ? 0 : 1], "deg", 15,
			       FISH_TOL_ABS);
	}
	/* every robot swam up to 10 cm/s before its turn (Sec. V, Fig. 4; Sec. VI):
	 * the swim-up stops at the first period that reaches it, or at 60 s */
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "swim.%c.mean_speed_reaches_10cm/s", 'A' + r);
		fish_check_add(cs, nm, 1, res[1][r].v_start_mps >= FISH_FIT_SWIM_UP_MPS, "bool", 0,
			       FISH_TOL_BOOL);
	}
	/* the paper's mechanism (Sec. IV-V, Fig. 8): the passive tail is what
	 * turns a tailed robot further; locked, the same robot is a rigid foil */
	for (int r = 1; r < FISH_N_ROBOTS; r++) {
		snprintf(nm, sizeof nm, "rest.%c.free_tail_beats_locked", 'A' + r);
		fish_check_add(cs, nm, 1, res[0][r].dtheta_deg > runs->locked[r].dtheta_deg, "bool",
			       0, FISH_TOL_BOOL);
	}
}

/* An ordering or a yes/no that fails counts as 2 tolerances; the wall beyond
 * 0.8 of the tolerance makes the fit spend its effort on the checks near
 * their bound; the cap at 25 keeps a check the model cannot meet from
 * outweighing the rest. */
double fish_fit_cost(const fish_checks *cs, const fish_fit_runs *runs, int *npass)
{
	double cost = 0;
	*npass = 0;
	for (int i = 0; i < cs->n; i++) {
		const fish_check *c = &cs->c[i];
		double d;
		if (c->kind == FISH_TOL_REL)
			d = (c->model - c->paper) / (c->tol * fabs(c->paper));
		else if (c->kind == FISH_TOL_ABS)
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
		double lk = runs->locked[r].dtheta_deg;
		double m = lk > 0 ? runs->res[0][r].dtheta_deg / lk - 1 : 0;
		if (m < 0.03)
			cost += (0.03 - m) / 0.03 * ((0.03 - m) / 0.03);
	}
	/* the swim-ups, smooth: 5 mm/s short of 10 cm/s costs one tolerance */
	for (int r = 0; r < FISH_N_ROBOTS; r++) {
		double m = (0.10 - runs->res[1][r].v_start_mps) / 0.005;
		if (m > 0)
			cost += m * m < 25 ? m * m : 25;
	}
	return cost;
}

int fish_fit_ablations(const double *cal, const fish_fit_runs *runs, fish_ablations *out)
{
	static const char *const ext[][2] = {
		{"passive_tail", "free"}, {"wake_memory", "tau_s"}, {"added_mass", "scale"}};
	fish_exp_result *x = malloc(sizeof *x);
	if (!x)
		return -ENOMEM;
	out->n = 0;
	for (int r = 0; r < FISH_N_ROBOTS; r++)
		for (int k = 0; k < 3; k++) {
			if (r == 0 && k == 0)
				continue; /* A has no tail */
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, FISH_EXP_REST);
			if (cal)
				fish_calib_apply(cal, &p, &c);
			fish_ext_set(&p, ext[k][0], ext[k][1], 0);
			int rc = fish_exp_run(&p, &c, x);
			if (rc) {
				free(x);
				return rc;
			}
			if (out->n < FISH_FIT_MAX_ABL)
				out->a[out->n++] = (fish_ablation){(char)('A' + r), ext[k][0], ext[k][1],
								   x->dtheta_deg, x->t180_s,
								   runs->res[0][r].dtheta_deg};
		}
	free(x);
	return 0;
}

/* ------------------------------------------------------------------ AP_m */
int fish_fit_apm_sweep(panel_sim *scratch, int step_deg, fish_apm_sweep *out)
{
	panel_apm_result r;
	int rc, n = 64, spp = 100;
	if (step_deg < 10)
		return -EINVAL;
	if ((rc = panel_bodytail_apm(scratch, 0, 0, n, spp, &r)))
		return rc;
	out->rigid = r.apm;
	out->n = 0;
	for (int lag = 0; lag <= 180; lag += step_deg) {
		out->lag_deg[out->n] = lag;
		if ((rc = panel_bodytail_apm(scratch, 30 * DEG, lag * DEG, n, spp, &r)))
			return rc;
		out->apm30[out->n] = r.apm;
		if ((rc = panel_bodytail_apm(scratch, 45 * DEG, lag * DEG, n, spp, &r)))
			return rc;
		out->apm45[out->n] = r.apm;
		out->n++;
	}
	return 0;
}

void fish_fit_apm_checks(const fish_apm_sweep *s, fish_checks *cs)
{
	fish_check_add(cs, "apm.rigid", 0.03, s->rigid, "1", 0.1, FISH_TOL_ABS);
	fish_check_add(cs, "apm.tail45.lag180", 0.46, s->apm45[s->n - 1], "1", 0.1, FISH_TOL_ABS);
	/* peak over the upper half of the sweep (Fig. 14 rises from 90 deg) */
	int best = 0;
	for (int i = 0; i < s->n; i++)
		if (s->lag_deg[i] >= 90 && (s->lag_deg[best] < 90 || s->apm45[i] > s->apm45[best]))
			best = i;
	fish_check_add(cs, "apm.tail45.peak_lag", 160, s->lag_deg[best], "deg", 20, FISH_TOL_ABS);
	/* Fig. 14: a larger tail amplitude gives more AP_m for lags above 50 deg */
	int n = 0, up = 0;
	for (int i = 0; i < s->n; i++)
		if (s->lag_deg[i] > 50)
			n++, up += s->apm45[i] >= s->apm30[i];
	fish_check_add(cs, "apm.share_of_lags>50_with_45_above_30", 1, n ? (double)up / n : 0, "1",
		       0, FISH_TOL_BOOL);
}

/* ------------------------------------------------------- panel fidelity */
int fish_fit_run_panel(const double *cal, fish_exp_result pres[FISH_FIT_NEXP][FISH_N_ROBOTS])
{
	for (int e = 0; e < FISH_FIT_NEXP; e++)
		for (int r = 0; r < FISH_N_ROBOTS; r++) {
			fish_params p;
			fish_exp_cfg c;
			fish_params_default(&p, (fish_robot)r);
			fish_exp_cfg_default(&c, (fish_exp_kind)e);
			if (cal)
				fish_calib_apply(cal, &p, &c);
			c.panel = 1;
			int rc = fish_exp_run(&p, &c, &pres[e][r]);
			if (rc && rc != -EDOM)
				return rc;
			/* a diverging run (t_fail_s) is kept as such, the rest go on */
		}
	return 0;
}

/* -------------------------------------------------------------------- fit */
typedef struct fit_ctx {
	const fish_fit_cfg *cfg;
	fish_fit_progress pr;
	double best[FISH_CB_N];
	double base[FISH_CB_N]; /* the start: what is not fitted keeps it */
	fish_checks checks;     /* of the last evaluation */
} fit_ctx;

static void fit_decode(const fit_ctx *f, const gsl_vector *x, double *v)
{
	memcpy(v, f->base, sizeof f->base);
	for (int k = 0; k < f->pr.n; k++) {
		int i = f->pr.idx[k];
		double lo = fish_calib[i].lo, hi = fish_calib[i].hi;
		double z = gsl_vector_get(x, k), u = 1 / (1 + exp(-z));
		v[i] = exp(log(lo) + u * (log(hi) - log(lo)));
	}
}

static void fit_encode(const fit_ctx *f, const double *v, gsl_vector *x)
{
	for (int k = 0; k < f->pr.n; k++) {
		int i = f->pr.idx[k];
		double lo = fish_calib[i].lo, hi = fish_calib[i].hi;
		double lv = log(v[i] < lo ? lo : v[i] > hi ? hi : v[i]);
		double u = (lv - log(lo)) / (log(hi) - log(lo));
		u = u < 0.02 ? 0.02 : u > 0.98 ? 0.98 : u;
		gsl_vector_set(x, k, log(u / (1 - u)));
	}
}

static double fit_f(const gsl_vector *x, void *arg)
{
	fit_ctx *f = arg;
	const fish_fit_cfg *cfg = f->cfg;
	double v[FISH_CB_N];
	fit_decode(f, x, v);
	f->checks.n = 0;
	f->pr.nchecks = 0;
	int rc = cfg->run ? cfg->run(cfg->run_ctx, v, cfg->work) : fish_fit_run_all(v, cfg->work);
	if (rc)
		return 1e9;
	fish_fit_plant_checks(cfg->work, &f->checks);
	f->pr.nchecks = f->checks.n;
	int np;
	double cost = fish_fit_cost(&f->checks, cfg->work, &np);
	f->pr.evals++;
	if (cost < f->pr.best_cost) {
		f->pr.best_cost = cost, f->pr.best_pass = np;
		memcpy(f->best, v, sizeof f->best);
	}
	return cost;
}

static void report(const fit_ctx *f, fish_fit_event ev)
{
	if (f->cfg->progress)
		f->cfg->progress(f->cfg->progress_ctx, ev, &f->pr);
}

int fish_fit_run(const fish_fit_cfg *cfg, double v[FISH_CB_N])
{
	if (!cfg->work || cfg->max_iter < 0)
		return -EINVAL;
	fit_ctx *f = calloc(1, sizeof *f);
	if (!f)
		return -ENOMEM;
	f->cfg = cfg;
	f->pr.best_cost = INFINITY;
	f->pr.best = f->best;
	memcpy(f->base, v, sizeof f->base); /* the start: the defaults with any changes */
	memcpy(f->best, v, sizeof f->best);
	for (int i = 0; i < FISH_CB_N; i++)
		if (fish_calib[i].fitted)
			f->pr.idx[f->pr.n++] = i;
	gsl_vector *x = gsl_vector_alloc(f->pr.n), *step = gsl_vector_alloc(f->pr.n);
	gsl_multimin_fminimizer *m =
		gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, (size_t)f->pr.n);
	if (!x || !step || !m) {
		if (m)
			gsl_multimin_fminimizer_free(m);
		if (x)
			gsl_vector_free(x);
		if (step)
			gsl_vector_free(step);
		free(f);
		return -ENOMEM;
	}
	fit_encode(f, v, x);
	gsl_vector_set_all(step, 0.4);
	gsl_multimin_function fn = {fit_f, (size_t)f->pr.n, f};
	report(f, FISH_FIT_START);
	int it = 0;
	for (int restart = 0; restart < 4 && it < cfg->max_iter; restart++) {
		f->pr.restart = restart;
		if (restart) { /* a fresh simplex around the best point */
			fit_encode(f, f->best, x);
			report(f, FISH_FIT_RESTART);
		}
		gsl_multimin_fminimizer_set(m, &fn, x, step);
		for (; it < cfg->max_iter; it++) {
			if (gsl_multimin_fminimizer_iterate(m))
				break;
			double size = gsl_multimin_fminimizer_size(m);
			f->pr.iteration = it, f->pr.simplex = size;
			report(f, FISH_FIT_ITER);
			if (gsl_multimin_test_size(size, 2e-3) == GSL_SUCCESS)
				break;
		}
	}
	memcpy(v, f->best, sizeof f->best);
	gsl_multimin_fminimizer_free(m);
	gsl_vector_free(x), gsl_vector_free(step);
	report(f, FISH_FIT_DONE);
	free(f);
	return 0;
}
