/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_internal.h - what the discrepancy engine's stages (explain.h)
 * share: the model (the config's parameters with some set on top), the
 * context every simulation reads, a candidate term as scored and fitted,
 * and the functions one stage calls in another (prefix ex_; not part of
 * the API).  The stages, each a file:
 *
 *   explain_sim.c         replay: the commands at each tick, one simulation
 *                         of a model, batches of them on threads, residuals
 *   explain_observe.c     the observations, the measured initial state, the
 *                         restarts, the impacts left out, the closed loop's
 *                         floor; diagnosis and per-channel noise limits
 *   explain_score.c       the candidates: the plant's table, each term's score
 *   explain_fit.c         fits (GSL LM, refined grids), cross-validation, a
 *                         candidate's held-out test, fits side by side
 *   explain_run.c         acceptance: the sign-flip null, the rounds, the
 *                         screen of a long record, the verdict
 *   explain_visibility.c  how visible given parameters are in a record
 */
#ifndef HIL_EXPLAIN_INTERNAL_H
#define HIL_EXPLAIN_INTERNAL_H

#include <pthread.h>

#include "explain.h"

#define MAX_SET (HIL_MAX_PARAMS + 4 * HIL_EXPLAIN_MAX_PARAMS)
#define GRID_N 9
#define GRID_L 6   /* points about a configured value off the neutral */
#define GRID_T (GRID_N + GRID_L)
#define RG_MAX 96   /* evaluated points of a non-smooth parameter kept */
#define MAX_BLOCKS 20

/* A model: the config's parameters with these set on top. */
typedef struct model {
	size_t n;
	char name[MAX_SET][96];
	double v[MAX_SET];
	int noisy;               /* the plant's noise on, seed + noisy (the loop's floor) */
} model;

/* What every simulation shares (read-only while simulating). */
typedef struct ctx {
	const hil_config *c;
	const hil_plant_ops *ops;
	double t0, dt;
	size_t n_ticks, n_in;
	double *u;               /* n_ticks x n_in; NAN: the controller's */
	const hil_explain_ctrl *ctrl;
	int closed;              /* some command is the controller's */
	int64_t tick0;           /* absolute tick of replay tick 0 */
	double *ub;              /* closed: the inputs the base model applied */
	size_t n_obs;            /* sorted by tick */
	uint32_t *tick, *port, *chan, *block;
	double *y, *w;           /* measured (port units), 1 / sigma */
	size_t n_blocks;
	int threads;
	size_t n_sims;
	pthread_mutex_t mu;
	pthread_cond_t slot_cv;  /* at most threads simulations at once, whichever */
	int slots_free;          /* thread asks (a batch, fits side by side) */
	void *plant0;            /* the config's plant as created: its parameter values */
	size_t n_init;           /* the measured initial state, applied to every run */
	uint32_t init_port[HIL_EXPLAIN_MAX_INIT];
	double init_v[HIL_EXPLAIN_MAX_INIT];
	size_t rs_every;         /* restarts every this many ticks (0: none) */
	size_t n_rsp;            /* ports a restart sets */
	uint32_t rs_port[128];
	double rs_half[128];     /* half the reading's quantum, port units (0: exact) */
	size_t n_rev;            /* restart events, sorted by tick: each port at its own */
	uint32_t *rev_tick, *rev_i; /* sample nearest each restart time */
	double *rev_v;
	int joint_hidden;        /* the hidden state is fitted with every candidate */
	uint32_t *ev_tick;       /* non-NULL: ex_simulate_u appends the steps the state jumped in */
	size_t n_ev;
} ctx;

/* A candidate term: the parameters chosen, where their fit starts, its score. */
typedef struct term {
	const plant_ext_desc *d;
	size_t np;                     /* parameters fitted */
	int pi[HIL_EXPLAIN_MAX_PARAMS];  /* their index in d->params */
	double start[HIL_EXPLAIN_MAX_PARAMS];
	double value0[HIL_EXPLAIN_MAX_PARAMS];  /* in the current model */
	double score;
	/* the non-smooth parameter's points evaluated while scoring, with their
	 * per-block errors: the grid fit starts from them */
	size_t ng;
	double gv[RG_MAX], gbs[RG_MAX][MAX_BLOCKS];
	int confirm;   /* start is a screen's fit: a local search about it */
	int revisit;   /* an accepted term: new parameters and its fitted ones, jointly */
	unsigned dead; /* smooth parameters (bit k: d->params[k]) that did nothing where
			  the term was scored (a film's slack width while its gain is 0) */
	/* a pair fitted jointly as one candidate: parameters n1 on are d2's */
	const plant_ext_desc *d2;
	size_t n1;
	/* the plant's hidden initial state fitted with it: its last nh
	 * parameters are dh's (ex_fit_candidate) */
	const plant_ext_desc *dh;
	size_t nh;
} term;

/* The table entry parameter k of t belongs to, and the parameter. */
static inline const plant_ext_desc *ex_tdesc(const term *t, size_t k)
{
	return t->dh && k + t->nh >= t->np ? t->dh : t->d2 && k >= t->n1 ? t->d2 : t->d;
}
static inline const plant_ext_param *ex_tpar(const term *t, size_t k)
{
	return &ex_tdesc(t, k)->params[t->pi[k]];
}
/* Its name: TERM, or TERM+TERM2 for a pair. */
void ex_tname(const term *t, char *buf, size_t n);

/* The current model's channels, for judging a candidate channel by channel. */
typedef struct chref {
	size_t n_ch;
	double ss[HIL_EXPLAIN_MAX_CH], lim[HIL_EXPLAIN_MAX_CH];
	size_t cnt[HIL_EXPLAIN_MAX_CH];
} chref;

/* One candidate's fit, run on a thread of its own. */
typedef struct fitjob {
	ctx *x;
	const model *cur;
	const term *t;
	double infl;
	const double *bse_base;
	const chref *cr;
	int round;
	const hil_explain_opts *o;
	hil_explain_cand *cd;
	size_t term_i, cand_i;
	double z[HIL_EXPLAIN_MAX_PARAMS], sdz[HIL_EXPLAIN_MAX_PARAMS];
	double bse[MAX_BLOCKS];   /* held-out SSE of each block at the fit */
} fitjob;

/* ---------------------------------------------- replay (explain_sim.c) */

/* The context for c's plant under o (threads, blocks), its lock and slots
 * set up; ex_ctx_free releases what the stages allocated in it. */
void ex_ctx_init(ctx *x, const hil_config *c, const hil_explain_opts *o);
void ex_ctx_free(ctx *x);
/* The commands at each tick (x->u); where they are missing and a
 * controller is given, the closed loop set up. */
int ex_replay_setup(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
		    char *err, size_t errn);
void ex_model_set(model *m, const char *name, double v);
/* A parameter's value in m, else in the config, else the plant's default. */
double ex_current(const ctx *x, const model *m, const char *name, double neutral);
/* Simulate m; pred gets the expected reading at every observation.
 * 0, or -1 when the plant failed (pred then NAN). */
int ex_simulate(ctx *x, const model *m, double *pred);
/* As ex_simulate; u_applied (n_ticks x n_in, or NULL) gets the inputs applied. */
int ex_simulate_u(ctx *x, const model *m, double *pred, double *u_applied);
/* Simulate the n models m on threads; pred[i] and rc[i] as ex_simulate's. */
void ex_run_batch(ctx *x, const model *m, size_t n, double **pred, int *rc);
/* Weighted residual r = (y - pred) w; its sum of squares over mask (NULL: all). */
double ex_resid(const ctx *x, const double *pred, double *r, const unsigned char *mask);
/* The weighted sum of squares of each block. */
void ex_block_sse(const ctx *x, const double *pred, double *sse);
double ex_now_s(void);

/* ------------------- observation and diagnosis (explain_observe.c) */

/* The observations: every weighed output channel, thinned, sorted by tick;
 * the measured initial state and the restarts with them. */
int ex_observe(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
	       char *err, size_t errn);
/* The samples next to the state jumps of the models m left out (along
 * compacted with them).  0, or -1 (nothing left out). */
int ex_leave_out_impacts(ctx *x, const model *m, size_t nm, hil_explain_result *r, double *along);
/* Closed loop: each channel's floor measured and its weight set by it. */
int ex_loop_floor(ctx *x, hil_explain_result *r);
double ex_lag1(const double *r, size_t n);
/* The base model's residual diagnosed into r->ch. */
void ex_diagnose(ctx *x, hil_explain_result *r, const double *pred);
/* Each channel's weighted sum of squares and sample count under pred. */
void ex_per_channel(const ctx *x, const double *pred, double *ss, size_t *cnt, size_t nch);
/* Each channel's RMS / noise under pred and its limit. */
void ex_channel_limits(const ctx *x, const double *pred, size_t nch, double limit_fixed, double *ratio,
		       double *limit);

/* ------------------------------------- candidates (explain_score.c) */

/* TERM.PARAM of d's parameter k. */
void ex_pname(const plant_ext_desc *d, size_t k, char *buf, size_t n);
/* A geometric grid over a non-smooth parameter's range (the neutral left out). */
size_t ex_grid(const plant_ext_param *p, double *g);
/* The plant's table, in its order or shuffled by o->order_seed. */
size_t ex_table(const ctx *x, const hil_explain_opts *o, const plant_ext_desc **t);
/* Score every candidate against the residual r0 of the current model
 * (coarse: each smooth parameter also at four points across its range). */
void ex_score_all(ctx *x, const model *cur, const double *r0, const plant_ext_desc **tab, size_t nt,
		  const int *used, term *out, double min_col, int coarse);

/* ------------------------------------------- fitting (explain_fit.c) */

/* The states no port measures fitted on cur and listed with the initial
 * state (again: fitted anew after a term was accepted). */
void ex_fit_hidden(ctx *x, model *cur, hil_explain_result *r, const hil_explain_opts *o, int again);
/* Fit candidate t (cross-validated) and fill cd: held-out error, p-value,
 * the fitted values (z, sdz: unit scale), each block's held-out SSE (bse,
 * may be NULL); a significant one judged channel by channel against cr (the
 * current model's) and for plausibility. */
void ex_fit_candidate(ctx *x, const model *cur, const term *t, double infl, const double *bse_base,
		      const chref *cr, int round, const hil_explain_opts *o, hil_explain_cand *cd, double *z,
		      double *sdz, double *bse);
/* The jobs side by side; each one's answer is its own alone. */
void ex_run_fits(fitjob *jobs, size_t n);

/* ------------------------------------------ acceptance (explain_run.c) */

/* One-sided p-value of sum d_b under the sign-flip null, exactly. */
double ex_signflip_p(const double *d, size_t nb);

#endif
