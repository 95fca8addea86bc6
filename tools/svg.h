/* SPDX-License-Identifier: GPL-3.0-or-later */
/* svg.h - line plots written as standalone SVG files. */
#ifndef HIL_SVG_H
#define HIL_SVG_H

typedef struct svg_series {
	const char *label;
	const double *x, *y;
	int n;
	int dashed;    /* dashed line (model) instead of solid */
	int markers;   /* dots at the points */
} svg_series;

typedef struct svg_plot {
	const char *title, *xlabel, *ylabel;
	double ymin, ymax;   /* both 0: automatic */
} svg_plot;

/* Write the plot; 0, or a negative errno (the file could not be written). */
int svg_write(const char *path, const svg_plot *pl, const svg_series *s, int ns);

#define SVG_EQUAL 1    /* one scale on both axes (a track seen from above) */
#define SVG_Y_DOWN 2   /* y grows downwards (a depth) */

/* As svg_write, with SVG_* flags. */
int svg_write_flags(const char *path, const svg_plot *pl, const svg_series *s, int ns, int flags);

#endif
