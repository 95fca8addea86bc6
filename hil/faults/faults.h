/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * faults.h - scripted fault injection: a scenario file (YAML) names a robot
 * config, faults on one deterministic timeline and expectations; the fault
 * engine fills the bridge's hil_faults seams and judges the expectations on
 * the run, tick by tick.
 *
 *   scenario:                       # what runs
 *     name: encoder L1 lost
 *     config: ../manta.yaml         # relative to the scenario's folder
 *     schedule: ../../controllers/schedules/manta_forward.sched
 *     mode: lockstep                # default; realtime needs a board that keeps time
 *     duration_s: 8
 *     seed: 7                       # every fault's random draws come from it
 *     miss_budget: 0.05             # realtime: the overruns a valid run may have
 *   faults:
 *     - name: enc_lost              # what expectations and events call it
 *       kind: bus.drop              # hil faults --list
 *       message: Encoder_L1         # bus faults: message, id (0x..) or all (in
 *                                   # lockstep, all but PlantSync: the clock)
 *       direction: tx               # tx: bridge -> board, rx: board -> bridge
 *       at_s: 5                     # trigger: at_s | at_tick | when | after_frames |
 *                                   # random_at_s | on_event
 *       duration_s: 2               # 0 or absent: to the end
 *       params: {probability: 1}
 *   expect:
 *     - within_s: 0.2               # after each activation of the fault
 *       after: enc_lost
 *       that: CtrlHeartbeat.Ctrl_State == SAFE
 *     - never: motor_i.L1 > 3
 *     - always: abs(motor_v.L1) <= 2  # judged only while a fault is on
 *       during: sag
 *     - always: depth < 2
 *     - eventually: t > 7
 *
 * Predicates compare numbers, output ports as the bridge sent them ("depth",
 * after sensor faults), the plant's own outputs ("true.depth", before them),
 * input ports as the plant got them ("motor_v.L1", after actuator faults),
 * decoded signals of frames on the bus ("CtrlHeartbeat.Ctrl_State", the
 * latest one received or sent; the DBC's value names: "== SAFE") and "t"
 * [s], with + - abs() and / and or not ( ).  A signal before its first
 * frame is unknown: always/never skip the tick, eventually/within wait.
 *
 * One tick of the engine, at the end of the plant's step (the bridge's
 * outputs seam, tick k): the triggers are judged and faults switch on or
 * off; the output faults change what is sent; the expectations are judged.
 * The tick's bus faults act on the frames sent at tick k and received for
 * tick k + 1's step, its actuator faults on step k + 1's inputs.  A trigger
 * that reads a port as sent sees the previous tick's.
 */
#ifndef HIL_FAULTS_H
#define HIL_FAULTS_H

#include <stdint.h>
#include <stdio.h>

#include "hil.h"

#define HF_MAX_FAULTS 32
#define HF_MAX_EXPECT 32
#define HF_MAX_NODES 48
#define HF_MAX_PARAMS 6
#define HF_MAX_SIGS 32
#define HF_QUEUE 512     /* frames a delay fault holds */

typedef enum hf_seam { HF_SEAM_BUS = 0, HF_SEAM_OUTPUTS, HF_SEAM_INPUTS, HF_SEAM_PARAMS } hf_seam;
/* What a fault is aimed at. */
typedef enum hf_target { HF_T_MESSAGE = 0, HF_T_ID, HF_T_PORT, HF_T_MOTOR, HF_T_SERVO, HF_T_PARAM,
			 HF_T_NONE, HF_T_SIDE, HF_T_HINGE } hf_target;

typedef struct hf_param_desc {
	const char *name, *unit;
	double def, lo, hi;
	const char *what;
} hf_param_desc;

typedef struct hf_kind {
	const char *name;      /* "bus.drop" */
	hf_seam seam;
	hf_target target;
	size_t n_params;
	hf_param_desc p[HF_MAX_PARAMS];
	const char *what;
} hf_kind;

/* The bits a classic CAN frame takes on the wire, SOF to the inter-frame
 * space, with its own stuff bits when stuffing (bus.bitrate). */
unsigned hf_frame_bits(const can_msg *m, int stuffing);

/* The registry: every fault kind the engine has. */
const hf_kind *hf_kinds(size_t *n);
const hf_kind *hf_kind_find(const char *name);
/* The registry as `hil faults --list` prints it. */
void hf_list(FILE *f);

/* A compiled predicate (postfix). */
typedef struct hf_node {
	int op;
	int slot;
	double v;
} hf_node;
typedef struct hf_pred {
	size_t n;
	hf_node node[HF_MAX_NODES];
	char text[240];
} hf_pred;

enum { HF_TRIG_AT = 0, HF_TRIG_WHEN, HF_TRIG_AFTER_FRAMES, HF_TRIG_EVENT };
enum { HF_EXP_WITHIN = 0, HF_EXP_ALWAYS, HF_EXP_NEVER, HF_EXP_EVENTUALLY };

typedef struct hf_fault {
	char name[48];
	const hf_kind *kind;
	int line, col;
	/* target */
	int dir;                      /* bus: 0 rx (board -> bridge), 1 tx */
	int match_all;
	uint32_t match_id;
	int match_ext;
	int port, port2;              /* output / input ports (-1: none) */
	char param[64];               /* plant faults: TERM.PARAM */
	double p_saved;               /* its value before the fault */
	double p_last;                /* the value it set last (NaN: none) */
	double p_lo, p_hi, p_neutral; /* its range in the plant's table (NaN: none given) */
	int p_applied;
	/* plant faults on the plant's own fault parameters (fault.*): up to
	 * three set together (param holds the first) */
	int n_xp;
	char xp[3][64];
	double xp_saved[3];
	double gust[3];               /* plant.current: the gusts' state [m/s] */
	uint64_t p_refused;           /* ramp steps past the parameter's range (held) */
	double p[HF_MAX_PARAMS];
	/* trigger */
	int trig;
	int64_t start_tick;           /* HF_TRIG_AT */
	hf_pred when;                 /* HF_TRIG_WHEN */
	int count_msg;                /* HF_TRIG_AFTER_FRAMES: a message's index in the DBC */
	uint32_t count_id;
	int count_ext;
	uint64_t count_n;
	int ev_kind;                  /* HF_TRIG_EVENT: a HIL_EVK_* kind */
	char ev_what[64];             /* ... and what it names ("" any) */
	uint64_t ev_seen;
	int64_t dur_ticks;            /* 0: to the end */
	int repeat;                   /* activations (default 1) */
	int64_t every_ticks;          /* HF_TRIG_AT: between the starts of repeats */
	/* run */
	uint64_t rng;
	int active, n_on;
	int acted;                    /* it changed what the tick being judged shows: outputs and
					 bus faults active now, input faults active in the step
					 that led to it */
	int64_t on_tick, off_tick;
	int armed;                    /* HF_TRIG_WHEN: waits for the predicate to be false again */
	uint64_t seen;                /* frames of count_id seen */
	double held;                  /* stuck, jam: the value at activation */
	double base;                  /* miscount: the count at activation */
	double last_u;                /* slowed, backlash: the servo's last command */
	int have_last;
	can_msg last, frozen;         /* freeze */
	int have_last_frame, have_frozen;
	int burst_left;
	double babble_acc;
	int injected;
	size_t q_head, q_len;         /* delay and duplicate: held frames */
	can_msg q[HF_QUEUE];
	int64_t q_tick[HF_QUEUE];
	unsigned char q_dir[HF_QUEUE];
	int64_t q_last;
	/* bus.bitrate: the bus time left over, the frames done this tick */
	double bus_bits;
	int64_t bus_tick;
	uint64_t bits_sent, busy_ticks;
	int64_t max_wait_ticks;
	/* accounting */
	uint64_t hit, dropped, corrupted, delayed, released, duplicated, added, queue_full;
	uint64_t reordered;           /* bus.reorder: frames that overtook a held one */
	uint64_t ticks_active;
} hf_fault;

typedef struct hf_expect {
	char name[96];
	int kind;
	int line, col;
	double within_s;
	int after;                    /* HF_EXP_WITHIN: the fault */
	int during;                   /* always/never: judged only while this fault is on (-1: all) */
	hf_pred pred;
	/* run */
	int decided, ok;
	int64_t window_end;           /* HF_EXP_WITHIN: the open window, -1 none */
	int64_t window_start;
	int n_windows, n_met;
	double worst_latency_s;
	double t_s;                   /* when it held or failed */
	double margin;                /* how far from failing (always/never: the least seen) */
	double margin_t_s;
	int64_t ticks_judged;
	char why[200];
} hf_expect;

typedef struct hf_sig {
	const can_msgdef *msg;
	int sig;
	double v;
} hf_sig;

typedef struct hf_scenario {
	char path[512], dir[512], name[128];
	char config_path[1024], schedule_path[1024];
	int mode_set;
	hil_mode mode;
	double duration_s;
	uint64_t seed;
	int seed_set;
	double miss_budget;
	int budget_set;
	int replay;                   /* judging a recording again: its frames hold the bus
					 faults' work already, so those only watch */
	int link_real;                /* bus.link_down: the caller takes the real interface
					 down and up (the socket refuses the frames); 0: the
					 fault layer loses every frame both ways itself */
	size_t n_faults, n_expect;
	hf_fault f[HF_MAX_FAULTS];
	hf_expect e[HF_MAX_EXPECT];
	void *tree;                   /* the YAML, between read and bind */
	/* resolved against the config */
	const hil_config *c;
	double dt_s;
	size_t n_out, n_in;
	double *slot;                 /* out (as sent), true out, in, t */
	size_t n_slot;
	size_t n_sigs;
	hf_sig sig[HF_MAX_SIGS];
	const char *names[2 * HF_MAX_FAULTS];
	char name_buf[2 * HF_MAX_FAULTS][64];
	/* run */
	int64_t tick;                 /* the last outputs tick */
	int64_t ev_tick[4 * HF_MAX_FAULTS];
	int ev_arg[4 * HF_MAX_FAULTS];
	size_t ev_n, ev_i;
	uint64_t ev_lost;
	int64_t act_tick[1024];       /* every activation of the run, for the manifest */
	int act_arg[1024];
	size_t n_act;
	uint64_t act_unlisted;
	double u_save[HIL_MAX_PORTS];
} hf_scenario;

typedef struct hf_diag {
	char file[512];
	int line, col;
	char field[96];
	char msg[320];
} hf_diag;
/* "file:line:col: error: field: msg" */
void hf_diag_print(const hf_diag *d, FILE *f);

/* Read a scenario (its config not yet loaded): 0, or -EINVAL / -errno with
 * d naming the file, line, column and field. */
int hf_scenario_read(const char *path, hf_scenario *s, hf_diag *d);
/* The same with PATH=VALUE settings applied to the file's tree first
 * (hil test --set): map keys by name, faults and expectations by their name
 * or index (the list's length appends one), e.g. scenario.seed=3,
 * faults.enc_lost.params.probability=0.5, expect.4.that=... */
int hf_scenario_read_set(const char *path, const char *const *sets, size_t n_sets, hf_scenario *s,
			 hf_diag *d);
/* Resolve the faults and expectations against the loaded config (ports,
 * messages, signals and their value names); every error names the scenario's
 * line and column.  0 or -EINVAL. */
int hf_scenario_bind(hf_scenario *s, const hil_config *c, hf_diag *d);
void hf_scenario_free(hf_scenario *s);

/* The seams' hooks for hil_run_opts.faults (s stays in place for the run). */
void hf_hooks(hf_scenario *s, hil_faults *h);

/* A bridge event (the sink's HIL_EVK_* kind and what it names), for the
 * on_event triggers: hil test hands them over from the run's sink. */
void hf_on_event(hf_scenario *s, int64_t tick, int kind, const char *what);

/* After the run: the expectations still open are decided (an eventually
 * never seen fails; a window the run ended in fails).  valid: whether the
 * run was a valid one (hil_realtime_valid); an invalid run passes nothing.
 * Returns the number that failed. */
int hf_finish(hf_scenario *s, const hil_stats *st, int valid, const char *invalid_why);
/* The verdict table, the faults' accounting. */
void hf_report(const hf_scenario *s, FILE *f);
/* The run's fault activations as a JSON list [{"tick": K, "t_s": T, "what": "NAME on"}, ...]
 * (the manifest's "scenario" section). */
void hf_json_activations(const hf_scenario *s, FILE *f);
/* JSON of the verdict (verdict.json in the recording). */
void hf_json(const hf_scenario *s, const hil_stats *st, int valid, FILE *f);
/* JUnit XML, one testcase per expectation (and one for the run's validity):
 * appended as one <testsuite>; hf_junit_open/close write the wrapper. */
void hf_junit_suite(const hf_scenario *s, int valid, const char *invalid_why, double wall_s,
		    FILE *f);

#endif
