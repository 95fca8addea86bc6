/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_exp.h - the paper's experiments in simulated time: a reference
 * controller (PID crank phase loops, Eq. (3); the horizontal DOF of Eq. (4))
 * closing the loop through the plant's own sensors, and the metrics the
 * paper reports (Figs. 10-12, 15, Sec. IV-C).
 */
#ifndef MANTA_EXP_H
#define MANTA_EXP_H

#include "manta/manta.h"

/* Reference controller: crank j tracks phi_ref = 2 pi f t + beta_j. */
typedef struct manta_ctrl {
	double kp_v_per_rad, ki_v_per_rads, kff_vs_per_rad;
	double integ[MANTA_N_MOTORS];
} manta_ctrl;

typedef struct manta_exp_cfg {
	double f_hz[2];        /* flapping frequency left, right */
	double beta_rad[2];    /* G1 leads G2 by beta: left, right (Eq. (3)) */
	double psi_m_rad;      /* horizontal swing amplitude (0: DOF fixed) */
	double psi_b_rad;      /* bias angle of Eq. (4) from t = 0 */
	int n_switch;          /* later bias changes (Figs. 12, 16), each spread over 0.5 s */
	double switch_t_s[4], switch_psi_b_rad[4];
	double metric_t0_s;    /* pitch-rate and pitch-radius metrics from this time */
	double t_end_s;
	double dt_s;
	int rec_every;         /* call rec every this many ticks (0: never) */
	void (*rec)(void *ctx, const manta_outputs *y, const manta_inputs *u);
	void *rec_ctx;
} manta_exp_cfg;

typedef struct manta_exp_result {
	double u_mean_mps;        /* horizontal speed, mean over the last three cycles */
	double u_max_mps;         /* maximum instantaneous horizontal speed */
	double yaw_rate_radps;    /* mean yaw rate over the last three cycles */
	double pitch_mean_rad;    /* mean pitch over the last three cycles, full circle */
	double pitch_rate_max_radps;      /* max |q| from metric_t0 */
	double pitch_rate_down_max_radps; /* max nose-down rate -q from metric_t0 (forward roll) */
	double pitch_radius_min_m;/* min radius of the period-averaged path from metric_t0, while
				     the period-mean nose-down rate >= half its maximum (NaN: none) */
	double pitch_turn_rad;    /* integral of the body pitch rate */
	int rolled;               /* pitched through 270 deg: a roll over the top */
	double crank_err_rms_rad; /* phase tracking of the controller */
	double i_peak_a;          /* peak motor current */
} manta_exp_result;

void manta_exp_cfg_default(manta_exp_cfg *c, double f_hz, double beta_rad);
void manta_ctrl_init(manta_ctrl *c);
void manta_ctrl_update(manta_ctrl *c, const manta_params *p, const manta_outputs *y,
		       const double phi_ref[MANTA_N_MOTORS], double w_ref_radps[2], double dt,
		       manta_inputs *u);

/* Pitch over the full circle (a dive past the vertical reads beyond -90 deg)
 * and the horizontal speed, as the paper's overhead camera sees it. */
double manta_exp_pitch_full(const manta_outputs *y);
double manta_exp_horiz_speed(const manta_outputs *y);

/* Run one experiment from rest; 0 or a negative errno. */
int manta_exp_run(const manta_params *p, const manta_exp_cfg *cfg, manta_exp_result *res);

#endif
