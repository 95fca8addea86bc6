/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_repro.h - internal: the experiments behind `hil reproduce manta`. */
#ifndef MANTA_REPRO_H
#define MANTA_REPRO_H

typedef struct repro_opts {
	const char *out_dir;
	int json, quick, fit, convergence, strips;
} repro_opts;

typedef struct repro_check {
	const char *name;
	double paper, model;
	const char *unit;
	double tolerance;   /* absolute, in unit */
} repro_check;

int repro_all(const repro_opts *o);
int repro_fit(const repro_opts *o);
int repro_convergence(const repro_opts *o);

#endif
