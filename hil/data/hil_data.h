/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_data.h - measured data in: time-stamped channels read from the two
 * documented forms, with every irregularity counted and listed, and a
 * resampler onto a uniform grid.
 *
 * Form (a), a recording as the bridge writes it:
 *   can.log      candump -L lines "(sec.usec) iface ID#DATA", decoded through
 *                the robot's DBC into channels "MESSAGE.SIGNAL" [DBC unit];
 *   tracking.csv optional, as from an overhead camera: a form (b) file whose
 *                channels become "tracking.NAME", documented as
 *                "t [s],x [m],y [m],heading [rad]".
 * Form (b), one CSV of time-stamped channels (the format of state.csv):
 *   a header "t [s],NAME [UNIT],..." and one row per time stamp; a field
 *   left empty is a missing sample of that channel (counted, not an error).
 *
 * Irregularities are never silently absorbed: a stamp earlier than the
 * previous one (of its message in a log, of the previous row in a CSV) is
 * counted and listed, then the channels are sorted (stably); a repeated
 * stamp is counted and the later sample kept; an interval longer than the
 * gap limit is a gap, counted and listed; frames of ids the catalog does not
 * hold and error frames are counted.  A log's events are per frame (ch: the
 * message's first signal), a CSV's per row (ch = -1), a missing CSV field
 * names its channel.
 *
 * Functions return 0 or a negative errno-style code; on bad input the diag
 * names file:line (and the column and field where they apply).
 */
#ifndef HIL_DATA_H
#define HIL_DATA_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "can.h"

/* The largest time stamp a record may hold [s] (the year 2286; a log's
 * stamps stop at 2262): a replay's tick arithmetic stays exact below it. */
#define HIL_DATA_MAX_T_S 1e10
/* A record's longest line (a CSV row of every column is a few kB) and the
 * most messages of the catalog one log may hold. */
#define HIL_DATA_MAX_LINE 65536
#define HIL_DATA_MAX_MSGS 512

/* One channel: samples at its own (sorted) time stamps. */
typedef struct hil_data_chan {
	char name[96];      /* "Encoder_L1.L1_Position", "depth", "tracking.x" */
	char unit[24];      /* "counts", "m", "" when the source has none */
	size_t n, cap;
	double *t_s;        /* [s], non-decreasing after reading */
	double *v;
	unsigned *line;     /* source line of each sample */
} hil_data_chan;

typedef struct hil_data {
	size_t n_ch, cap;
	hil_data_chan *ch;
} hil_data;

typedef enum hil_data_ev_kind {
	HIL_DATA_EV_BACKWARD = 0,  /* stamp earlier than the channel's previous one */
	HIL_DATA_EV_DUPLICATE,     /* stamp equal to the previous one (later kept) */
	HIL_DATA_EV_GAP,           /* interval longer than the gap limit */
	HIL_DATA_EV_UNKNOWN_ID,    /* a frame the catalog does not hold */
	HIL_DATA_EV_MISSING,       /* an empty CSV field */
	HIL_DATA_EV_N
} hil_data_ev_kind;

const char *hil_data_ev_name(hil_data_ev_kind k);

typedef struct hil_data_event {
	hil_data_ev_kind kind;
	char file[128];
	unsigned line;      /* where it shows (for a gap: the sample after it) */
	int ch;             /* channel index, -1 when none */
	double t_s;         /* stamp of the sample */
	double dt_s;        /* gap: its length; backward: how far back */
} hil_data_event;

#define HIL_DATA_MAX_EVENTS 256

typedef struct hil_data_report {
	size_t lines, samples;
	size_t count[HIL_DATA_EV_N];
	size_t error_frames;          /* CAN error frames (read past) */
	size_t n_events;              /* listed (the first HIL_DATA_MAX_EVENTS) */
	size_t events_unlisted;       /* counted but past the list's end */
	hil_data_event ev[HIL_DATA_MAX_EVENTS];
} hil_data_report;

typedef struct hil_data_diag {
	char file[256];
	int line, col;      /* 0 when not known */
	char field[96];     /* "" when none */
	char msg[256];
} hil_data_diag;

/* "file:line:col: error: field: msg" on f. */
void hil_data_diag_print(const hil_data_diag *d, FILE *f);

typedef struct hil_data_opts {
	/* An interval longer than this is a gap [s]; 0: 5 x the channel's
	 * median interval. */
	double gap_s;
} hil_data_opts;

void hil_data_init(hil_data *d);
void hil_data_free(hil_data *d);
void hil_data_report_init(hil_data_report *r);
/* Index of a channel by name, or -1. */
int hil_data_find(const hil_data *d, const char *name);

/* The gap limit of channel c: gap_s when > 0, else 5 x its median interval
 * (0 for fewer than 3 samples: no gap can be told).  0 or -ENOMEM. */
int hil_data_gap_limit(const hil_data_chan *c, double gap_s, double *lim);

/* Form (b): read path into d (channels appended). */
int hil_data_read_csv(const char *path, const hil_data_opts *o, hil_data *d,
		      hil_data_report *r, hil_data_diag *dg);
/* Form (b) channels under a prefix ("tracking." for a camera file). */
int hil_data_read_csv_prefixed(const char *path, const char *prefix, const hil_data_opts *o,
			       hil_data *d, hil_data_report *r, hil_data_diag *dg);
/* Form (a): a candump -L log decoded through dbc, and an optional tracking
 * CSV (NULL for none). */
int hil_data_read_can(const char *log_path, const can_dbc *dbc, const char *tracking_path,
		      const hil_data_opts *o, hil_data *d, hil_data_report *r, hil_data_diag *dg);

/* Channel ch at t by linear interpolation (held at the ends); *gap_s gets the
 * length of the interval t falls in (0 on a sample, INFINITY when the
 * channel is empty -> NaN). */
double hil_data_at(const hil_data_chan *ch, double t_s, size_t *hint, double *gap_s);

/* A uniform grid: n points t0 + k dt, each channel linearly interpolated.
 * v[c * n + k]; flag[c * n + k] = 1 where the sample was interpolated
 * across an interval longer than max_gap_s (or lies outside the channel's
 * time span, or the channel is empty). */
typedef struct hil_data_grid {
	double t0_s, dt_s;
	size_t n, n_ch;
	double *v;
	uint8_t *flag;
	size_t n_flagged;
} hil_data_grid;

int hil_data_resample(const hil_data *d, double t0_s, double dt_s, size_t n, double max_gap_s,
		      hil_data_grid *g);
void hil_data_grid_free(hil_data_grid *g);

#endif
