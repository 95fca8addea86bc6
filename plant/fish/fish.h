/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fish.h - the momentum-wheel fish robots A-D (reduced-order plant).
 *
 * A NACA 0030 hydrofoil body (36.5 cm, 14 cm wide) with an internal momentum
 * wheel driven by a DC motor, and 0, 1 or 2 unsprung passive tail segments
 * with hinge stops.  Planar motion in the horizontal plane of the NED world
 * frame: x north, y east, heading theta about +z (down), so positive theta is
 * a turn to starboard; body frame x forward, y starboard, origin at the rotor
 * centre.  Tail hinge angles beta are positive to starboard of the segment
 * ahead.  SI units throughout.
 *
 * Dynamics are a planar multibody (body, segments, rotor) written in momentum
 * form: the world linear momentum and the angular momentum about the world
 * origin are state variables whose rates are only the fluid forces, so with
 * the fluid off they are conserved bit for bit.  Added mass enters the kinetic
 * energy (Kirchhoff), drag and the trailing-edge shedding term enter as
 * generalised forces.  See MODEL.md.
 */
#ifndef FISH_FISH_H
#define FISH_FISH_H

#include "plant.h"
#include "fish/panel.h"

#include <stddef.h>

#define FISH_MAX_SEG 2   /* passive tail segments */
#define FISH_NQ 6        /* generalised coordinates: x, y, theta, beta1, beta2, psi */

typedef enum fish_robot { FISH_A = 0, FISH_B, FISH_C, FISH_D, FISH_N_ROBOTS } fish_robot;

/* One passive tail segment: a vertical plate hinged at its root. */
typedef struct fish_seg {
	double len_m;        /* root hinge to tip */
	double mass_kg;
	double xc_m;         /* centre of mass aft of the root hinge */
	double j_root_kgm2;  /* yaw inertia about the root hinge */
	double h_root_m;     /* submerged depth at the root */
	double h_tip_m;      /* submerged depth at the tip (linear in between) */
	double beta_max_rad; /* hinge stop, symmetric (+-) */
} fish_seg;

/* Extension terms: each one's neutral value turns it off (see fish_extensions()). */
typedef struct fish_ext {
	double tail_free;        /* passive_tail.free: 1 hinges free, 0 locked (rigid foil) */
	double wake_tau_s;       /* wake_memory.tau_s: time constant of the near wake (0: off) */
	double wake_entrain;     /* wake_memory.entrain: share of the TE velocity the near wake takes up */
	double added_mass_scale; /* added_mass.scale: 0 = no added mass */
	double rotor_err_frac;   /* rotor_speed_error.frac: actual = commanded * (1 + frac) */
	double gyro_bias_body_radps;
	double gyro_bias_tail_radps;
	double gyro_noise_radps; /* gyro_noise.sd_radps: white noise of each gyro sample */
	/* Not extension terms (not in the table), reached by the same calls: */
	double i_noise_a;        /* sensor.i_noise_a: motor current sense noise */
	double noise_ar1;        /* sensor.ar1: each sensor's noise AR(1), this lag-1
				    correlation per step, the stationary SD as declared */
	double dist_yaw_nm;      /* disturbance.yaw_Nm: a constant yaw moment on the body */
	double dist_hinge_k;     /* disturbance.hinge_k_Nm_per_rad: a torsional spring at
				    each tail hinge; the unsprung-hinge model has none, and
				    no term models it (the discrepancy engine's decoy) */
	/* Faults (not in the table; neutral 0), which a scenario's plant faults
	 * set while the plant runs (hil/faults), as "fault.NAME": */
	double hinge_stuck[2];   /* fault.hinge_stuck.tail1|tail2: 1 the hinge seized
				    at its angle (its rate 0) */
	double hinge_broken[2];  /* fault.hinge_broken.tail1|tail2: 1 the hinge's stop
				    broken: it swings to FISH_BROKEN_STOP_RAD */
	double wheel_locked;     /* fault.wheel_locked: 1 the wheel held against the
				    body (a locked rotor) */
	double bearing_visc_nms; /* fault.bearing.viscous_nms: extra viscous friction
				    of a damaged wheel bearing [N m s/rad] */
	double bearing_coul_nm;  /* fault.bearing.coulomb_nm: its dry friction [N m] */
	double current_mps[3];   /* fault.current.n_mps|e_mps|d_mps: a uniform water current
				    (world frame; the fish is planar: the vertical one does
				    nothing); the reduced fidelity's fluid terms see the flow
				    relative to each link (the panel fidelity refuses it) */
} fish_ext;

/* Where a hinge whose stop broke comes to rest against the body (80 deg). */
#define FISH_BROKEN_STOP_RAD 1.396

typedef struct fish_params {
	fish_robot robot;
	const char *name;       /* "A".."D" */
	double mass_total_kg;   /* Table I */
	double length_total_m;  /* Table I */
	/* main body */
	double body_len_m;      /* nose to body trailing edge / hinge */
	double body_width_m;
	double x_nose_m;        /* nose ahead of the rotor centre */
	double body_mass_kg;    /* without rotor and tail */
	double body_xc_m;       /* body centre of mass ahead of the rotor centre */
	double body_j_kgm2;     /* body yaw inertia about the rotor centre (rotor excluded) */
	double body_h_m;        /* effective submerged depth of the body */
	/* rotor and motor */
	double rotor_mass_kg;
	double rotor_j_kgm2;    /* 14.661 kg cm^2 */
	double rotor_max_radps; /* 825 deg/s at full duty */
	double motor_ke_vs;     /* back-emf constant at the wheel [V s/rad] (= kt [N m/A]) */
	double motor_r_ohm;
	double motor_vbat_v;
	double rotor_fric_nms;  /* viscous bearing friction [N m s/rad] */
	double speed_kp;        /* speed-mode proportional gain [1/(rad/s)] on duty */
	/* tail */
	int n_seg;
	fish_seg seg[FISH_MAX_SEG];
	double tail_rot_max_rad; /* degree of rotation of the tail assembly (27, 50, 80 deg) */
	double hinge_damp_nms;   /* hinge friction */
	double restitution;      /* hinge stop restitution in [0, 1] */
	/* fluid */
	int fluid_on;            /* 0: vacuum (no added mass, drag or shedding) */
	double rho_kgm3;
	double cd_normal_body;   /* body lateral drag coefficient */
	double cd_normal_tail;   /* tail plate normal drag coefficient */
	double cd_axial;         /* body axial drag on the frontal area */
	double cf_skin;          /* tangential skin friction on the wetted sides */
	double am_axial_frac;    /* body axial added mass as a fraction of the lateral */
	double shed_gain;        /* trailing-edge shedding force coefficient */
	double shed_speed_gain;  /* weight of the tangential TE speed in the shedding rate */
	double thrust_gain;      /* Lighthill reactive thrust coefficient at the TE */
	/* the fluid that the body's yaw entrains around it (0: off): the body's
	 * lateral drag is taken relative to it (MODEL.md, "Fluid spin") */
	double spin_tau_s;       /* its time constant */
	double spin_entrain;     /* the share of the body's yaw rate it takes up */
	/* panel fidelity (fish_step_panel): the 2-D loads per unit depth times
	 * panel_span_m replace the shedding, wake memory and reactive thrust */
	double panel_span_m;
	int panel_n;             /* panels on the outline */
	int panel_wake_max;      /* free vortices kept (older ones merged) */
	double panel_dt_s;       /* panel time step, a multiple of the plant's; loads held between */
	fish_ext ext;
} fish_params;

/* Wheel drive: duty in [-1, 1] of the battery voltage, or a wheel speed command. */
/* FISH_DRIVE_COAST: the motor's circuit open, no current: the wheel spins
 * down on its bearing friction (a brake is duty 0: the armature shorted). */
typedef enum fish_drive { FISH_DRIVE_DUTY = 0, FISH_DRIVE_SPEED, FISH_DRIVE_COAST } fish_drive;

typedef struct fish_inputs {
	fish_drive mode;
	double duty;            /* FISH_DRIVE_DUTY */
	double wheel_cmd_radps; /* FISH_DRIVE_SPEED: wheel rate relative to the body */
} fish_inputs;

typedef struct fish_outputs {
	double wheel_angle_rad;  /* encoder: wheel angle relative to the body */
	double wheel_rate_radps; /* encoder rate */
	double gyro_body_radps;  /* yaw rate of the body (+ bias, noise) */
	double gyro_tail_radps[FISH_MAX_SEG]; /* absolute yaw rate of each segment */
	/* truth */
	double x_m, y_m, theta_rad;
	double u_mps, v_mps, r_radps; /* body-frame velocity of the rotor centre, yaw rate */
	double beta_rad[FISH_MAX_SEG], beta_rate_radps[FISH_MAX_SEG];
	double wake_force_n;     /* shedding force at the trailing edge */
	double wake_v_mps;       /* near-wake lateral velocity (wake memory) */
	double spin_f_radps;     /* yaw rate of the fluid entrained around the body */
	double motor_torque_nm;  /* on the wheel, after bearing friction */
	double motor_current_a;  /* armature current */
	double duty;
} fish_outputs;

typedef struct fish_state {
	fish_params p;
	double t_s;
	double q[FISH_NQ];       /* x, y, theta, beta1, beta2, psi (wheel rel. to body) */
	double mom[FISH_NQ];     /* Px, Py, L about world origin, p_beta1, p_beta2, p_psi */
	double wake_v;           /* near-wake lateral fluid velocity at the TE [m/s] */
	double spin_f;           /* yaw rate of the fluid entrained around the body [rad/s] */
	double shed_n;           /* last shedding force [N] */
	double duty;             /* last applied duty */
	double tau_m_nm;         /* last motor torque */
	unsigned long contacts;  /* hinge stop events so far (a hinge resting on its
				    stop makes one every step) */
	unsigned long impacts;   /* of them, arrivals: the hinge was off its stop the
				    step before; the rates jump there */
	unsigned char at_stop[FISH_MAX_SEG]; /* the stop acted on the hinge last step */
	plant_rng rng;           /* sensor noise */
	double nz[4];            /* AR(1) state of each noisy reading: gyros, current */
} fish_state;

/* Parameters of robot A..D with the calibrated extension values. */
void fish_params_default(fish_params *p, fish_robot r);
/* Robot by letter "A".."D" (case-insensitive); -1 if unknown. */
int fish_robot_from_name(const char *s);

/* At rest at the origin, heading 0, wheel at rest.  seed drives the gyro noise. */
int fish_init(fish_state *s, const fish_params *p, uint64_t seed);
/* Set a forward speed (body x) with the fluid at rest, momentum consistent
 * (the hinges and the wheel at rest relative to the body). */
/* The parameters changed while the plant runs (a fault): a coordinate that
 * becomes locked keeps the other momenta, one that is freed starts at the
 * rate 0. */
int fish_set_params_live(fish_state *s, const fish_params *p);
void fish_set_velocity(fish_state *s, double u_mps, double v_mps, double r_radps);
/* Set the generalised velocities (order of q; a locked DOF stays at rest):
 * the momenta follow from the mass matrix at the current q. */
void fish_set_qdot(fish_state *s, const double qd[FISH_NQ]);

/* The panel fidelity: the circulatory loads of the 2-D unsteady panel method
 * (panel.h) on the planform, moving with the plant, replace the reduced
 * model's trailing-edge shedding, wake memory and reactive thrust.  The
 * circulatory loads are the panel solution minus the same outline's solution
 * without circulation (sources only): that part is the acceleration reaction,
 * which the strip added mass in the kinetic energy already carries
 * implicitly (an explicit one would be unstable at these mass ratios).  The
 * outline's tail bends at the robot's hinges (robots B-D).  The caller owns
 * the struct (about 2.5 MB); no allocation. */
typedef struct fish_panel {
	panel_sim full;      /* bound circulation, Kutta condition, shed wake */
	panel_sim nc;        /* the same outline, sources only */
	double dt, span_m;   /* the plant's step */
	int every, count;    /* a panel step every `every` plant steps */
	int tail;            /* free hinges the outline follows (0, 1, 2) */
	double q_circ[FISH_NQ]; /* the last circulatory generalised forces */
} fish_panel;

int fish_panel_init(fish_panel *fp, const fish_params *p, double dt);
/* Advance the panel wake by one panel step at the state's kinematics and
 * give the circulatory generalised forces (order of q). */
int fish_panel_loads(fish_panel *fp, const fish_state *s, double q[FISH_NQ]);
/* fish_step with the panel fidelity; dt must be the one fp was made for. */
int fish_step_panel(fish_state *s, fish_panel *fp, const fish_inputs *in, double dt);

/* The bounds of a valid state: a step that would leave them (or go
 * non-finite) returns -EDOM and leaves the state as it was. */
#define FISH_V_MAX_MPS 10.0    /* x, y rates */
#define FISH_W_MAX_RADPS 500.0 /* heading, hinge and wheel rates */

/* Advance by dt [s] (internally RK4, one stage set; no allocation, no I/O). */
int fish_step(fish_state *s, const fish_inputs *in, double dt);
void fish_outputs_get(fish_state *s, fish_outputs *o);

/* Generalised velocities qdot (same order as q). */
void fish_qdot(const fish_state *s, double qd[FISH_NQ]);
/* Mechanical kinetic energy (bodies, rotor, added mass) [J]. */
double fish_energy(const fish_state *s);
/* Angular momentum about the world origin [kg m^2/s] (a state variable). */
double fish_ang_mom(const fish_state *s);

/* Extension terms. */
const plant_ext_desc *fish_extensions(size_t *n);
/* 0, -ENOENT (no such term/parameter) or -ERANGE (outside the table's lo..hi). */
int fish_ext_set(fish_params *p, const char *ext, const char *param, double v);
int fish_ext_get(const fish_params *p, const char *ext, const char *param, double *v);
/* All extensions at their neutral values (the base model). */
void fish_ext_neutral(fish_params *p);

#endif
