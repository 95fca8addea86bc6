/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta.h - the robotic manta plant: two crank-rocker groups per pectoral fin
 * driving a latex film, a horizontal servo DOF per fin, buoyancy reservoirs, a
 * tail servo, an IMU and a pressure sensor, on a 6-DOF rigid body.
 *
 * The model follows Zhang et al., "Toward a Novel Robotic Manta With Unique
 * Pectoral Fins", IEEE T-SMC: Systems 52(3), 2022: Eqs. (1)-(4) for the fin
 * mechanism, (10)-(24) for the film strips, (25)-(29) for the body; see
 * MODEL.md for the derivation, the calibration and the convergence study.
 *
 * Frames and units: SI; world NED (z down, the paper's gravity along +z),
 * body FRD with origin at the centre of mass at nominal reservoir fill;
 * attitude a unit quaternion q_wb (body to world, scalar first).
 *
 * manta_step() is pure and bounded: no allocation, no I/O, no clock.
 */
#ifndef MANTA_H
#define MANTA_H

#include <stddef.h>
#include <stdint.h>

#include "plant.h"
#include "manta/manta_linkage.h"

#define MANTA_N_STRIPS_MAX 64
#define MANTA_DELAY_MAX 256   /* ticks of actuator transport delay */
#define MANTA_N_NOISE 14      /* acc 3, gyro 3, attitude 3, pressure, currents 4 */

/* Motors (one per crank-rocker group): G1 is the front group of a fin. */
enum { MANTA_L1, MANTA_L2, MANTA_R1, MANTA_R2, MANTA_N_MOTORS };
/* Servos: P1/P2 horizontal DOF left/right, B1/B2 reservoirs, T tail. */
enum { MANTA_P1, MANTA_P2, MANTA_B1, MANTA_B2, MANTA_T, MANTA_N_SERVOS };

typedef struct manta_motor_params {
	double r_ohm;          /* armature resistance */
	double l_h;            /* armature inductance */
	double kt_nm_per_a;    /* torque constant = back-EMF constant [N m/A = V s/rad] */
	double j_rotor_kgm2;   /* rotor inertia */
	double gear_ratio;     /* motor turns per crank turn */
	double eta;            /* gearbox efficiency [1] */
	double j_crank_kgm2;   /* crank and rods, at the crank */
	double b_nms;          /* viscous friction at the crank [N m s/rad] */
	double tau_c_nm;       /* Coulomb friction at the crank */
	double i_max_a;        /* driver current limit */
	double v_max_v;        /* supply voltage: commands are clamped to +-v_max */
	int enc_cpr;           /* encoder counts per crank revolution */
} manta_motor_params;

typedef struct manta_servo_params {
	double rate_max_radps; /* slew-rate limit */
	double tau_s;          /* position-loop time constant */
	double deadband_rad;   /* no motion while |command - position| <= deadband */
	double lo_rad, hi_rad; /* travel */
} manta_servo_params;

typedef struct manta_fin_params {
	double w_m;            /* span W between G1 and G2 (chordwise) */
	double l1_m;           /* short supporting rod f, L1 */
	double l2_m;           /* long supporting rod i at G1, L2 */
	double k_per_m;        /* l2(s) = L2 - k s^2 */
	double pivot_b_m[3];   /* right fin's horizontal-DOF pivot, on the hinge at
				  mid-chord; the left fin's is its mirror (y negated) */
	int n_strips;          /* film strips across W */
	double cn[2], cp[2], ce[2], cr[2];  /* Eqs. (22)-(23), i = 1 inner, 2 outer film */
} manta_fin_params;

typedef struct manta_body_params {
	double mass_kg;        /* at nominal reservoir fill (neutral buoyancy) */
	double j_kgm2[3];      /* diag(Jx, Jy, Jz) about the centre of mass */
	double rho_kgpm3;      /* water density */
	double g_mps2;
	double area_m2[3];     /* A of Eq. (25): cross sections normal to x, y, z */
	double cd_axis[3];     /* drag coefficient of each axis over C_B (the flat body's heave) */
	double cb;             /* C_B, body drag coefficient */
	double cm_nms[3];      /* C_M, body drag moment coefficients (per axis) */
	double rb_up_m;        /* buoyancy arm: centre of buoyancy this far above the CM */
	double res_vmax_m3;    /* capacity of each reservoir */
	double res_fill0;      /* nominal fill fraction (neutral) */
	double res_b_m[2][3];  /* reservoir centres B1 (left), B2 (right) */
	double tail_area_m2;   /* tail fin */
	double tail_x_m;       /* its lift centre, x (negative: aft) */
	double tail_cl_per_rad;
} manta_body_params;

typedef struct manta_sensor_params {
	double acc_noise_mps2, acc_bias_sd_mps2;   /* per-sample white, constant bias */
	double gyro_noise_radps, gyro_bias_sd_radps;
	double p_atm_pa, p_noise_pa;
	double p_sensor_b_m[3];                    /* pressure port position */
	double att_noise_rad;                      /* attitude estimate (AHRS) noise */
	double i_noise_a;                          /* motor current sense noise */
	int ideal;                                 /* 1: encoder readings unquantized (the
						      expected value a model compares with) */
	double ar1;                                /* noise colour: each sensor's noise is
						      AR(1) with this lag-1 correlation per
						      tick, its stationary SD the figure above */
	uint64_t seed;
} manta_sensor_params;

/* Extension terms (table: manta_extensions()); every field at its neutral value
 * leaves the paper's base model. */
typedef struct manta_ext_params {
	double added_mass[6];  /* X_udot.. N_rdot of Fossen, as positive masses [kg, kg m^2] */
	double cb_off_m[3];    /* centre of buoyancy offset beyond the base arm */
	double buoy_excess;    /* (buoyancy - nominal weight) / nominal weight [1] */
	double delay_s;        /* actuator transport delay */
	double tau_max_nm;     /* gearbox output torque saturation (1e3: off) */
	double slack_gain;     /* film slack: normal force lost at beta = 0 [1] */
	double slack_beta_rad; /* film slack: width in beta */
	double drag_scale;     /* body drag force and moment coefficients x this */
	double acc_bias[3];    /* sensor bias: accelerometer [m/s^2] */
	double gyro_bias[3];   /* sensor bias: gyro [rad/s] */
	double depth_bias_m;   /* sensor bias: depth from pressure [m] */
	/* Not an extension term (not in the table): a constant yaw moment on the
	 * body, as from a tether, that no term of the library models.  The
	 * discrepancy engine's tests use it to check "unexplained". */
	double dist_yaw_nm;
	/* Faults (not extension terms, not in the table; neutral 0), which a
	 * scenario's plant faults set while the plant runs (hil/faults):
	 * fault.fin_lost.L|R: share of that side's film area lost (torn or
	 * perforated, along its whole span) [1]; fault.locked.L1..R2: 1 holds
	 * the motor's rotor (and its crank) at rest, a locked rotor;
	 * fault.current.n_mps|e_mps|d_mps: a uniform water current in the world
	 * frame (NED) [m/s], which the fins, the body's drag and the tail see as
	 * relative flow. */
	double fin_lost[2];
	double locked[4];
	double current_w_mps[3];
} manta_ext_params;

typedef struct manta_params {
	manta_body_params body;
	manta_fin_params fin;
	manta_linkage link;       /* G1, the front group (its crank origin serves both) */
	manta_linkage link2;      /* G2, the rear group; the film's strips between
				     blend crank, coupler and crank pivot linearly */
	manta_motor_params motor;
	manta_servo_params servo[MANTA_N_SERVOS];
	manta_sensor_params sensor;
	manta_ext_params ext;
	int hydro_on;          /* 0: no fin or body hydrodynamics (for invariant tests) */
	int gravity_on;        /* 0: no gravity, buoyancy or reservoir weight */
} manta_params;

/* Commands, as a controller board sends them. */
/* How a motor's driver holds its armature: at the commanded voltage (the
 * default, 0), open (coast: no current, the rotor spins down on friction)
 * or shorted (brake: 0 V across it, the back-EMF drives the current). */
typedef enum manta_motor_mode { MANTA_MOTOR_VOLTAGE = 0, MANTA_MOTOR_COAST, MANTA_MOTOR_BRAKE } manta_motor_mode;

typedef struct manta_inputs {
	double motor_v[MANTA_N_MOTORS];        /* armature voltage [V] */
	manta_motor_mode motor_mode[MANTA_N_MOTORS];
	double servo_cmd_rad[MANTA_N_SERVOS];  /* P1/P2 fin yaw psi, B1/B2 reservoir
						  servo angle (lo..hi = empty..full), T tail */
} manta_inputs;

/* What the plant reports: sensors first, then the true state for recording. */
typedef struct manta_outputs {
	int64_t enc_counts[MANTA_N_MOTORS];
	double enc_vel_radps[MANTA_N_MOTORS];   /* crank rate from counts over one tick */
	double motor_i_a[MANTA_N_MOTORS];
	double servo_pos_rad[MANTA_N_SERVOS];
	double imu_f_b_mps2[3];                  /* specific force (gravity included) */
	double imu_w_b_radps[3];
	double pressure_pa, depth_m;             /* depth from pressure */
	double att_rad[3];                       /* attitude estimate: roll, pitch, yaw + noise */
	/* truth */
	double t_s;
	double p_w_m[3], q_wb[4], v_b_mps[3], w_b_radps[3];
	double rpy_rad[3];                       /* roll, pitch, yaw (ZYX) */
	double crank_rad[MANTA_N_MOTORS], crank_radps[MANTA_N_MOTORS];
	double crank_load_nm[MANTA_N_MOTORS];    /* fluid torque on each crank */
	double fin_f_b_n[3], fin_m_b_nm[3];      /* both fins, about the CM */
	double mass_kg;
} manta_outputs;

/* The continuous state integrated by RK4 (array view: MANTA_NX doubles). */
typedef struct manta_x {
	double p_w_m[3];
	double q_wb[4];
	double v_b_mps[3];
	double w_b_radps[3];
	double crank_rad[MANTA_N_MOTORS];
	double crank_radps[MANTA_N_MOTORS];
} manta_x;
#define MANTA_NX (sizeof(manta_x) / sizeof(double))

/* Everything a step reads and writes (no pointers: copyable, recordable). */
typedef struct manta_state {
	manta_params p;                        /* a copy: steps never see the caller's */
	manta_x x;                             /* integrated state */
	double t_s;                            /* simulated time */
	double motor_i_a[MANTA_N_MOTORS];      /* armature currents */
	double servo_rad[MANTA_N_SERVOS], servo_radps[MANTA_N_SERVOS];
	manta_inputs delay[MANTA_DELAY_MAX];   /* transport-delay line */
	unsigned delay_head;
	int delay_primed;
	int64_t enc_prev[MANTA_N_MOTORS];      /* counts at the previous tick */
	double crank_prev[MANTA_N_MOTORS];     /* crank angle at the previous tick */
	plant_rng imu_rng, baro_rng;           /* each sensor's own generator */
	double acc_bias[3], gyro_bias[3];      /* drawn at init from the seed */
	double nz[MANTA_N_NOISE];              /* each noisy sensor channel's AR(1) state */
	manta_outputs y;                       /* the outputs of the last step */
} manta_state;

/* Defaults: the prototype as documented in MODEL.md, calibrated coefficients. */
void manta_params_default(manta_params *p);

/* Start at rest, level, at depth_m, fins at crank angle 0, reservoirs nominal.
 * Returns 0, or -EINVAL for a strip count outside 1..MANTA_N_STRIPS_MAX or a
 * linkage that does not close over a whole crank turn. */
int manta_init(manta_state *s, const manta_params *p, double depth_m);

/* Advance by dt_s (one RK4 step; 1e-3 s is the design tick).  Returns 0, or
 * -EINVAL for a dt outside (0, 0.01] s or a bad parameter set. */
int manta_step(manta_state *s, const manta_inputs *u, double dt_s);

/* Starting a replay where a record starts: after changing the state (x,
 * servo angles, currents), manta_refresh recomputes the readings of y from
 * it (the encoders' previous counts too, so the first step's velocity is
 * that step's); manta_set_rpy sets the attitude from roll, pitch, yaw (ZYX). */
void manta_refresh(manta_state *s);
void manta_set_rpy(manta_state *s, const double rpy[3]);

/* Extension terms: the table and access to their parameters by name
 * "term.param" (e.g. "added_mass.X_udot_kg"); the same calls reach the
 * sensor figures as "sensor.FIELD" (acc_noise_mps2, acc_bias_sd_mps2,
 * gyro_noise_radps, gyro_bias_sd_radps, p_noise_pa, att_noise_rad, i_noise_a,
 * ar1) and the disturbance outside the library, "disturbance.yaw_Nm".
 * 0, or -ENOENT. */
const plant_ext_desc *manta_extensions(size_t *n);
int manta_ext_set(manta_params *p, const char *name, double value);
int manta_ext_get(const manta_params *p, const char *name, double *value);
void manta_ext_neutral(manta_params *p);

/* Net force and moment of both fins on the body for a given state (diagnostic
 * and convergence studies); strip count from p->fin.n_strips. */
void manta_fin_wrench(const manta_params *p, const manta_x *x, const double psi_rad[2],
		      const double psi_radps[2], double f_b_n[3], double m_b_nm[3],
		      double q_crank_nm[MANTA_N_MOTORS]);

/* Kinetic energy and world-frame momenta of the body (invariant tests). */
void manta_momenta(const manta_state *s, double p_w[3], double l_w[3], double *ke_j);

#endif
