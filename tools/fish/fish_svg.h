/* SPDX-License-Identifier: GPL-3.0-or-later */
/* fish_svg.h - minimal line plots written directly as SVG. */
#ifndef TOOLS_FISH_SVG_H
#define TOOLS_FISH_SVG_H

typedef struct fsvg_series {
	const char *label;
	const char *color;
	int n;
	const double *x, *y;
	int markers; /* 1: draw points as circles instead of a line */
	int dashed;
} fsvg_series;

/* Writes one plot; returns 0 or -errno (file not writable). */
int fsvg_plot(const char *path, const char *title, const char *xlabel, const char *ylabel,
	      const fsvg_series *s, int ns, int equal_axes);

#endif
