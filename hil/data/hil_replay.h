/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_replay.h - open-loop replay of measured data: the recorded commands
 * drive the config's plant tick by tick, and each measured output is
 * compared with the plant's at its own time stamps.
 *
 * Commands come from the channels named by the plant's input ports (form b)
 * or from the command frames the config binds to them (form a, "MSG.SIG",
 * through the binding's scale and offset); each is held from its stamp to
 * the next (as the bridge holds a received command), and before its first
 * sample the plant's resting inputs apply.  Measured outputs are the
 * channels named by output ports, or the feedback frames bound to them.
 *
 * The plant starts in its initial state at the record's first command stamp
 * (this listing of residuals does not set the state; the discrepancy engine,
 * hil/explain/, starts from the measured state through set_output).
 */
#ifndef HIL_REPLAY_H
#define HIL_REPLAY_H

#include "hil.h"
#include "hil_data.h"

/* The longest replay: 10^8 ticks (27.8 h at 1 kHz), and at most 4 GiB of
 * one table of values a tick; a longer record is refused with its span. */
#define HIL_REPLAY_MAX_TICKS 100000000LL
#define HIL_REPLAY_MAX_BYTES (4LL << 30)

typedef struct hil_replay_opts {
	int seed_set;
	uint64_t seed;        /* the plant's seed (default: the config's) */
	double duration_s;    /* > 0: replay this long from the start */
} hil_replay_opts;

/* Residuals of one output port: measured - replayed at the measured stamps. */
typedef struct hil_replay_chan {
	char port[64], unit[24];
	char source[128];     /* the channel it was measured in */
	size_t n;
	double *t_s, *resid;
	double rms, max_abs, mean;
} hil_replay_chan;

typedef struct hil_replay_result {
	double t0_s, dt_s;
	int64_t ticks;
	size_t n_inputs_found;  /* input ports with a command source */
	size_t n_ch;
	hil_replay_chan *ch;
} hil_replay_result;

/* Replay d through c's plant.  0, or <0 with err naming why. */
int hil_replay_open_loop(const hil_config *c, const hil_data *d, const hil_replay_opts *o,
			 hil_replay_result *r, char *err, size_t errn);
void hil_replay_free(hil_replay_result *r);

/* The channel of d that carries port (an input port when input, else an
 * output): its own name, or a frame signal the config binds to it, with the
 * binding's port = v * scale + offset.  The channel index, or -1. */
int hil_replay_source(const hil_config *c, const hil_data *d, const char *port, int input,
		      double *scale, double *offset);

/* The commands in force at each tick, as the open-loop replay applies them:
 * *u gets n_ticks x n_in values (malloc'd; row k drives the step from tick k
 * to k+1), *t0_s the record's first command stamp; duration_s > 0 limits the
 * span.  0, or <0 with err naming why. */
int hil_replay_inputs(const hil_config *c, const hil_data *d, double duration_s, double *t0_s,
		      size_t *n_ticks, double **u, size_t *n_found, char *err, size_t errn);

/* A bench log's stamps on the replay's tick grid, for a log without the
 * bridge's syncs (hil_replay_sync_ticks, below, needs no grid).  A bridge on
 * a real bus wakes on its grid, applies the commands that arrived, steps the
 * plant and sends the new tick's frames, each stamped by the host's clock;
 * hil simulate --form a stamps both on the ticks.  When the frames the
 * config's bridge sends are off the grid, its phase is taken from them (the
 * end of the largest gap between their phases within a tick) and each sent
 * frame and each command is put at the grid's tick after its stamp; two
 * samples of a channel on one tick leave the later.  Other channels (the
 * tracking camera) are left.  A log whose latencies spread over most of a
 * tick has no grid to find: left as it is, si->ambiguous set.  0 or
 * -ENOMEM. */
typedef struct hil_snap_info {
	int snapped, ambiguous;
	size_t n_frames;      /* sent-frame samples looked at */
	double phase_s;       /* the grid's phase within a tick */
	double spread_s;      /* the latencies' spread within a tick */
	size_t n_merged;      /* samples that met another of their channel on a tick */
} hil_snap_info;
int hil_replay_snap_stamps(const hil_config *c, hil_data *d, hil_snap_info *si);

/* A log's frames on the ticks the bridge's PlantSync frames give.  The
 * bridge sends, at the end of each step, the frames of the new tick that its
 * schedule holds (message i when tick % period == phase) and then, on every
 * sync period, the sync carrying that tick; a command is applied at the next
 * step, so it belongs to the tick of the last frame sent before it.  In log
 * order, then, each sent frame is put at the first tick of its schedule after
 * both the last sync and its message's previous frame, each command at the
 * tick of the last frame sent before it, all at t0 + tick / rate_hz with t0
 * the earliest (stamp - tick / rate_hz) of a sync.  Lost frames do not carry
 * over a sync; frames the schedule has no room for before the next sync are
 * dropped and counted.  It needs the stamps only for t0: a late wake-up,
 * skipped ticks or a host that stamps frames long after they were sent leave
 * it exact.  Returns 0 (si->applied 0 when the log has fewer than two
 * syncs), -ENOMEM. */
typedef struct hil_sync_info {
	int applied;
	size_t n_sync;        /* sync frames */
	size_t n_sent;        /* sent frames placed (syncs included) */
	size_t n_cmd;         /* command frames placed */
	size_t n_dropped;     /* sent frames the schedule had no tick for */
	size_t n_merged;      /* samples that met another of their channel on a tick */
	double max_shift_s;   /* the largest |stamp - its tick's time| */
	size_t n_cmd_exact;   /* commands on the tick applied.csv gives */
	size_t n_cmd_moved;   /* ... where the stamps would have put them elsewhere */
	size_t n_not_applied; /* frames applied.csv says the bridge did not apply */
} hil_sync_info;
int hil_replay_sync_ticks(const hil_config *c, hil_data *d, hil_sync_info *si);

/* The bridge's own record says, in applied.csv, at which tick it applied
 * each frame it received ("can_log_line,tick,applied|rejected|after_end|
 * fault_dropped").  Where it is there, the commands need no placing: each is
 * put at the tick the bridge applied it, and a frame the bridge did not
 * apply (rejected, after the last tick, dropped by a scripted fault) is left
 * out, as the plant never had it.  A loaded host that starved the bridge and
 * moved frames by hundreds of milliseconds leaves the replay exact. */
typedef struct hil_applied {
	size_t n, cap;
	unsigned *line;        /* can.log line, increasing */
	int64_t *tick;         /* non-decreasing */
	unsigned char *used;   /* 1 applied, 0 not (rejected, after_end, fault_dropped) */
} hil_applied;
void hil_applied_free(hil_applied *a);
/* Read path; 0, -ENOENT (no such file: the record is not the bridge's),
 * -EBADMSG with dg naming file:line and what is wrong, -ENOMEM. */
int hil_applied_read(const char *path, hil_applied *a, hil_data_diag *dg);
/* hil_replay_sync_ticks with the bridge's own applied ticks (ap may be NULL):
 * si->n_cmd_exact commands took their tick from it, si->n_cmd_moved of them
 * where the stamps alone would have put them elsewhere, si->n_not_applied
 * left out. */
int hil_replay_sync_ticks_applied(const hil_config *c, hil_data *d, const hil_applied *ap,
				  hil_sync_info *si);

typedef struct hil_replay_in_opts {
	double duration_s;    /* > 0: limit the span */
	double gap_s;         /* a command older than this is missing (0: 5 x its
				 channel's median interval) */
	int mask;             /* set by hil_replay_inputs_mask */
	int bridge_stale;     /* the record is the bridge's own (its syncs are in it): a
				 command message the bridge found stale drives its
				 ports as the config's stale response did
				 (hil_stale_window, hil_stale_inputs) */
} hil_replay_in_opts;

/* hil_replay_inputs with options (the span, the bridge's stale response). */
int hil_replay_inputs_with(const hil_config *c, const hil_data *d, const hil_replay_in_opts *o,
			   double *t0_s, size_t *n_ticks, double **u, size_t *n_found, char *err,
			   size_t errn);

/* As hil_replay_inputs, but where the record holds no command in force the
 * value is NAN, for a controller to fill: an input port the config binds to
 * a command frame that has no channel in the record, a tick before its
 * channel's first sample, or one more than the gap limit after its last.
 * Ports nothing could command keep their resting value.  With no command
 * channel at all the span starts at the first output sample.  *n_missing
 * gets the NAN entries.  0, or <0 with err naming why. */
int hil_replay_inputs_mask(const hil_config *c, const hil_data *d, const hil_replay_in_opts *o,
			   double *t0_s, size_t *n_ticks, double **u, size_t *n_found,
			   size_t *n_missing, char *err, size_t errn);

#endif
