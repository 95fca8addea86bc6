/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * closed_loop.h - the robot's reference controller law run in this process
 * against a plant, over the config's catalog as the bridge runs it in
 * lockstep: the feedback frames due at a tick are encoded from the plant's
 * outputs through the config's bindings and the DBC codec, PlantSync goes
 * out when due, and on each sync the law (controllers/: the manta's crank
 * phase loops, P1/P2, depth hold and tail; the fish's wheel-speed PI) runs at
 * t = tick x dt on the frames it has decoded, answering with command frames
 * that are decoded back onto the plant's input ports.  Both sides see only
 * decoded frames.
 *
 * Used by `hil simulate` (synthetic data) and by `hil explain` (closed-loop
 * replay where a record holds no commands).
 */
#ifndef HIL_CLOSED_LOOP_H
#define HIL_CLOSED_LOOP_H

#include <stdint.h>
#include <stdio.h>

#include "hil.h"

typedef struct hil_cl hil_cl;

/* The law of c's robot (manta or fish) with the setpoints of schedule file
 * sched.  0, or HIL_EXIT_BADINPUT with err naming the file (and line). */
int hil_cl_open(hil_cl **k, const hil_config *c, const char *sched, char *err, size_t errn);
/* A fresh controller sharing p's schedule and bindings (p is never ticked
 * while clones live; p outlives them).  NULL when out of memory. */
hil_cl *hil_cl_clone(const hil_cl *p);
void hil_cl_close(hil_cl *k);
/* Every frame on the bus goes to f as a candump -L line (NULL: none). */
void hil_cl_log(hil_cl *k, FILE *f);
/* Tick `tick`: the feedback frames due from the plant's outputs y, then on a
 * sync PlantSync and a controller cycle; the commands sent are written to u
 * (the inputs applied from this tick; ports no frame sets keep their value). */
void hil_cl_tick(hil_cl *k, int64_t tick, const double *y, double *u);
/* Frames put on the bus so far. */
uint64_t hil_cl_frames(const hil_cl *k);
/* Feedback signals sent at their range's limit (the plant's output past it)
 * and feedback frames not sent (a NaN output), so far. */
void hil_cl_feedback_losses(const hil_cl *k, uint64_t *clamped, uint64_t *not_encoded);
/* The default schedule of c's robot: controllers/schedules/ beside the
 * config's folder (manta_forward.sched or fish_swim.sched). */
void hil_cl_default_schedule(const hil_config *c, char *buf, size_t n);

#endif
