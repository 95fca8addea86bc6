/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil.h - the bridge: a robot config (YAML) binding DBC signals to the
 * plant's ports, and the loop that runs the plant against a CAN bus.
 *
 * One tick:  CAN RX -> decode -> bind to plant inputs -> [fault seam] ->
 *            plant step -> outputs -> [fault seam] -> bind to signals ->
 *            encode -> CAN TX on each frame's cycle -> record.
 */
#ifndef HIL_H
#define HIL_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>

#include "can.h"
#include "plant.h"

/* ------------------------------------------------------------- plants */

typedef struct hil_port {
	const char *name; /* "motor_v.L1" */
	const char *unit; /* "V", "rad", "rad/s", "counts", ... */
} hil_port;

/* What the bridge needs of a plant: named ports and a pure step. */
typedef struct hil_plant_ops {
	const char *name;
	size_t n_in, n_out;
	const hil_port *in, *out;
	/* Allocate and initialise; params are (name, value) pairs applied first.
	 * variant selects a robot of the family ("A".."D"), NULL for the default. */
	int (*create)(void **plant, const char *variant, uint64_t seed, size_t n_params,
		      const char *const *names, const double *values, char *err, size_t errn);
	void (*destroy)(void *plant);
	/* The plant's extension terms (TERM.PARAM names for plant.params). */
	const plant_ext_desc *(*extensions)(size_t *n);
	/* Is (name, value) a parameter this plant takes?  0 or -EINVAL. */
	int (*check_param)(const char *name, double value);
	int (*step)(void *plant, const double *in, double dt_s);
	void (*outputs)(void *plant, double *out);
	/* The inputs that hold the plant where it starts (servos where they are,
	 * motors unpowered): what the bridge applies before any command. */
	void (*inputs0)(void *plant, double *in);
	/* The standard deviation of the measurement noise of output port k when
	 * sampled every dt_s (the sensor's declared noise, or the quantization of
	 * a reading that is quantized); 0 for a port that is the true state or
	 * not a measurement the discrepancy engine weighs. */
	double (*noise_sd)(const void *plant, size_t k, double dt_s);
	/* Start the plant where a measured output says it is: set the state
	 * behind output port k so that it reads v (before the first step).
	 * 0, or -ENOTSUP for a port no state can be set from.  NULL: none. */
	int (*set_output)(void *plant, size_t k, double v);
	/* How far ahead a replay of this plant can follow a record from a
	 * measured state, in seconds; 0 or NULL: the whole record.  A plant
	 * whose contacts a tiny change of a parameter switches (the fish's
	 * free tail hinges at their stops) gives a short horizon, and the
	 * discrepancy engine restarts its replay from the record's exact
	 * readings (set_output) that often: multiple shooting. */
	double (*horizon_s)(const void *plant);
	/* Whether a restart may set output port k, given which ports the record
	 * holds noiseless readings of (avail, one flag per output port): not a
	 * reading that alone cannot say which state should take the correction
	 * (the fish's wheel rate without the body's).  NULL: every port
	 * set_output can set. */
	int (*restart_port)(const void *plant, size_t k, const unsigned char *avail);
	/* States no output port measures but a record that starts mid-run
	 * carries (the fish's near wake), as a table of "parameters" named
	 * TERM.PARAM with their neutral (where the plant starts) and range; the
	 * discrepancy engine fits them at the start of such a record.  set_hidden
	 * sets state k before the first step.  NULL: none. */
	const plant_ext_desc *hidden_state;
	int (*set_hidden)(void *plant, size_t k, double v);
	/* Port k is the rate of another port's reading (the manta's crank rate:
	 * of its crank angle, or of its encoder's counts): the i-th such source
	 * (i = 0, 1, ...: the best first), its port returned and in *scale
	 * k's units per unit of the source per second; -1 when there is none.
	 * A record that starts mid-run is started from the slope of the
	 * source's first noiseless samples, not from k's own first reading (a
	 * count difference over one tick, an SD of up to half a count a tick:
	 * 0.67 rad/s of a 6.3 rad/s crank, whose phase then stays off).  NULL:
	 * none. */
	int (*rate_source)(const void *plant, size_t k, size_t i, double *scale);
	/* The output port that reads hidden state k itself (the manta's
	 * attitude: its start, which the readings' first samples say only
	 * roughly).  Such states are fitted on those ports' readings alone, and
	 * with each candidate term jointly: fitted on every reading on the base
	 * model, a roll's start took up an accelerometer's bias, and fitted on
	 * its own reading but held there, a centre of buoyancy's roll.  -1 or
	 * NULL: every reading, and again after each accepted term (a state no
	 * port reads: the fish's wake). */
	int (*hidden_port)(const void *plant, size_t k);
	/* The value of parameter TERM.PARAM in this plant (its default, or what
	 * create set).  0, or -ENOENT. */
	int (*get_param)(const void *plant, const char *name, double *v);
	/* Set parameter TERM.PARAM of a running plant (a scripted plant fault:
	 * a leak, a changed drag), from the next step on.  0, or -EINVAL for a
	 * name it does not take or a value outside its range. */
	int (*set_param)(void *plant, const char *name, double v);
	/* For output port k, a motor's current: the torque it makes at its
	 * joint per ampere [N m/A] (the torque constant, the gear ratio and
	 * the gearbox's efficiency), the effort of a ROS joint_states message;
	 * 0 for any other port.  NULL: no port has one. */
	double (*effort)(const void *plant, size_t k);
	/* How many times so far the plant's state has jumped (the fish's hinges
	 * arriving at their stops: the rates jump within a step).  A reading
	 * sampled next to such a jump is known only to within the tick the jump
	 * fell in, and the discrepancy engine leaves those samples out.  NULL:
	 * a plant whose state never jumps. */
	unsigned long (*events)(const void *plant);
	/* Turn the sensor noise and the sensors' random biases off before the
	 * first step, so that the outputs are the expected readings. */
	void (*noise_off)(void *plant);
	/* The ports that go to zero under the "coast" safe response. */
	const char *coast_prefix; /* "motor_v.": a motor's voltage, 0 when coasting */
	const char *mode_prefix;  /* "motor_mode.": the same motor's driver mode (0 COAST,
				     1 VOLTAGE, 2 BRAKE), or NULL */
	/* Per output port, the period its reading wraps at (an attitude from
	 * atan2 wraps at 2 pi), or 0; NULL: none wraps.  A model's reading is
	 * compared with a measured one modulo this period. */
	const double *out_wrap;
} hil_plant_ops;

const hil_plant_ops *hil_plant_find(const char *name);
int hil_port_index(const hil_port *ports, size_t n, const char *name);

/* Factor and offset from a DBC unit to a port unit ("deg" -> "rad"):
 * port = sig * scale + offset.  -EINVAL when they do not convert. */
int hil_unit_convert(const char *from, const char *to, double *scale, double *offset);

/* ------------------------------------------------------------- config */

typedef enum hil_mode { HIL_REALTIME = 0, HIL_LOCKSTEP, HIL_REPLAY } hil_mode;
typedef enum hil_stale_resp { HIL_STALE_HOLD = 0, HIL_STALE_ZERO, HIL_STALE_COAST, HIL_STALE_BRAKE } hil_stale_resp;
typedef enum hil_overrun { HIL_OVERRUN_SKIP = 0, HIL_OVERRUN_CATCHUP } hil_overrun;

#define HIL_MAX_BIND 16
#define HIL_MAX_PORTS 64   /* a plant's inputs, and its outputs */
#define HIL_MAX_MSGS 32
#define HIL_MAX_PARAMS 64

/* One signal <-> port pair, resolved against the catalog and the plant. */
typedef struct hil_bind {
	int sig;              /* index in the message */
	int port;             /* index in the plant's ports */
	double scale, offset; /* port = sig * scale + offset */
} hil_bind;

/* A command frame from the controller: its signals drive plant inputs. */
typedef struct hil_rx_msg {
	const can_msgdef *msg;
	int alive_sig, tick_sig;   /* -1 when absent */
	size_t n;
	hil_bind b[HIL_MAX_BIND];
} hil_rx_msg;

/* A frame to the controller, built from plant outputs on its cycle. */
typedef struct hil_tx_msg {
	const can_msgdef *msg;
	int alive_sig;
	size_t n, n_const;
	hil_bind b[HIL_MAX_BIND];
	int const_sig[HIL_MAX_BIND];
	double const_val[HIL_MAX_BIND];
	int period_ticks, phase_ticks;
} hil_tx_msg;

/* The bridge's own figures, as output ports a feedback frame may carry
 * (PlantStatus.Plant_Rejects: `signals: {Plant_Rejects: bridge.rejects}`):
 * counts since the run began.  In the bridge's output vector they follow
 * the plant's outputs: port ops->n_out + k. */
enum { HIL_BP_REJECTS = 0, HIL_BP_STALE, HIL_BP_OVERRUNS, HIL_BP_SKIPPED, HIL_BP_RX,
       HIL_BP_LOCKSTEP_TIMEOUTS, HIL_BP_PLANT_ERRORS, HIL_BP_N };
extern const hil_port hil_bridge_ports[HIL_BP_N];
/* An output port's name: the plant's, or one of the bridge's own figures. */
const char *hil_out_port_name(const hil_plant_ops *ops, int port);

/* The physical values of feedback frame t from the plant's outputs y: its
 * constants, its bound ports (port = sig * scale + offset inverted) and its
 * alive counter (*alive, advanced).  vals holds t->msg's signals; the config
 * gives every signal a source, so all of them are set. */
void hil_tx_values(const hil_tx_msg *t, const double *y, uint8_t *alive, double *vals);

typedef struct hil_config {
	char path[256];
	uint64_t config_hash;        /* FNV-1a of the config file, for the manifest */
	char robot[32], plant[32], variant[16]; /* fish: "B" or "B/panel" (plant.fidelity) */
	char dbc_path[512], iface[32];
	hil_mode mode;
	double rate_hz;
	hil_overrun overrun;
	int cpu;                     /* -1: no affinity */
	uint64_t seed;
	double duration_s;
	double stale_window_s;       /* a command frame missing this long is stale */
	int stale_alive_frames;      /* ... or its alive counter frozen this many frames */
	hil_stale_resp stale_resp;
	double lockstep_timeout_s;   /* lockstep: wait this long for tick N's commands */
	double lockstep_spin_us;     /* lockstep: poll without sleeping this long first (0: off) */
	double wake_spin_us;         /* realtime: sleep to this long before each tick, then spin (0: off) */
	double miss_budget;          /* realtime: the share of ticks that may miss their
					deadline before the run is not a valid real-time run */
	double state_rate_hz;        /* state CSV rate */
	size_t n_params;
	char param_name[HIL_MAX_PARAMS][64];
	double param_value[HIL_MAX_PARAMS];
	/* resolved */
	const hil_plant_ops *ops;
	can_dbc *dbc;
	size_t n_rx, n_tx;
	hil_rx_msg rx[HIL_MAX_MSGS];
	hil_tx_msg tx[HIL_MAX_MSGS];
	const can_msgdef *sync_msg;  /* PlantSync: tick, period, alive */
	int sync_tick_sig, sync_period_sig, sync_alive_sig;
	int sync_period_ticks;
} hil_config;

typedef struct hil_cdiag {
	char file[256];
	int line, col;
	char msg[320];
} hil_cdiag;

/* Load and check a robot config: every field, every binding against the
 * catalog and the plant's ports (units included).  On failure d names the
 * file, line, column and field. */
int hil_config_load(const char *path, hil_config *c, hil_cdiag *d);
void hil_config_free(hil_config *c);

/* The bridge's stale rules, one place for the loop and for a replay of its
 * records.  A command message is stale when no frame of it was applied for
 * more than hil_stale_window ticks (the config's window, or three of its
 * own DBC cycles when that is longer: a 100 ms heartbeat is not late after
 * 50 ms), or when its alive counter has repeated stale_alive_frames times
 * running (the sixth equal counter of alive_frames 5).  While it is stale,
 * hil_stale_inputs sets the ports it drives as the configured response
 * says: hold leaves them, zero zeroes them all, coast zeroes the motors'
 * voltages (ports named by the plant's coast prefix). */
int64_t hil_stale_window(const hil_config *c, const hil_rx_msg *r);
void hil_stale_inputs(const hil_config *c, const hil_rx_msg *r, double *u);
/* When a stale message is fresh again: a motor's mode port that no command
 * binds (the stale response opened or shorted it) is back to VOLTAGE; what
 * the message binds its next frame sets. */
void hil_fresh_inputs(const hil_config *c, const hil_rx_msg *r, double *u);
const char *hil_mode_name(hil_mode m);

/* ------------------------------------------------------------ the bridge */

/* Why a received frame was not applied. */
typedef enum hil_reject {
	HIL_REJ_UNKNOWN_ID = 0,
	HIL_REJ_WRONG_DLC,
	HIL_REJ_OUT_OF_RANGE,
	HIL_REJ_NAN,
	HIL_REJ_NOT_COMMAND, /* a frame of the catalog the bridge does not take */
	HIL_REJ_ERROR_FRAME,
	HIL_REJ_N
} hil_reject;
const char *hil_reject_name(hil_reject r);

#define HIL_PEND_MAX 4096    /* frames received during one tick (a stall of ~1 s at 4k/s) */
#define HIL_LAT_BUCKETS 1000 /* 1 us buckets up to 1 ms, then an overflow bucket */

typedef struct hil_histo {
	uint64_t n, over;            /* samples; samples past the last bucket */
	int64_t max_ns, sum_ns;
	uint32_t b[HIL_LAT_BUCKETS];
} hil_histo;

void hil_histo_add(hil_histo *h, int64_t ns);
int64_t hil_histo_pct(const hil_histo *h, double p); /* [ns], p in [0, 1] */

#define HIL_MAX_IDS 64

/* Frames counted per CAN id and direction (rates per id for monitoring). */
typedef struct hil_id_count {
	uint32_t id;
	uint8_t ext, tx;     /* 29-bit id; 1: sent by the bridge, 0: received */
	uint64_t frames;
} hil_id_count;

typedef struct hil_stats {
	uint64_t ticks, overruns, skipped_ticks;
	uint64_t rx_frames, rx_applied, tx_frames;
	uint64_t rx_overflow;        /* received but dropped: the tick's pending list was full */
	uint64_t rx_after_end;       /* received after the last tick (lockstep: the answer to the
					last PlantSync): recorded as after_end, not applied */
	uint64_t rejects[HIL_REJ_N];
	uint64_t stale_events, lockstep_timeouts;
	uint64_t rx_fault_dropped;   /* received frames an rx fault hook dropped (applied.csv:
					fault_dropped; a replay drops them again) */
	uint64_t rx_fault_added;     /* received frames the fault layer handed in (delayed,
					duplicated): applied or rejected as any other */
	uint64_t tx_fault_dropped;   /* frames a tx fault hook kept off the bus */
	uint64_t tx_fault_added;     /* frames the fault layer sent (delayed, duplicated,
					babbled, injected) */
	uint64_t fault_events;       /* fault activations recorded */
	uint64_t tx_clamped;         /* feedback signals sent at their range's limit (the
					plant's output was past it; first per message: an event) */
	uint64_t tx_encode_errors;   /* feedback frames not sent: an output was NaN */
	uint64_t tx_errors;          /* frames the socket refused (link down, bad length): not
					sent, not in can.log */
	int tx_error_code;           /* the first refusal's errno */
	uint64_t tx_unsent;          /* frames still in the socket's backlog 200 ms after the
					last tick (in can.log, never on the bus); those the
					backlog dropped when full are sock.tx_dropped */
	can_sock_stats sock;         /* the socket's own counters at the end of the run */
	uint64_t plant_errors;       /* ticks whose plant step failed (the plant held its state) */
	int64_t plant_error_tick;    /* the first of them, -1 if none */
	int plant_error_code;        /* its errno value (EDOM: the model left its valid range) */
	hil_histo wake;              /* wake-up latency */
	hil_histo compute;           /* a tick's work: (realtime) receive, step, send */
	hil_histo response;          /* controller RX->TX: our sync sent -> its command in */
	uint32_t n_ids;              /* per_id[0..n_ids) in use; ids past HIL_MAX_IDS in ids_over */
	uint64_t ids_over;
	hil_id_count per_id[HIL_MAX_IDS];
} hil_stats;

/* Seams where faults bite (hil/faults fills them; the loop learns no fault
 * kind).  Every member may be NULL.  All run on the loop thread, in tick
 * order: rx_extra and rx_frame as the tick's received frames are applied,
 * inputs and params before the step, outputs after it (before the outputs
 * are sent and recorded), tx_frame on each frame sent, tx_extra after the
 * tick's own frames, next_event at the end of the tick. */
typedef struct hil_faults {
	void *ctx;
	int (*rx_frame)(void *ctx, int64_t tick, can_msg *f);          /* 0 drop, 1 pass */
	int (*tx_frame)(void *ctx, int64_t tick, can_msg *f);          /* 0 drop, 1 pass */
	void (*inputs)(void *ctx, int64_t tick, double *u, size_t n);
	void (*outputs)(void *ctx, int64_t tick, double *y, size_t n);
	void (*params)(void *ctx, int64_t tick, void *plant);
	/* Frames the fault layer hands in at this tick, up to max: received
	 * ones (delayed or duplicated) applied before the tick's own, each
	 * recorded; sent ones (delayed, duplicated, a babbling or injected id)
	 * sent after the tick's own.  The count. */
	size_t (*rx_extra)(void *ctx, int64_t tick, can_msg *out, size_t max);
	size_t (*tx_extra)(void *ctx, int64_t tick, can_msg *out, size_t max);
	/* The next fault activation to record (events.csv "fault", the sink's
	 * HIL_EVK_FAULT): 1 with *arg an index into names, 0 when none is left
	 * this tick. */
	int (*next_event)(void *ctx, int64_t *tick, int *arg);
	const char *const *names;   /* "NAME on" / "NAME off" ...: what an event says */
	size_t n_names;
} hil_faults;

/* Where the loop hands its state over without waiting (the DDS publisher's
 * rings): every call is a copy, made on the loop thread.  NULL members: off. */
typedef struct hil_sink {
	void *ctx;
	void (*state)(void *ctx, int64_t tick, double t_s, const double *y, size_t n);
	void (*stats)(void *ctx, const hil_stats *st);        /* every 100 ticks */
	void (*event)(void *ctx, int64_t tick, int kind, const char *what); /* HIL_EVK_* */
} hil_sink;

/* The kinds of the sink's events (hil_dds publishes them as Event_.kind). */
enum { HIL_EVK_INFO = 0, HIL_EVK_STALE, HIL_EVK_FRESH, HIL_EVK_LOCKSTEP_TIMEOUT, HIL_EVK_REJECT,
       HIL_EVK_OVERRUN, HIL_EVK_FAULT, HIL_EVK_WATCHDOG, HIL_EVK_PLANT_ERROR, HIL_EVK_TX_CLAMP };

typedef struct hil_run_opts {
	const char *out_dir;     /* recording directory (created) */
	const char *iface;       /* overrides the config's */
	const char *replay_dir;  /* HIL_REPLAY: a recording to take inputs from */
	double duration_s;       /* overrides the config's when > 0 */
	int mode_set;
	hil_mode mode;
	int progress;            /* print a live line on stderr (not from the loop thread) */
	int bus_fd;              /* > 0: a datagram socket carrying CAN frames instead of
				    the interface (benchmarks on hosts without CAN) */
	const hil_faults *faults; /* the seams' hooks, or NULL */
	int quiet;
	hil_sink sink;           /* e.g. hil_dds (hil/dds) */
} hil_run_opts;

/* s as a JSON string, quoted and escaped (NULL: ""). */
void hil_json_str(FILE *f, const char *s);

/* Ticks of a loop at loop_hz between rows at rate_hz (loop_hz / rate_hz),
 * and whether that is a whole number >= 1: a rate that is not would be
 * written at another rate than the one asked for.  1 when whole. */
int hil_whole_ticks(double loop_hz, double rate_hz, double *ticks);

/* Was a finished run a valid real-time run?  In realtime mode, one whose
 * ticks missed their deadline (overruns) more often than loop.miss_budget
 * (default 5 %) is not: the plant fell behind the clock the board runs on,
 * and what the board saw is not what a real robot would have shown it.
 * Other modes have no deadline (1).  0 with why saying so. */
int hil_realtime_valid(const hil_config *c, const hil_stats *st, char *why, size_t n);

/* Run the bridge to the end of the duration.  Returns 0, or <0 with a
 * message on stderr. */
int hil_run(hil_config *c, const hil_run_opts *o, hil_stats *st);

#endif
