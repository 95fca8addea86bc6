/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_body.h - internal: mass properties and the rigid-body equations. */
#ifndef MANTA_BODY_H
#define MANTA_BODY_H

#include "manta/manta.h"

typedef struct manta_mass {
	double m_kg;
	double r_g_m[3];   /* centre of gravity in the body frame */
	double i_o[9];     /* inertia about the body origin, row-major */
} manta_mass;

void manta_mass_props(const manta_params *p, const double fill[2], manta_mass *mp);

/* Accelerations from the total external force f and moment mo about the origin. */
void manta_body_accel(const manta_params *p, const manta_mass *mp, const double v[3],
		      const double w[3], const double f[3], const double mo[3],
		      double vdot[3], double wdot[3]);

#endif
