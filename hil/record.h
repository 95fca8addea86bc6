/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * record.h - internal: the recording, fed by the loop thread through a
 * lock-free single-producer ring and written by a thread of its own, so
 * that the loop never blocks on a file.
 *
 *   can.log      every frame in and out, candump -L format (can-utils reads it)
 *   applied.csv  for every received frame: its line in can.log and the tick
 *                at which it was applied (what replay needs, bit for bit), or
 *                rejected, or after_end (came after the last tick)
 *   state.csv    the plant's outputs at the state rate, a header of names and units
 *   events.csv   stale commands, lockstep time-outs, rejects (first of a kind),
 *                fault activations
 *   manifest.json  config, seed, catalog hash, version, mode, figures
 */
#ifndef HIL_RECORD_H
#define HIL_RECORD_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>

#include "hil.h"

#define REC_MAX_VALS 64

typedef enum rec_kind { REC_RX = 0, REC_TX, REC_EVENT } rec_kind;

/* What became of a received frame (rec_item.code of REC_RX). */
enum { REC_RX_REJECTED = 0, REC_RX_APPLIED = 1, REC_RX_AFTER_END = 2, REC_RX_FAULT_DROPPED = 3 };

/* A frame or an event (state rows go through rec_push_state). */
typedef struct rec_item {
	rec_kind kind;
	int64_t tick;
	int code;          /* REC_EVENT: what; REC_RX: REC_RX_* */
	int arg;
	can_msg f;         /* REC_RX, REC_TX */
} rec_item;

typedef struct rec_row {
	int64_t tick;
	double v[REC_MAX_VALS];
} rec_row;

/* A single-producer single-consumer ring of fixed-size slots. */
typedef struct rec_ring {
	unsigned char *buf;
	size_t cap, size;           /* slots (a power of two), bytes per slot */
	_Atomic size_t head, tail;  /* head: next to write (loop), tail: next to read */
} rec_ring;

/* Frames and events come at up to several per tick, state rows at the
 * state rate: two rings, so that the frequent items stay small.  Both are
 * allocated and touched when the recording opens (no page fault in the
 * loop), and that costs little: under user-mode-linux a page fault is
 * slow, and one ring of 32768 slots the size of a state row (18 MB) kept
 * the bridge a second from its first tick. */
#define REC_ITEM_SLOTS 16384
#define REC_ROW_SLOTS 2048

typedef struct recorder {
	rec_ring items, rows;
	_Atomic uint64_t dropped;   /* items and rows lost to a full ring (counted, reported) */
	_Atomic int stop;
	pthread_t th;
	int started;
	FILE *can, *applied, *state, *events;
	long can_lines;
	const char *iface;
	const char *rx_names[HIL_MAX_MSGS]; /* command messages, for stale/fresh events */
	size_t n_rx;
	const char *tx_names[HIL_MAX_MSGS]; /* feedback messages, for clamped events */
	size_t n_tx;
	const char *const *fault_names;     /* fault activations, for fault events */
	size_t n_fault_names;
	const hil_plant_ops *ops;
	double dt_s;
	char dir[512];
} recorder;

int rec_open(recorder *r, const char *dir, const hil_plant_ops *ops, const char *iface, double dt_s);
/* From the loop thread: never block; a full ring counts a drop. */
void rec_push(recorder *r, const rec_item *it);
void rec_push_state(recorder *r, int64_t tick, const double *v, size_t n);
/* Stop the writer and close the files: the number of files whose writes
 * failed (err: the first, "DIR/FILE: reason"; err may be NULL). */
int rec_close(recorder *r, char *err, size_t n);

#endif
