/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * ctrl.h - the reference controllers' shared library: setpoint schedules,
 * PID with anti-windup, crank phase references and encoder unwrapping, the
 * binding of DBC messages and signals by name, and the node runtime (the
 * realtime and lockstep cycles, alive counters, heartbeat, staleness).
 *
 * controllers/ uses can/ and libc/libm only.  Functions return 0 (or a count)
 * on success and a negative errno-style code on failure.
 */
#ifndef CTRL_H
#define CTRL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "can.h"

#define CTRL_TWO_PI 6.283185307179586
#define CTRL_DEG (3.141592653589793 / 180.0)

/* ---------------------------------------------------------------- schedule */

#define CTRL_MAX_KEYS 16

/* One key a schedule line (or a gains header line) may set. */
typedef struct ctrl_key {
	const char *name;
	const char *unit;           /* for help texts ("Hz", "deg", "") */
	double min, max;            /* accepted range of a number */
	const char *const *names;   /* enum keys: NULL-terminated names, value = index */
	int off_ok;                 /* "off" accepted, stored as NaN */
	double def;                 /* value before the first line sets it */
	const char *help;
} ctrl_key;

/* The setpoint in force from t_s on: every key's value after this line
 * (keys a line does not name keep their previous value). */
typedef struct ctrl_sched_line {
	double t_s;
	unsigned line;              /* source line */
	double v[CTRL_MAX_KEYS];
} ctrl_sched_line;

typedef struct ctrl_sched {
	const ctrl_key *keys;
	size_t n_keys;
	const ctrl_key *gkeys;      /* keys of "gains" header lines */
	size_t n_gkeys;
	double gains[CTRL_MAX_KEYS];
	unsigned gains_set;         /* bit i: gains[i] was given in the file */
	ctrl_sched_line *lines;
	size_t n, cap;
} ctrl_sched;

void ctrl_sched_init(ctrl_sched *s, const ctrl_key *keys, size_t n_keys,
		     const ctrl_key *gkeys, size_t n_gkeys);
void ctrl_sched_free(ctrl_sched *s);
/* Parse schedule text; name is used in diagnostics (file:line:col). */
int ctrl_sched_parse(ctrl_sched *s, const char *text, size_t n, const char *name, can_diag *d);
int ctrl_sched_load(ctrl_sched *s, const char *path, can_diag *d);
/* The line in force at time t (the last with t_s <= t), or NULL before the
 * first.  *hint (may be NULL) caches the position for monotonic t. */
const ctrl_sched_line *ctrl_sched_at(const ctrl_sched *s, double t, size_t *hint);
/* Parse "key=value" against keys; used for schedule lines and --gain. */
int ctrl_key_parse(const ctrl_key *keys, size_t n_keys, const char *tok, size_t *ki,
		   double *v, char *err, size_t errn);
/* Index of key name, or -1. */
int ctrl_key_index(const ctrl_key *keys, size_t n_keys, const char *name);

/* --------------------------------------------------------------------- PID */

typedef struct ctrl_pid {
	double kp, ki, kd;
	double out_min, out_max;   /* output clamp */
	double integ;              /* integral of the error */
	int saturated;             /* the last output was clamped */
} ctrl_pid;

void ctrl_pid_init(ctrl_pid *p, double kp, double ki, double kd, double out_min, double out_max);
void ctrl_pid_reset(ctrl_pid *p);
/* u = ff + kp e + ki integ + kd de, clamped to [out_min, out_max].  de is the
 * error rate the caller measured.  Anti-windup: the integral advances by
 * e dt only while that does not push a clamped output further out, and
 * ki integ itself never leaves the output range. */
double ctrl_pid_step(ctrl_pid *p, double e, double de, double ff, double dt);

/* ------------------------------------------------- crank phase and encoder */

/* Multi-turn encoder counts from a 32-bit signed field that may wrap. */
typedef struct ctrl_unwrap {
	int have;
	int32_t last;
	int64_t acc;
} ctrl_unwrap;

/* Feed one raw reading; returns the unwrapped count. */
int64_t ctrl_unwrap_step(ctrl_unwrap *u, int32_t raw);
double ctrl_counts_to_rad(int64_t counts, double cpr);
/* x wrapped into (-pi, pi]. */
double ctrl_wrap_pi(double x);
/* Crank references of one side from the common phase phi [rad]: G2 runs at
 * phi, G1 leads it by beta (theta_G2 = theta_G1 - beta, the plant's Eq. (3)). */
void ctrl_beta_refs(double phi_rad, double beta_rad, double *g1_rad, double *g2_rad);
/* The whole-turn offset [rad] that brings ref + offset within (-pi, pi] of
 * meas: used once at start-up so no crank unwinds past turns. */
double ctrl_turn_offset(double ref_rad, double meas_rad);

/* ------------------------------------------------------------ DBC binding */

#define CTRL_MAX_SIGS 32
#define CTRL_MAX_FIELDS 8

/* A message and some of its signals, found by name. */
typedef struct ctrl_msg {
	const can_msgdef *m;
	int idx[CTRL_MAX_FIELDS];  /* signal indexes of the fields asked for */
	size_t n_fields;
	int alive_idx, tick_idx;   /* -1 when the message has none */
	unsigned alive;            /* next alive counter to send (TX) */
	double phys[CTRL_MAX_SIGS];
	double last_tx_s;          /* TX: when last sent (controller time), or -inf */
	uint64_t n_rx;             /* RX: frames decoded */
	unsigned alive_same;       /* RX: frames in a row whose alive counter repeated the
				      one before (a frozen sender): not fresh */
	double rx_s;               /* RX: controller time of the last one */
} ctrl_msg;

/* Bind message msg and the signals prefix+fields[i] (e.g. "L1_" "VoltageCmd").
 * A signal named prefix+"Alive" / prefix+"Tick" is found too when present.
 * On failure err names what is missing. */
int ctrl_msg_bind(ctrl_msg *b, const can_dbc *dbc, const char *msg, const char *prefix,
		  const char *const *fields, size_t n_fields, char *err, size_t errn);
/* The value of name in the VAL_ table of field i of b (e.g. "VOLTAGE"). */
int ctrl_msg_enum(const ctrl_msg *b, size_t field, const char *name, double *v, char *err,
		  size_t errn);
/* Physical range of field i. */
void ctrl_msg_range(const ctrl_msg *b, size_t field, double *lo, double *hi);
static inline double ctrl_msg_get(const ctrl_msg *b, size_t field) { return b->phys[b->idx[field]]; }
/* The index in b->phys of signal prefix+field, or -1 (an optional signal). */
int ctrl_msg_sig(const ctrl_msg *b, const char *prefix, const char *field);
static inline void ctrl_msg_set(ctrl_msg *b, size_t field, double v) { b->phys[b->idx[field]] = v; }

/* ---------------------------------------------------------------- the node */

typedef enum ctrl_mode { CTRL_REALTIME = 0, CTRL_LOCKSTEP } ctrl_mode;

/* The heartbeat states, looked up in Ctrl_State's value table. */
typedef enum ctrl_state { CTRL_ST_INIT = 0, CTRL_ST_RUN, CTRL_ST_SAFE, CTRL_ST_N } ctrl_state;

/* Heartbeat fault bits (Ctrl_Faults). */
enum {
	CTRL_FAULT_STALE = 1u << 0,    /* plant frames older than the stale window */
	CTRL_FAULT_NO_FB = 1u << 1,    /* a needed feedback frame never arrived */
	CTRL_FAULT_TX = 1u << 2,       /* a frame could not be sent */
	CTRL_FAULT_SCHED_END = 1u << 3,/* past the schedule's last line (informational) */
	CTRL_FAULT_FB_LOST = 1u << 4,  /* a feedback frame seen before stopped coming: SAFE while
					  it is older than three of its DBC cycles (and the stale
					  window), in either mode (lockstep: simulated time) */
	CTRL_FAULT_STALL = 1u << 5,    /* a motor driven (|V| >= --stall-v) that does not turn
					  (|velocity| < --stall-radps) for --stall-ms: a locked rotor,
					  an open winding, a dead encoder; latched SAFE */
	CTRL_FAULT_OVERCURRENT = 1u << 6, /* a motor's current above --i-trip for --i-trip-ms;
					  latched SAFE */
	CTRL_FAULT_ALIVE = 1u << 8,    /* with bit 4: the message lost is one whose alive
					  counter stopped (its frames keep coming, frozen) */
	CTRL_FAULT_SERVO = 1u << 7,    /* a servo whose feedback stands still off its command
					  by more than --servo-err-deg for --servo-ms; latched SAFE */
};
/* The faults a board does not recover from by itself (until restarted). */
#define CTRL_FAULT_LATCHED (CTRL_FAULT_STALL | CTRL_FAULT_OVERCURRENT | CTRL_FAULT_SERVO)

/* One actuator's plausibility: its feedback against what the board
 * commands.  A board in RUN calls ctrl_motor_check_step each cycle for each
 * motor and ctrl_servo_check_step for each servo with a feedback frame; each
 * returns the CTRL_FAULT_* bits found (0 while plausible). */
typedef struct ctrl_checks {
	double stall_v, stall_radps, stall_s;   /* stall_v 0: off */
	double i_trip_a, i_trip_s;              /* i_trip_a 0: off */
	double servo_err_rad, servo_s;          /* servo_err_rad 0: off */
} ctrl_checks;
typedef struct ctrl_motor_check {
	double stalled_s, over_s;
} ctrl_motor_check;
typedef struct ctrl_servo_check {
	double ref_rad, still_s;
	int have;
} ctrl_servo_check;
unsigned ctrl_motor_check_step(ctrl_motor_check *m, const ctrl_checks *k, double v_cmd, double w_radps,
			       double i_a, double dt_s);
unsigned ctrl_servo_check_step(ctrl_servo_check *m, const ctrl_checks *k, double cmd_rad, double fb_rad,
			       double dt_s);

#define CTRL_MAX_MSGS 24

typedef struct ctrl_opts {
	const char *iface, *dbc_path, *sched_path, *log_path;
	ctrl_mode mode;
	double period_s;        /* realtime cycle; lockstep fallback when Sync_Period is 0 */
	double tick_s;          /* lockstep: one plant tick (0: Sync_Period / tick spacing) */
	double duration_s;      /* 0: until signalled */
	double cpr;             /* encoder counts per revolution */
	double stale_s;         /* realtime: plant frames older than this -> SAFE */
	long spin_ns;           /* lockstep: poll for the next sync without sleeping this long
				   first (0: off) */
	ctrl_checks checks;     /* the actuators' plausibility checks */
	int verbose;
} ctrl_opts;

/* What a robot's step sees each cycle. */
typedef struct ctrl_cycle {
	double t_s;             /* schedule time: realtime since start, lockstep tick x tick duration */
	double dt_s;            /* since the previous cycle (0 on the first) */
	double plant_dt_s;      /* the plant's time since the previous cycle: in lockstep
				   dt_s; in realtime by the plant's syncs, so that a plant
				   fallen behind the board's clock (a starved host) is not
				   taken for a motor that does not turn */
	uint32_t tick;          /* the plant tick the commands answer */
	ctrl_state state;
	const ctrl_sched_line *sp;  /* setpoint in force, NULL before the first line */
	double sp_t0_s;         /* when that line began */
} ctrl_cycle;

typedef struct ctrl_node ctrl_node;

/* A robot: its keys, its bindings and its control step. */
typedef struct ctrl_robot {
	const char *prog;       /* "manta-ctrl" */
	const char *what;       /* one-line description */
	const char *help;       /* robot-specific part of --help */
	const ctrl_key *keys;
	size_t n_keys;
	const ctrl_key *gkeys;
	size_t n_gkeys;
	double cpr_default;
	double i_trip_default;  /* --i-trip's default [A] (0: off, the robot's current says
				   nothing: the fish's wheel draws its stall current in a swim) */
	void *ctx;
	/* Bind the robot's frames (ctrl_node_rx / ctrl_node_tx); gains[] are the
	 * final gains (defaults < schedule header < --gain). */
	int (*bind)(void *ctx, ctrl_node *n, const double *gains, char *err, size_t errn);
	/* One cycle: compute and send the commands (ctrl_node_send). */
	void (*step)(void *ctx, ctrl_node *n, const ctrl_cycle *c);
	/* CSV log: the header line and one row per cycle (may be NULL). */
	void (*log_header)(void *ctx, FILE *f);
	void (*log_row)(void *ctx, FILE *f, const ctrl_cycle *c);
} ctrl_robot;

struct ctrl_node {
	ctrl_opts o;
	can_dbc *dbc;
	can_sock sock;
	ctrl_msg sync, hb;
	ctrl_msg *rx[CTRL_MAX_MSGS];
	size_t n_rx;
	double hb_state[CTRL_ST_N];
	unsigned faults;
	uint64_t tx_err;
	double last_plant_s;    /* controller time of the last plant frame, or -inf */
	double t_now_s;
	/* realtime: the plant's own time by its PlantSync frames (tick x its
	 * duration: Sync_Period over the ticks between syncs), or -1 */
	double plant_s;
	uint32_t sync_prev;
	uint64_t sync_spacing;
	int sync_have;
	/* a cycle's frames, sent together at its end (one system call) */
	int corked;
	size_t n_out;
	can_msg out[CTRL_MAX_MSGS + 1];
	ctrl_msg *out_msg[CTRL_MAX_MSGS + 1];
	unsigned out_mod[CTRL_MAX_MSGS + 1];
};

/* Register an RX message (decoded into b->phys as frames arrive) or a TX
 * message (b->alive and b->tick are filled by ctrl_node_send). */
int ctrl_node_rx(ctrl_node *n, ctrl_msg *b);
/* Encode b with its alive counter and tick and send it; the alive counter
 * advances on each send (mod 16, or the field's range). */
int ctrl_node_send(ctrl_node *n, ctrl_msg *b, uint32_t tick);
/* ctrl_node_send's two halves for a bus of the caller's own: the frame of b
 * with its alive counter and tick filled (encode's status; *mod the alive
 * counter's modulus), and, once it is out, the counter advanced and the
 * time of sending kept. */
int ctrl_msg_frame(ctrl_msg *b, uint32_t tick, can_msg *f, unsigned *mod);
void ctrl_msg_sent(ctrl_msg *b, unsigned mod, double t_s);
/* Is b's DBC cycle due at time t (never sent, or a cycle since last)? */
int ctrl_msg_due(const ctrl_msg *b, double t_s, double period_s);

/* The whole program: options, catalog, schedule, binding, the loop.
 * Returns the exit status (0, 1 runtime failure, 2 bad input). */
int ctrl_main(int argc, char **argv, ctrl_robot *r);

/* ------------------------------------------------------- the manta's law */

enum { MLAW_L1, MLAW_L2, MLAW_R1, MLAW_R2, MLAW_N_MOTORS };
enum { MLAW_P1, MLAW_P2, MLAW_B1, MLAW_B2, MLAW_T, MLAW_N_SERVOS };

typedef struct mlaw_gains {
	double kp_v_per_rad, ki_v_per_rads, kd_vs_per_rad, kff_vs_per_rad;
	double v_max_v;          /* output clamp (also clamped to the DBC range by the caller) */
	double depth_kp_deg_per_m, depth_ki_deg_per_ms, depth_kd_degs_per_m;
	double depth_tau_s;      /* time constant of the depth-rate filter */
	double b0_deg;           /* buoyancy servo angle at neutral fill */
	double b_lo_deg, b_hi_deg;
	double psi_ramp_s;       /* a psi_b change is spread over this long */
} mlaw_gains;

typedef struct mlaw_sp {
	double f_hz;
	double beta_rad[2];      /* left, right: G1 leads G2 */
	double psi_m_rad, psi_b_rad;
	double depth_m;          /* NaN: no depth hold */
	double tail_rad;
} mlaw_sp;

typedef struct mlaw_fb {
	int have_enc;            /* all four encoders seen */
	int64_t counts[MLAW_N_MOTORS];  /* unwrapped */
	double cpr;
	int have_depth;
	double depth_m;
} mlaw_fb;

typedef struct mlaw_out {
	int motors_on;           /* 0: coast (no feedback yet) */
	double v[MLAW_N_MOTORS];
	double servo_rad[MLAW_N_SERVOS];
	double ref_rad[MLAW_N_MOTORS], pos_rad[MLAW_N_MOTORS];
	double beta_meas_rad[2];
} mlaw_out;

typedef struct mlaw {
	mlaw_gains g;
	int anchored;
	double phi_rad;          /* common crank phase: integral of 2 pi f */
	double turn_off_rad[MLAW_N_MOTORS];
	double prev_pos_rad[MLAW_N_MOTORS];
	ctrl_pid motor[MLAW_N_MOTORS];
	ctrl_pid depth;
	double prev_depth_m, depth_rate_mps;
	int have_prev_depth;
	double psi_b_rad;        /* the bias in force (ramping toward the setpoint) */
	double psi_b_from_rad, psi_b_to_rad, psi_b_t_s;
	double t_s;
} mlaw;

void mlaw_gains_default(mlaw_gains *g);
void mlaw_init(mlaw *c, const mlaw_gains *g);
/* Forget the anchor and the integrators (after a loss of feedback). */
void mlaw_reset(mlaw *c);
void mlaw_step(mlaw *c, const mlaw_sp *sp, const mlaw_fb *fb, double dt_s, mlaw_out *out);

/* --------------------------------------------------------- the fish's law */

typedef enum flaw_mode { FLAW_SPIN = 0, FLAW_SINE, FLAW_BURST, FLAW_REST } flaw_mode;

typedef struct flaw_sp {
	flaw_mode mode;
	double omega_radps;      /* spin and burst wheel speed */
	double amp_radps, nu_radps;  /* sine: omega(t) = amp sin(nu (t - t0)) */
	double t_on_s, t_off_s;  /* burst */
	double t0_s;             /* when the strategy began */
} flaw_sp;

typedef struct flaw_gains {
	double kp_v_per_radps, ki_v_per_rad, kff_vs_per_rad, v_max_v;
} flaw_gains;

void flaw_gains_default(flaw_gains *g);
/* The wheel-speed reference of a strategy at time t [rad/s]. */
double flaw_ref(const flaw_sp *sp, double t_s);

/* ------------------------------------- the laws' schedule and gains keys
 *
 * One table per law, shared by the controller boards (manta-ctrl,
 * fish-ctrl) and by whatever else runs the law in-process (`hil simulate`,
 * the closed-loop replay of `hil explain`), so a schedule means the same to
 * all of them.  A schedule line's values are indexed by these enums. */

enum { MLAW_K_F, MLAW_K_BETA_L, MLAW_K_BETA_R, MLAW_K_PSI_M, MLAW_K_PSI_B, MLAW_K_DEPTH,
       MLAW_K_TAIL, MLAW_K_N };
enum { MLAW_G_KP, MLAW_G_KI, MLAW_G_KD, MLAW_G_KFF, MLAW_G_VMAX, MLAW_G_DKP, MLAW_G_DKI,
       MLAW_G_DKD, MLAW_G_B0, MLAW_G_PSI_RAMP, MLAW_G_N };
extern const ctrl_key mlaw_keys[MLAW_K_N];
/* The gains header keys, each default that of mlaw_gains_default. */
void mlaw_gkeys(ctrl_key g[MLAW_G_N]);
/* The law's gains from the gains keys' values g (a schedule's gains[]); the
 * voltage clamp is also held within +-v_lim (the command signal's range). */
void mlaw_gains_from(const double *g, double v_lim, mlaw_gains *out);
/* The setpoint of schedule line l (NULL: the keys' defaults). */
void mlaw_setpoint(const ctrl_sched_line *l, mlaw_sp *sp);

enum { FLAW_K_MODE, FLAW_K_OMEGA, FLAW_K_AMP, FLAW_K_NU, FLAW_K_T_ON, FLAW_K_T_OFF, FLAW_K_N };
enum { FLAW_G_KP, FLAW_G_KI, FLAW_G_KFF, FLAW_G_VMAX, FLAW_G_N };
extern const char *const flaw_mode_names[];
extern const ctrl_key flaw_keys[FLAW_K_N];
void flaw_gkeys(ctrl_key g[FLAW_G_N]);
void flaw_gains_from(const double *g, double v_lim, flaw_gains *out);
/* The strategy of schedule line l (NULL: the defaults), begun at t0_s. */
void flaw_setpoint(const ctrl_sched_line *l, double t0_s, flaw_sp *sp);

/* ------------------------------------------------------------- the boards
 *
 * Each robot's board as its law sees it: the messages bound by name in the
 * catalog, the feedback decoded from them, one cycle of the law and the
 * command frames it sends through send (the node's ctrl_node_send, or an
 * in-process bus).  manta-ctrl, fish-ctrl, `hil simulate` and the closed-loop
 * replay of `hil explain` all run these. */

typedef int (*ctrl_send_fn)(void *arg, ctrl_msg *b, uint32_t tick);

typedef struct mlaw_board {
	ctrl_msg enc[MLAW_N_MOTORS], cmd[MLAW_N_MOTORS], servo[MLAW_N_SERVOS], depth;
	ctrl_unwrap unwrap[MLAW_N_MOTORS];
	double v_voltage, v_coast, v_position;
	mlaw law;
	mlaw_fb fb;
	mlaw_sp sp;
	mlaw_out out;
	int safe;               /* set by the node: the board is in SAFE (not INIT): the
				   buoyancy servos go to the ascending end (b_lo) */
	double b_lo_rad;
} mlaw_board;

/* Bind MotorCmd_*, Encoder_*, ServoCmd_*, Depth and their modes in dbc; the
 * law from the gains keys' values g (its clamp held within the command's
 * range); cpr the encoders' counts per crank turn.  0, or <0 with err. */
int mlaw_board_bind(mlaw_board *b, const can_dbc *dbc, const double *g, double cpr, char *err,
		    size_t errn);
/* One cycle at schedule line l: the feedback received so far, the law (run
 * 0: coast and re-anchor), each servo frame when its period_s is due at
 * t_now_s, the four motor frames.  Returns whether all encoders were seen. */
int mlaw_board_step(mlaw_board *b, const ctrl_sched_line *l, int run, double dt_s, double t_now_s,
		    double period_s, uint32_t tick, ctrl_send_fn send, void *arg);

typedef struct flaw_board {
	ctrl_msg enc, cmd;
	ctrl_unwrap unwrap;
	double v_voltage, v_coast, cpr;
	flaw_gains g;
	ctrl_pid pid;
	flaw_sp sp;
	double w_ref, w_meas, v;
	double pos_rad;
	int on;
} flaw_board;

int flaw_board_bind(flaw_board *b, const can_dbc *dbc, const double *g, double cpr, char *err,
		    size_t errn);
/* One cycle at schedule line l (begun at sp_t0_s), schedule time t_s; the
 * wheel PI runs when run and the encoder has been seen.  Returns that. */
int flaw_board_step(flaw_board *b, const ctrl_sched_line *l, double sp_t0_s, double t_s, int run,
		    double dt_s, uint32_t tick, ctrl_send_fn send, void *arg);

#endif
