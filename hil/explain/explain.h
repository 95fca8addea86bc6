/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain.h - the discrepancy engine: what a robot config's plant gets wrong
 * on measured data, which of the plant's own extension terms explains it,
 * the term fitted, and the gain measured on data the fit never saw.
 *
 * 1. Replay.  The recorded commands drive the plant open loop (the commands
 *    in force at each tick, hil_replay_inputs; where commands are missing,
 *    a reference controller closes the loop, opts.ctrl) from the measured initial
 *    state (the ports the plant can start from, hil_plant_ops.set_output,
 *    where the record's first sample differs from the plant's own start by
 *    more than 5 noise SDs; states no port measures, hil_plant_ops.
 *    hidden_state, fitted on the base model when the record starts
 *    mid-run); the plant's sensor noise and
 *    random sensor biases are off, so each output is the expected reading.
 *    Residual = measured - replayed at the measured stamps, weighed by the
 *    port's declared measurement noise (hil_plant_ops.noise_sd): a model
 *    that is right leaves residuals of unit RMS on every channel.
 * 2. Diagnosis.  Per channel: RMS (physical and in noise units), mean, the
 *    worst window, the lag-1 autocorrelation (whiteness), the dominant
 *    frequency of the residual and its share, and the residual-input
 *    cross-correlation with its lag.
 * 3. Candidates.  Every term of the plant's table (plant_ext_desc, never a
 *    list written here; terms that only add noise are left out) gets a score
 *    statistic against the residual: for smooth parameters the Gauss-Newton
 *    (Rao score) reduction of the weighted sum of squares from finite-
 *    difference sensitivities at the neutral value, its parameters chosen
 *    forward; for non-smooth ones (a delay, a saturation) the best reduction
 *    on a geometric grid.
 * 4. Fit and decide.  The leading candidates are fitted with GSL's
 *    trust-region Levenberg-Marquardt (gsl_multifit_nlinear) from the grid's
 *    best point, and compared by blocked cross-validation: the record is cut
 *    into blocks in time, each fold fits on every other block and predicts
 *    the rest.  A term is accepted only when its held-out gain over the
 *    current model is significant under the block sign-flip permutation null
 *    (the base and extended labels exchanged per held-out block, every one
 *    of the 2^B assignments enumerated), p < alpha.  A significant term is
 *    refused when it takes some channel past its noise limit (it trades
 *    one channel for another) or a fitted value past its plausible range.
 *    The best significant term is added and the search repeats, so several
 *    effects are found one after another; an accepted term is scored again
 *    on the parameters it left at their defaults and, where one now
 *    matters, fitted again jointly.  Where the residual is far above the
 *    noise the scores also scan each smooth parameter's range coarsely.
 * 5. Verdict.  "effect" when terms were accepted and every channel's
 *    residual is back at its noise; "unexplained" when a channel's residual
 *    RMS stays above its noise by more than its limit (1 + max(0.15, 5 SE),
 *    SE the standard error of an RMS ratio for that many samples of noise
 *    with the residual's own lag-1 correlation); whatever was accepted is
 *    still listed; "none" when the base model already fits.
 *
 * Simulations run on opts.threads threads; the plant instances are separate.
 */
#ifndef HIL_EXPLAIN_H
#define HIL_EXPLAIN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "hil.h"
#include "hil_data.h"

#define HIL_EXPLAIN_MAX_PARAMS 8
#define HIL_EXPLAIN_MAX_EFFECTS 4
#define HIL_EXPLAIN_MAX_CANDS 40
#define HIL_EXPLAIN_MAX_INIT 48
#define HIL_EXPLAIN_MAX_CH 128

/* A reference controller that closes the loop where the record holds no
 * command (hil_replay_inputs_mask: an input port the config binds to a
 * command frame with no channel in the record, before its first sample, or
 * in a gap of it).  hil/ does not know the laws; the caller supplies one
 * (tools/ runs the robot's reference law over decoded frames).  Each
 * simulation creates its own instance; tick runs on the replay's threads. */
typedef struct hil_explain_ctrl {
	void *(*create)(void *arg);         /* NULL on failure */
	/* Tick `tick` (absolute: t = tick / rate_hz, the record's own time):
	 * y the plant's outputs there; the controller writes the commands it
	 * sends into u (the inputs from this tick on, its own copy) */
	void (*tick)(void *inst, int64_t tick, const double *y, double *u);
	void (*destroy)(void *inst);
	void *arg;
	char name[256];                     /* what it is, for the report */
} hil_explain_ctrl;

typedef struct hil_explain_opts {
	double duration_s;     /* > 0: analyse this long from the start */
	double analysis_hz;    /* measured samples thinned to at most this rate (100) */
	int n_blocks;          /* cross-validation blocks (16, even, 4..20) */
	double alpha;          /* significance of a held-out gain (0.01) */
	double min_gain;       /* and at least this share of held-out error (0.005) */
	double unexplained;    /* > 0: a channel whose RMS / noise stays above this after
				  the fit is unexplained; 0 (default): a limit per channel,
				  1 + max(0.15, 5 x the standard error of its RMS ratio) */
	double settled;        /* after a round, every channel within this x its noise:
				  stop searching for further effects (1.2) */
	double min_score;      /* a candidate scoring below this is not fitted (40) */
	int top_k;             /* candidates fitted per round (3) */
	int no_pairs;          /* 1: never search again with pairs of candidates fitted
				  jointly (hil/explain/README.md, step 8: pairs) */
	int max_effects;       /* rounds (3) */
	int threads;           /* simulation threads (2) */
	int order_seed;        /* != 0: visit the table in an order shuffled by it */
	int initial_state;     /* 1 (default): start the plant from the measured state
				  where the record does not start where the plant does */
	double restart_s;      /* multiple shooting: every this many seconds the replay
				  is set again to the record's exact readings (those
				  without noise: a hinge angle, a wheel rate); < 0
				  (default): the plant's horizon (hil_plant_ops
				  horizon_s), 0: never */
	const hil_explain_ctrl *ctrl;  /* closes the loop where commands are missing
				  (NULL: open loop; a port never recorded keeps
				  its resting value, a gap holds the last) */
	int bridge_stale;      /* the record is the bridge's own (its syncs are in it): a
				  command the bridge found stale drives its ports as the
				  config's stale response did (hil_replay_in_opts) */
	double screen_s;       /* > 0 (5, default): a record longer than twice this is
				  screened first: the whole analysis runs on its first
				  screen_s seconds, and what it accepts is confirmed on
				  the whole record (a fit from the screen's values, the
				  held-out test on every block) before any term is scored
				  there; a record the confirmed terms leave off its noise
				  is then searched whole, as without screening.  0: off */
	FILE *progress;        /* one line per stage, or NULL */
} hil_explain_opts;

void hil_explain_opts_default(hil_explain_opts *o);

typedef struct hil_explain_param {
	char name[96];         /* TERM.PARAM */
	char unit[24];
	double value, sd;      /* fitted, and its standard error */
} hil_explain_param;

/* A candidate term as scored, fitted and tested in one round. */
typedef struct hil_explain_cand {
	char term[64];
	int round;
	double score;          /* weighted sum-of-squares reduction predicted */
	int fitted;
	size_t n_params;
	hil_explain_param p[HIL_EXPLAIN_MAX_PARAMS];
	double sse_base, sse_ext;  /* held-out, noise units */
	double gain;           /* 1 - sse_ext / sse_base, held out */
	double p_value;
	int accepted;
	int revisit;           /* an accepted term fitted again, jointly with parameters it had
				  left at their defaults: accepted, it updates that effect */
	int pair;              /* two of the round's candidates fitted jointly (term "A+B"):
				  accepted, both join the model as effects */
	/* A significant candidate judged channel by channel, on all the data:
	 * each channel's RMS in noise units (r->ch's order) under the current
	 * model and at the candidate's fit.  It trades when it takes a channel
	 * past its noise limit by more than the limit's own margin (worse_ch:
	 * the one it worsens most; better_ch: the one it helps most); it is
	 * implausible when a fitted value lies past its term's plausible range
	 * (plant_ext_param.plaus_lo/hi: implausible_k).  Either is refused:
	 * not accepted, whatever its gain.  edge_k: a value at the edge of its
	 * plausible range (or of the range searched), shown, not refused. */
	size_t n_ch;           /* 0: not judged (not significant) */
	double ch_before[HIL_EXPLAIN_MAX_CH], ch_after[HIL_EXPLAIN_MAX_CH];
	int refused;           /* HIL_EXPLAIN_REFUSED_* */
	int worse_ch, better_ch, implausible_k, edge_k;
} hil_explain_cand;

enum { HIL_EXPLAIN_REFUSED_NO = 0, HIL_EXPLAIN_REFUSED_TRADES = 1, HIL_EXPLAIN_REFUSED_IMPLAUSIBLE = 2 };
const char *hil_explain_refused_name(int refused);

typedef struct hil_explain_effect {
	char term[64];
	char doc[160];
	size_t n_params;
	hil_explain_param p[HIL_EXPLAIN_MAX_PARAMS];
	double rms_before, rms_after;   /* held-out residual RMS, noise units */
	double gain_pct;                /* held-out error removed [%] */
	double p_value;
	size_t n_ch;                    /* each channel before and after it (as its candidate's) */
	double ch_before[HIL_EXPLAIN_MAX_CH], ch_after[HIL_EXPLAIN_MAX_CH];
	int edge_k;                     /* a value at the edge of its range (-1: none) */
	int refit_round;                /* > 0: fitted again there with more of its parameters */
	char joint[64];                 /* fitted jointly with this term as a pair ("": alone);
					  the held-out figures and channels are the pair's */
	double refit_gain_pct;          /* the held-out error that removed [%] */
} hil_explain_effect;

/* One weighed channel: diagnosis of the base and of the final model. */
typedef struct hil_explain_chan {
	char port[64], unit[24], source[128];
	double sigma;            /* declared noise, port units (in closed loop at least
				  the loop's floor: sigma x loop_floor) */
	double loop_floor;       /* closed loop: a right model's residual RMS / sensor
				  noise, the loop answering the noise (0: open loop) */
	size_t n;                /* samples weighed */
	double rms_base, rms_final;      /* port units */
	double ratio_base, ratio_final;  /* RMS / sigma */
	double limit;            /* above it the residual is more than noise */
	double mean_base;
	double worst_t0, worst_t1, worst_ratio;  /* the block of largest residual */
	double lag1;             /* base residual lag-1 autocorrelation */
	double f_dom_hz, f_share;  /* dominant frequency of the base residual, share */
	char xc_input[64];       /* input most correlated with the base residual */
	double xc, xc_lag_s;     /* its correlation and lag (input leads by lag) */
	size_t off;              /* first sample in the series below */
} hil_explain_chan;

typedef enum hil_explain_verdict {
	HIL_EXPLAIN_NONE = 0,
	HIL_EXPLAIN_EFFECT,
	HIL_EXPLAIN_UNEXPLAINED,
} hil_explain_verdict;

const char *hil_explain_verdict_name(hil_explain_verdict v);

typedef struct hil_explain_result {
	hil_explain_verdict verdict;
	char reason[256];
	double t0_s, dt_s, span_s;
	size_t n_ticks, n_obs, n_inputs_found;
	size_t n_ch;
	hil_explain_chan *ch;
	/* the series of every weighed sample (channel by channel, ch[i].off):
	 * stamp, measured, base model and final model, port units */
	double *t_s, *meas, *base, *final;
	size_t n_eff;
	hil_explain_effect eff[HIL_EXPLAIN_MAX_EFFECTS];
	size_t n_cand;
	hil_explain_cand cand[HIL_EXPLAIN_MAX_CANDS];
	double rms_base, rms_final;     /* all weighed channels, noise units */
	double horizon_s;               /* the restarts asked for (the plant's or --restart) */
	double restart_s;               /* the replay restarted every this long (0: never:
					   no noiseless reading to restart from) */
	size_t n_restart;               /* from these noiseless readings */
	char restart_port[16][64];
	double restart_step[16];        /* each one's quantum in port units (0: exact); a
					   quantized reading bounds the model to its cell */
	size_t n_impacts;               /* the base model's state jumped this often (the fish's
					   hinges arriving at their stops) */
	size_t n_left_out;              /* samples within impact_window_s of such a jump,
					   left out of every comparison (not in n_obs) */
	double impact_window_s;
	size_t n_init;                  /* the measured initial state applied */
	char init_port[HIL_EXPLAIN_MAX_INIT][64];
	double init_v[HIL_EXPLAIN_MAX_INIT];
	int closed_loop;                /* the controller filled missing commands */
	size_t n_ports_filled;          /* input ports it commanded somewhere */
	size_t n_missing;               /* the ticks x ports it commanded */
	char ctrl_name[256];
	size_t n_sims;
	double seconds;
	/* screening (opts.screen_s): the window, what it accepted and what the
	 * whole record confirmed of it; its simulations (each screen_s long)
	 * are not in n_sims */
	double screen_s;                /* 0: the record was analysed whole */
	size_t n_screened, n_confirmed;
	char screened[HIL_EXPLAIN_MAX_EFFECTS][64];
	size_t screen_sims;
	double screen_seconds;
	/* the search again with pairs (opts.no_pairs clear), where the first
	 * one, term by term, left a channel past its limit: its outcome, the
	 * first search's verdict and reason, and the simulations of the one
	 * not kept (in n_sims too) */
	int pair_search;                /* HIL_EXPLAIN_PAIRS_* */
	char first_reason[256];
	size_t pair_sims;
} hil_explain_result;

enum { HIL_EXPLAIN_PAIRS_NO = 0, HIL_EXPLAIN_PAIRS_KEPT_FIRST = 1, HIL_EXPLAIN_PAIRS_TAKEN = 2 };

/* Analyse d against c's plant.  0, or <0 with err naming why. */
int hil_explain_run(const hil_config *c, const hil_data *d, const hil_explain_opts *o,
		    hil_explain_result *r, char *err, size_t errn);
void hil_explain_free(hil_explain_result *r);

/* How visible parameters (name, value) are in d: the largest over the weighed
 * channels of RMS(extended - base expected reading) / noise, both replayed
 * open loop on d's commands; chan gets that channel.  The residual
 * signal-to-noise ratio an effect of this size leaves.  0 or <0 with err. */
int hil_explain_visibility(const hil_config *c, const hil_data *d, const hil_explain_opts *o, size_t n,
			   const char *const *names, const double *values, double *snr, char *chan,
			   size_t chann, char *err, size_t errn);

#endif
