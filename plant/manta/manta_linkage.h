/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_linkage.h - the crank-rocker group that flaps one edge of a manta fin.
 *
 * Planar four-bar in the fin's flapping plane (u spanwise outward, w up):
 * crank b of radius a turns about O2 (position g relative to the hinge O4 of
 * rod f); the coupler runs from the crank pin P to the tip A of rod f (length
 * L1) and continues, bent by a fixed bias, as the long supporting rod i.
 * So f swings about O4 and i swings about A: two-stage oscillation from one
 * motor turning one way.  Solved exactly (circle-circle intersection) with
 * exact derivatives by implicit differentiation.  Derivation in MODEL.md.
 */
#ifndef MANTA_LINKAGE_H
#define MANTA_LINKAGE_H

typedef struct manta_linkage {
	double crank_m;     /* a: crank radius [m] */
	double coupler_m;   /* c: crank pin P to tip A of rod f [m] */
	double rocker_m;    /* L1: rod f, hinge O4 to A [m] */
	double ground_u_m;  /* crank pivot O2 relative to O4, spanwise [m] */
	double ground_w_m;  /* crank pivot O2 relative to O4, up [m] */
	double bias_rad;    /* bend of rod i from the coupler line [rad] */
	double phase0_rad;  /* crank angle of the motor's zero [rad] */
	double mount_rad;   /* installation angle of the group: theta_bias,s of Eq. (1) */
	int branch;         /* +1 or -1: assembly mode of the four-bar */
} manta_linkage;

/* The solved pose of one group at one crank angle. */
typedef struct manta_linkage_pose {
	double theta_s_rad;   /* rod f from horizontal, up positive: theta_2 of Eq. (10) */
	double theta_l_rad;   /* rod i relative to rod f: theta_3 of Eq. (11) */
	double dtheta_s;      /* d theta_s / d crank [1] */
	double dtheta_l;      /* d theta_l / d crank [1] */
	double mu_rad;        /* transmission angle between coupler and rocker */
	double closure_m;     /* loop-closure residual |A - P| - c [m] */
} manta_linkage_pose;

/* Rod directions in the flapping plane (u outward, w up), for the film:
 * rod f at angle theta_s, rod i at theta_s + theta_l, and the derivatives of
 * those two angles with respect to the crank angle.  Exact, trig-free apart
 * from the crank's own sine and cosine. */
typedef struct manta_linkage_vec {
	double cs, ss;   /* cos, sin of theta_s */
	double ci, si;   /* cos, sin of theta_s + theta_l */
	double ds, di;   /* d theta_s / d phi, d (theta_s + theta_l) / d phi */
} manta_linkage_vec;

/* The fixed rotations of a group, computed once per use. */
typedef struct manta_linkage_rot {
	double cm, sm;   /* mount */
	double cbm, sbm; /* bias + mount */
} manta_linkage_rot;

void manta_linkage_prepare(const manta_linkage *lk, manta_linkage_rot *r);
int manta_linkage_eval(const manta_linkage *lk, const manta_linkage_rot *r, double phi_rad,
		       manta_linkage_vec *out);
/* The same with cos and sin of (phi + phase0) given, for callers that step
 * the crank angle by rotation. */
int manta_linkage_eval_cs(const manta_linkage *lk, const manta_linkage_rot *r, double cp, double sp,
			  manta_linkage_vec *out);

/* The rates of the two rod angles (theta_s and theta_s + theta_l) when the
 * lengths vary at a fixed crank angle: dq holds d crank_m, d coupler_m,
 * d ground_u_m and d ground_w_m (per unit of whatever they vary with: the
 * film's span s between two groups of different design); *d_s and *d_i get
 * the angles' rates in the mechanism frame (a varying mount and bias add
 * their own rates).  Implicit differentiation of |A - P|^2 = c^2 as for the
 * crank. */
int manta_linkage_eval_dq(const manta_linkage *lk, double cp, double sp, const double dq[4],
			  double *d_s, double *d_i);
/* eval_cs and eval_dq in one pass (the film's strips between two designs). */
int manta_linkage_eval_cs_dq(const manta_linkage *lk, const manta_linkage_rot *r, double cp,
			     double sp, const double dq[4], manta_linkage_vec *out, double *d_s,
			     double *d_i);

/* The default group geometry (see MODEL.md, "Linkage"): G1, the front group. */
manta_linkage manta_linkage_default(void);
/* G2, the rear group: the same rocker and crank origin; its crank, coupler,
 * crank pivot, bend of rod i and mount designed for its shorter rod i
 * (tests/plant_manta/design_g2.c). */
manta_linkage manta_linkage_default_g2(void);

/* Solve the group at motor crank angle phi_rad; returns 0, or -EDOM if the
 * linkage cannot close (never for a Grashof crank-rocker). */
int manta_linkage_solve(const manta_linkage *lk, double phi_rad, manta_linkage_pose *out);

/* Vertical height [m] of tip A (rod f, length l1) and tip B (rod i, length l2). */
double manta_linkage_tip_a(const manta_linkage_pose *p, double l1_m);
double manta_linkage_tip_b(const manta_linkage_pose *p, double l1_m, double l2_m);

/* Properties over one crank turn, sampled at n points (n >= 64). */
typedef struct manta_linkage_props {
	double up_fraction;   /* upstroke time of tip B over the period */
	double sigma_rad;     /* lag of B behind A, fundamental harmonic */
	double swing_s_rad;   /* peak-to-peak swing of rod f */
	double swing_b_m;     /* peak-to-peak height of tip B */
	double mu_min_rad, mu_max_rad;
	double mean_l_rad;    /* mean of theta_l over the turn */
	double mean_s_rad;    /* mean of theta_s over the turn */
	double closure_max_m;
} manta_linkage_props;

int manta_linkage_props_eval(const manta_linkage *lk, double l1_m, double l2_m, int n,
			     manta_linkage_props *out);

#endif
