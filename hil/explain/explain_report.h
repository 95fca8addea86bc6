/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_report.h - what `hil explain` says of a result (explain.h): the
 * terminal summary, the JSON object, the extended robot config and the
 * Markdown report.  Pure formatting of hil_explain_result and of what the
 * caller found reading the record (its data report, its sparse command
 * channels, how a log's stamps were put on the ticks); nothing here
 * simulates.  The report's plots are drawn by the caller (the SVG writer
 * is the tools'): report.md links fit_Q.svg and resid_Q.svg for the
 * channels hil_explain_plot_channels gives, Q their index there.
 */
#ifndef HIL_EXPLAIN_REPORT_H
#define HIL_EXPLAIN_REPORT_H

#include <stddef.h>
#include <stdio.h>

#include "explain.h"
#include "hil.h"
#include "hil_data.h"

/* A command channel of a CSV sampled less often than its message comes (a
 * data.csv written at a lower rate than the controller sends): the data hold
 * only some of the commands, and the replay holds each kept one for the
 * whole interval, so even the right model leaves a residual above the noise.
 * The interval is the median one (a gap is the data's, counted elsewhere),
 * sparse above 1.1 cycles (hil simulate's commands_lost starts at 1.2: a
 * row every 6 ticks of 5-tick commands).  A can.log holds the frames as
 * they came, so it is not checked.  Said, not refused: it is how the data
 * are. */
typedef struct hil_explain_sparse {
	char chan[96], msg[64];
	double interval_s, cycle_s;
} hil_explain_sparse;
#define HIL_EXPLAIN_MAX_SPARSE 8

/* The sparse command channels of d (a CSV) under c's bindings, at most
 * HIL_EXPLAIN_MAX_SPARSE, into out; how many. */
size_t hil_explain_sparse_commands(const hil_config *c, const hil_data *d, hil_explain_sparse *out);

/* How a form (a) log's stamps were put on the ticks (JSON "stamps"). */
typedef struct hil_explain_stamps {
	const char *how;   /* csv, on_ticks, syncs, grid, rounded */
	size_t n_sync, n_dropped, n_merged;
	double max_shift_s;
	size_t n_cmd_exact, n_cmd_moved, n_not_applied;   /* from applied.csv */
} hil_explain_stamps;

/* The summary for a terminal; alpha the significance the result was
 * decided at. */
void hil_explain_print_summary(FILE *f, const hil_config *c, const hil_explain_result *r,
			       const hil_explain_sparse *sp, size_t n_sp, double alpha);

/* The result as one JSON object (a line of its own at the end). */
void hil_explain_print_json(FILE *f, const hil_explain_result *r, const hil_data_report *rep,
			    const hil_explain_sparse *sp, size_t n_sp, const hil_explain_stamps *sn);

/* The base config's text with plant.params replaced by the config's own
 * parameters and the fitted ones, and bus.dbc made absolute, into the file
 * out.  0, or a negative errno. */
int hil_explain_write_config(const char *out, const hil_config *c, const hil_explain_result *r);

/* The plots a report links: this many at the most. */
#define HIL_EXPLAIN_PLOTS 4

/* The channels where the base model is furthest from the data (largest
 * ratio_base first), at most max, into order; how many. */
size_t hil_explain_plot_channels(const hil_explain_result *r, size_t *order, size_t max);

/* DIR (made when missing) gets extended.yaml and report.md on the record
 * named data; its plots are the caller's (above).  0, or a negative errno. */
int hil_explain_write_report(const char *dir, const hil_config *c, const char *data,
			     const hil_explain_result *r, double alpha, const hil_explain_sparse *sp,
			     size_t n_sp);

#endif
