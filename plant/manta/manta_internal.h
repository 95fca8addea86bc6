/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_internal.h - internal interfaces between the manta plant's parts. */
#ifndef MANTA_INTERNAL_H
#define MANTA_INTERNAL_H

#include "manta/manta.h"

/* Wrench of one fin (side 0 left, 1 right) in the body frame about the CM, and
 * the generalized forces on its two cranks. */
void manta_fin_side(const manta_params *p, const manta_linkage_rot *rot, int side,
		    const manta_x *x, double psi_rad, double psi_radps, double f_b[3], double m_b[3],
		    double q_crank[2]);

/* Body hydrodynamics of Eq. (25): drag force and drag moment. */
void manta_body_drag(const manta_params *p, const double v_b[3], const double w_b[3],
		     double f_b[3], double m_b[3]);

#endif
