/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * panel.h - 2-D unsteady panel method (Hess-Smith source panels with one
 * constant vortex strength, as in Section V of the fish paper).
 *
 * Each step: no-penetration at the N control points plus the unsteady Kutta
 * condition of Eq. (4) (equal pressures on the two trailing-edge panels,
 * |q1|^2 - |qN|^2 = -2 dGamma_b/dt in the counter-clockwise convention used
 * here) fix the N sources and the vortex strength; the change of bound
 * circulation is shed as a point vortex behind the trailing edge (Kelvin);
 * pressures come from the unsteady Bernoulli equation (1); the moment from
 * Eq. (5).  The free wake is convected with the local velocity and kept
 * bounded by merging its two oldest vortices, which conserves circulation.
 *
 * Frames: a "stream frame" in which the fluid at infinity moves at u_inf
 * along +x; the foil's own frame has its origin at the pivot, the leading edge
 * towards -x, the trailing edge towards +x.  Angles and circulation are
 * counter-clockwise positive.  Lengths in chords if you nondimensionalise.
 */
#ifndef FISH_PANEL_H
#define FISH_PANEL_H

#define PANEL_MAX_N 160
#define PANEL_MAX_WAKE 2048

/* Foil outline: nodes from the trailing edge along the lower surface to the
 * leading edge and back along the upper surface (clockwise), n panels, node n
 * equal to node 0.  Nodes aft of hinge_x belong to the tail. */
typedef struct panel_geom {
	int n;
	double x[PANEL_MAX_N + 1], y[PANEL_MAX_N + 1];
	double chord;
	double hinge_x;  /* tail hinge (in the foil frame); > TE if no tail */
	int has_tail;
	double hinge2_x; /* a second hinge aft of the first (panel_geom_hinge2), or > TE */
	int has_tail2;
	int sharp_te;    /* 1 for foils (Kutta), 0 for smooth bodies */
} panel_geom;

/* Symmetric NACA 4-digit section (t_c = 0.12 for 0012), cosine spacing,
 * closed trailing edge; the pivot at x_pivot (fraction of chord from the LE)
 * becomes the origin.  hinge_frac in (0,1) adds a tail hinge, else <= 0. */
int panel_geom_naca(panel_geom *g, double t_c, double chord, int n, double x_pivot,
		    double hinge_frac);
/* A second tail hinge at hinge_frac of the chord, aft of the first and at
 * least 8 % of the chord from it and from the trailing edge. */
int panel_geom_hinge2(panel_geom *g, double x_pivot, double hinge_frac);
/* Ellipse of semi-axes a (x) and b (y) centred at the origin. */
int panel_geom_ellipse(panel_geom *g, double a, double b, int n);

/* Added-mass matrix of a body in still fluid (no circulation), rows and
 * columns surge, heave, yaw about the origin (per unit span).
 * panel_added_mass() and panel_steady() use a static scratch solver: not
 * re-entrant, not for the real-time thread. */
int panel_added_mass(const panel_geom *g, double rho, double m[3][3]);

/* Steady Hess-Smith solution at angle of attack alpha: lift coefficient,
 * moment coefficient about the origin (nose-up positive). */
int panel_steady(const panel_geom *g, double alpha_rad, double *cl, double *cm);

/* Prescribed pose of the foil in the stream frame, and its rates. */
typedef struct panel_kin {
	double x0, y0, th;     /* origin position and rotation (ccw) */
	double u0, v0, om;     /* velocity of the origin and rotation rate */
	double beta, beta_dot; /* tail angle relative to the body (ccw) */
	double beta2, beta2_dot; /* second segment relative to the first (ccw) */
} panel_kin;

typedef struct panel_cfg {
	double u_inf;      /* free stream along +x */
	double rho;
	double dt;
	int wake_max;      /* vortices kept; beyond, the two oldest merge */
	double shed_frac;  /* new vortex at this fraction of the TE relative path in dt */
	double core_frac;  /* vortex core radius / chord (desingularisation) */
	double far_frac;   /* beyond this distance / chord the body acts on the wake as a point vortex */
	int merge_near;    /* 0: merge the two oldest vortices; 1: merge the two consecutive ones
			      closest together for their distance from the body (a body that
			      turns in place or moves slowly keeps its old wake near it) */
} panel_cfg;

void panel_cfg_default(panel_cfg *c);

/* Loads of the last step (stream frame). */
typedef struct panel_loads {
	double t;
	double fx, fy;       /* force on the foil per unit span */
	double mz;           /* moment of all panels about the origin, Eq. (5) */
	double mz_body;      /* panels of the main body only */
	double cl, cd, cm;   /* fy, fx, mz over (1/2 rho U^2 c) and (... c^2) */
	double gamma_b;      /* bound circulation */
	double gamma_wake;   /* sum over the free wake */
	double gamma_shed;   /* vortex shed this step */
} panel_loads;

typedef struct panel_sim panel_sim;
struct panel_sim {
	panel_geom g;
	panel_cfg c;
	int n, step, rigid, factored;
	double per;                                        /* perimeter */
	double X[PANEL_MAX_N + 1], Y[PANEL_MAX_N + 1];     /* nodes, stream frame */
	double VX[PANEL_MAX_N + 1], VY[PANEL_MAX_N + 1];   /* node velocities */
	double xm[PANEL_MAX_N], ym[PANEL_MAX_N], len[PANEL_MAX_N];
	double tx[PANEL_MAX_N], ty[PANEL_MAX_N];
	double vmx[PANEL_MAX_N], vmy[PANEL_MAX_N];         /* control-point velocity */
	double an[PANEL_MAX_N][PANEL_MAX_N];               /* source normal influence, LU */
	double at[PANEL_MAX_N][PANEL_MAX_N];               /* source tangential influence */
	int piv[PANEL_MAX_N];
	double bn[PANEL_MAX_N], bt[PANEL_MAX_N];           /* unit vortex sheet */
	/* influence entries of the undeflected foil: between two panels that move
	 * as one rigid piece (body-body, tail-tail) they never change */
	double an0[PANEL_MAX_N][PANEL_MAX_N], at0[PANEL_MAX_N][PANEL_MAX_N];
	double vn0[PANEL_MAX_N][PANEL_MAX_N], vt0[PANEL_MAX_N][PANEL_MAX_N];
	int group[PANEL_MAX_N];                            /* 0 body, 1 tail, 2 second segment, 3 bending */
	int cached;
	double sig[PANEL_MAX_N], gam, gamma_b;
	double phi[PANEL_MAX_N], phi_prev[PANEL_MAX_N], cp[PANEL_MAX_N];
	int tail_panel[PANEL_MAX_N];                       /* aft of the hinge */
	int tail2_panel[PANEL_MAX_N];                      /* aft of the second hinge */
	int nw;
	double wx[PANEL_MAX_WAKE], wy[PANEL_MAX_WAKE], wg[PANEL_MAX_WAKE];
	double wu[PANEL_MAX_WAKE], wv[PANEL_MAX_WAKE];
	double bb[4];                                      /* body bounding box */
	unsigned long merges;
	panel_loads last;
	/* NULL, or a sim of the same outline that each step is stepped first at
	 * the same kinematics: its influence matrices are used instead of
	 * building this sim's own (the sources-only twin of the fish's panel
	 * fidelity) */
	panel_sim *share;
};

/* The caller owns the (large) struct; init and step never allocate. */
int panel_sim_init(panel_sim *s, const panel_geom *g, const panel_cfg *c);
/* Solve at time step*dt with the given kinematics, compute the loads, shed
 * the new vortex and convect the wake to the next time. */
int panel_sim_step(panel_sim *s, const panel_kin *k, panel_loads *out);
/* Bound plus wake circulation: zero to round-off (Kelvin). */
double panel_total_circulation(const panel_sim *s);

/* Prescribed motions of `hil panel`. */
typedef enum panel_motion_kind {
	PANEL_HEAVE = 0,   /* y = h0 sin(w t) */
	PANEL_PITCH,       /* alpha = alpha_m + a0 sin(w t) about the pivot */
	PANEL_IMPULSIVE,   /* started at t = 0 at alpha_m */
	PANEL_BODYTAIL,    /* Fig. 10: body a0 sin(w t), tail at sin(w t - lag) */
} panel_motion_kind;

typedef struct panel_motion {
	panel_motion_kind kind;
	double omega;      /* [rad/s] */
	double h0;         /* heave amplitude */
	double a0;         /* pitch (body) amplitude [rad] */
	double alpha_m;    /* mean angle of attack [rad] */
	double tail_amp;   /* tail amplitude relative to the body [rad] */
	double tail_lag;   /* tail phase lag [rad] */
} panel_motion;

void panel_motion_kin(const panel_motion *m, double t, panel_kin *k);

/* The body-and-tail oscillation of Figs. 10-14: NACA 0030 of unit chord,
 * rotating about 0.3 c with 15 deg at w = 2 pi in a stream of 0.5 c/s, the
 * last quarter a tail at tail_amp relative to the body, lagging by lag.
 * Over the last two of three periods: AP_m = int M+ dt / int |M_h| dt,
 * M+ = M_h where Omega_b M_h >= 0 (Eqs. 6-7, impulses as magnitudes).
 * tail_amp = 0 gives the rigid foil. */
typedef struct panel_apm_result {
	double apm;
	double m_peak;      /* largest |M_h| (rho = 1, c = 1) */
	double shed_assist; /* fraction of time with sign(Omega_b gamma_shed) = -1 (assisting) */
} panel_apm_result;
int panel_bodytail_apm(panel_sim *scratch, double tail_amp_rad, double lag_rad, int n_panels,
		       int steps_per_period, panel_apm_result *r);
/* The same with the wake's vortex core and the placement of the new vortex
 * (panel_cfg.core_frac, .shed_frac) given, and the point the body turns
 * about, which is also the moment's reference (fraction of the chord from
 * the leading edge); NAN keeps the defaults (0.05, 0.3, 0.3). */
int panel_bodytail_apm_ex(panel_sim *scratch, double tail_amp_rad, double lag_rad, int n_panels,
			  int steps_per_period, double core_frac, double shed_frac, double pivot,
			  panel_apm_result *r);

/* How the paper's "phase lag between the angular velocity of the tail and
 * the main body" is read.  The paper's text admits four readings: the lag is
 * of the tail's rate relative to the body (the hinge rate) or of its absolute
 * rate (what the tail gyro of Fig. 7 measures), and the tail lags the body
 * or leads it.  A_t is relative to the body in all four. */
typedef enum panel_lag_reading {
	PANEL_LAG_REL = 0, /* hinge angle lags the body angle by the lag (the default) */
	PANEL_LEAD_REL,    /* hinge angle leads the body angle */
	PANEL_LAG_ABS,     /* absolute tail rate lags the body rate */
	PANEL_LEAD_ABS,    /* absolute tail rate leads the body rate */
	PANEL_LAG_READINGS
} panel_lag_reading;
extern const char *const panel_lag_reading_name[PANEL_LAG_READINGS];
/* The lag of the hinge angle behind the body angle (what panel_motion's
 * tail_lag takes) for a body amplitude a0, a tail amplitude tail_amp relative
 * to the body and a lag read as r.  For the absolute readings the absolute
 * tail angle a0 e^{i w t} + beta has phase -/+lag, and |beta| = tail_amp;
 * needs tail_amp > a0 (so that one such beta exists for every lag). */
double panel_rel_lag(panel_lag_reading r, double a0, double tail_amp, double lag);

/* Theodorsen lift coefficient, complex amplitude (re, im) per unit heave
 * amplitude h0/b (heave) or pitch amplitude (pitch about a, in semichords
 * from mid-chord), for reduced frequency k = w b / U; heave positive up. */
void panel_theodorsen_cl(double k, double a, int pitch, double *re, double *im);
/* Theodorsen function C(k) = F + iG. */
void panel_theodorsen_c(double k, double *f, double *g);
/* R.T. Jones' approximation of the Wagner function, s in semichords. */
double panel_wagner_jones(double s);

#endif
