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

/* A bench log's stamps on the replay's tick grid.  A bridge on a real bus
 * stamps its frames with the host's clock after the tick that sent them, and
 * applies a command at the tick after it arrived; hil simulate --form a
 * stamps both on the ticks.  When the frames the config's bridge sends are
 * off the grid, its phase is taken from them (the end of the largest gap
 * between their phases within a tick), each sent frame is put at the tick
 * before its stamp and each command at the tick after; two samples of a
 * channel on one tick leave the later.  Other channels (the tracking
 * camera) are left.  A log whose latencies spread over most of a tick has
 * no grid to find: left as it is, si->ambiguous set.  0 or -ENOMEM. */
typedef struct hil_snap_info {
	int snapped, ambiguous;
	size_t n_frames;      /* sent-frame samples looked at */
	double phase_s;       /* the grid's phase within a tick */
	double spread_s;      /* the latencies' spread within a tick */
	size_t n_merged;      /* samples that met another of their channel on a tick */
} hil_snap_info;
int hil_replay_snap_stamps(const hil_config *c, hil_data *d, hil_snap_info *si);

typedef struct hil_replay_in_opts {
	double duration_s;    /* > 0: limit the span */
	double gap_s;         /* a command older than this is missing (0: 5 x its
				 channel's median interval) */
	int mask;             /* set by hil_replay_inputs_mask */
} hil_replay_in_opts;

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
