/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * plant.h - what every plant model shares: the extension-term table that tools
 * enumerate, and the seeded random generator that every random draw comes from.
 *
 * plant/ knows nothing of CAN, DDS, threads or clocks.  Units are SI.
 */
#ifndef PLANT_H
#define PLANT_H

#include <stddef.h>
#include <stdint.h>

/* One parameter of an extension term. */
/* How a fit treats a parameter: by derivatives (smooth); by refined grids
 * (non-smooth: a saturation, an onset); or as a transport delay, by refined
 * grids and then whole ticks of the replay either side of the best point (a
 * shift by whole ticks moves the replay's inputs as one, while a fraction of a
 * tick blends two commands: the cost has wells a tick apart). */
enum { PLANT_EXT_GRID = 0, PLANT_EXT_SMOOTH = 1, PLANT_EXT_DELAY = 2 };

typedef struct plant_ext_param {
	const char *name;     /* e.g. "tau_s" */
	const char *unit;     /* e.g. "s", "kg", "1" */
	double neutral;       /* the value at which the term has no effect */
	double lo, hi;        /* the range a fit searches */
	int smooth;           /* PLANT_EXT_SMOOTH, PLANT_EXT_GRID or PLANT_EXT_DELAY */
	/* the values the physics allows as an explanation, where narrower than
	 * lo..hi (both 0: lo..hi): a fit past them explains nothing (a wake
	 * whose memory lasts 5 ms is no wake), and one at their edge is shown
	 * as such */
	double plaus_lo, plaus_hi;
} plant_ext_param;

/* One named extension term: base model + this term = extended model. */
typedef struct plant_ext_desc {
	const char *name;         /* e.g. "added_mass" */
	const char *doc;          /* one line: what physical effect it models */
	size_t n_params;
	const plant_ext_param *params;
	int noise_only;           /* 1: it adds random noise only and moves no expected
				     reading (not a candidate for a discrepancy) */
} plant_ext_desc;

/*
 * Seeded generator (xoshiro256** seeded through splitmix64).  Each component
 * owns its own state, so adding a draw in one place never shifts another's.
 */
typedef struct plant_rng {
	uint64_t s[4];
} plant_rng;

void plant_rng_seed(plant_rng *r, uint64_t seed);
uint64_t plant_rng_next(plant_rng *r);
double plant_rng_uniform(plant_rng *r);  /* in [0, 1) */
double plant_rng_normal(plant_rng *r);   /* standard normal */

#endif
