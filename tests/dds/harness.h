/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * harness.h - what the dds tests and the benchmark share: a producer that
 * plays the loop's part at 1 kHz, and a subscriber process.
 */
#ifndef DDS_HARNESS_H
#define DDS_HARNESS_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "hil.h"
#include "hil_dds.h"

typedef struct producer {
	hil_dds *d;              /* NULL: time the loop alone */
	const hil_plant_ops *ops;
	double rate_hz, seconds;
	int64_t tick0;
	int events_every;        /* push an event every N ticks (0: none) */
	double stall_at_s, stall_s; /* ask the publisher to stall (0: never) */
	int kill_at_ms;          /* kill -9 kill_pid at this time (0: never) */
	pid_t kill_pid;
	/* results */
	int fifo;                /* SCHED_FIFO was granted */
	uint64_t ticks, events, overruns;
	hil_histo wake, push;    /* [ns] */
	hil_histo push_stalled;  /* [ns] the pushes while the publisher stalls */
	uint64_t push_slow;      /* pushes over 2 ms */
} producer;

/* Run the producer in its own thread to the end; 0 or -errno. */
int producer_run(producer *p);

/* Start `argv` with stdout into the file `out`; the pid or -errno. */
pid_t spawn_to_file(char *const argv[], const char *out);
/* Wait for pid with a timeout [s]; its exit status, or -ETIMEDOUT (killed). */
int wait_pid(pid_t pid, double timeout_s);

/* The summary line {"summary":"TOPIC",...} of a monitor's output; field
 * `key` of it as a number.  -1 when absent. */
double summary_field(const char *file, const char *topic, const char *key);
/* Lines of the file containing `needle`. */
long count_lines(const char *file, const char *needle);

/* The Cyclone configuration for tests: CYCLONEDDS_URI unless set. */
void use_local_config(const char *xml_path);

#endif
