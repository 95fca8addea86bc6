/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fish_exp.h - the experiments of the fish paper run on the reduced plant:
 * turning from rest, turning after reaching 10 cm/s, alternating spin and
 * rest, and straight (serpentine) swimming with a sinusoidal wheel.
 */
#ifndef FISH_FISH_EXP_H
#define FISH_FISH_EXP_H

#include "fish/fish.h"

#define FISH_TRACE_MAX 4096
#define FISH_SWIM_UP_MAX 256 /* swim-up periods kept in the trace */

typedef enum fish_exp_kind {
	FISH_EXP_REST = 0,  /* wheel at 825 deg/s for 15 s from rest */
	FISH_EXP_SPEED,     /* swim to 10 cm/s, then wheel at 825 deg/s for 15 s */
	FISH_EXP_BURST,     /* swim to 10 cm/s, then 3 x (3.5 s spin + rest), then swim */
	FISH_EXP_SWIM,      /* wheel rate A sin(nu t) for swim_s */
} fish_exp_kind;

typedef struct fish_exp_cfg {
	fish_exp_kind kind;
	double dt_s;            /* plant step, 1e-3 */
	double spin_radps;      /* 825 deg/s */
	double turn_s;          /* 15 s */
	double swim_amp_radps;  /* A of omega(t) = A sin(nu t) */
	double swim_nu_radps;   /* nu */
	double swim_target_mps; /* 0.10 */
	double swim_max_s;      /* give up reaching the target after this */
	double burst_on_s;      /* 3.5 */
	double burst_off_s;     /* rest between bursts */
	int bursts;             /* 3 */
	double trace_dt_s;      /* sampling of the trace */
	int panel;              /* 1: the panel fidelity (fish_step_panel) */
} fish_exp_cfg;

typedef struct fish_exp_result {
	double v_start_mps;     /* mean speed when the turn starts */
	double t_swim_s;        /* time spent swimming up to speed */
	int n_up;               /* swim-up periods traced (the first FISH_SWIM_UP_MAX) */
	double v_up[FISH_SWIM_UP_MAX]; /* mean speed over each period of the swim-up [m/s] */
	double dtheta_deg;      /* heading change at the end of the turn phase */
	double dtheta_max_deg;  /* largest heading change reached */
	double t180_s;          /* time to 180 deg from the start of the turn, <0 if never */
	double disp_bl;         /* lateral displacement before 180 deg, body lengths */
	double v_mean_mps;      /* FISH_EXP_SWIM: mean speed over the last half */
	double phase_tail_deg[FISH_MAX_SEG]; /* SWIM: phase of tail vs body yaw rate */
	double body_amp_deg;    /* SWIM: body yaw oscillation amplitude */
	double tail_amp_deg;    /* SWIM: last hinge oscillation amplitude */
	double t_fail_s;        /* a run that failed (-EDOM): the plant's time at the refused
				   step, swim-up included; 0 for a run that finished */
	int n;                  /* trace samples (from the start of the turn / swim) */
	double t[FISH_TRACE_MAX], dtheta[FISH_TRACE_MAX]; /* [s], [deg] */
	double x[FISH_TRACE_MAX], y[FISH_TRACE_MAX];      /* [m] */
	double wheel[FISH_TRACE_MAX];                     /* wheel rate [deg/s] */
} fish_exp_result;

void fish_exp_cfg_default(fish_exp_cfg *c, fish_exp_kind kind);
/* Runs one experiment on robot params p.  Returns 0 or a negative errno. */
int fish_exp_run(const fish_params *p, const fish_exp_cfg *c, fish_exp_result *r);
/* Swim with omega(t) = swim_amp sin(swim_nu t) (the plant's own fidelity, or
 * the panel's when fp is not NULL) until the mean speed over one period
 * reaches swim_target_mps or swim_max_s runs out: the start of the turns
 * from 10 cm/s.  *v is the last period's mean speed, *t_used the time. */
int fish_exp_swim_up(fish_state *s, fish_panel *fp, const fish_exp_cfg *c, double *v,
		     double *t_used);
/* The same, with each period's mean speed in v_per (up to cap of them, their
 * number in *n_per; v_per may be NULL). */
int fish_exp_swim_up_trace(fish_state *s, fish_panel *fp, const fish_exp_cfg *c, double *v,
			   double *t_used, double *v_per, int cap, int *n_per);

#endif
