/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_fit.h - calibration of the film and body coefficients against the
 * paper's reported results (MODEL.md, "Calibration"); deterministic.
 */
#ifndef MANTA_FIT_H
#define MANTA_FIT_H

#include <stdio.h>

#include "manta/manta.h"

typedef struct manta_fit_report {
	double cost;
	int evals;
	double u45_mps, umax45_mps, u30_mps, u60_mps, yaw_degps;
} manta_fit_report;

/* Fit the common scale of Cn,i Cp,i^2 (Cp = 1) and the body drag C_B to the
 * mean speed 0.37 m/s and maximum 0.42 m/s at 1.0 Hz, 45 deg (the optimum in
 * beta and the trends with f are then predictions), then C_M,z to 68.9 deg/s
 * in the pivot turn.  The split of Cn between the film parts and the tangent
 * weights CE,i = 1 - CR,i are held (MODEL.md, "Identifiability").  Progress
 * lines go to out when non-NULL; max_evals is unused (tolerance stops). */
int manta_fit_run(manta_params *p, int max_evals, FILE *out, manta_fit_report *rep);

#endif
