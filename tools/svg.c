/* SPDX-License-Identifier: GPL-3.0-or-later */
/* svg.c - a small SVG line-plot writer, no dependencies. */
#include "svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

#define W 640
#define H 400
#define ML 70
#define MR 150
#define MT 40
#define MB 55

static const char *colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
			       "#8c564b", "#e377c2", "#17becf"};

/* A tick step of 1, 2 or 5 times a power of ten giving about n ticks. */
static double nice_step(double span, int n)
{
	double raw = span / n, p = pow(10.0, floor(log10(raw)));
	double m = raw / p;
	return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

static void data_range(const svg_series *s, int ns, int ydim, double *lo, double *hi)
{
	*lo = INFINITY, *hi = -INFINITY;
	for (int i = 0; i < ns; i++)
		for (int k = 0; k < s[i].n; k++) {
			double v = ydim ? s[i].y[k] : s[i].x[k];
			if (isfinite(v))
				*lo = fmin(*lo, v), *hi = fmax(*hi, v);
		}
	if (!(*hi > *lo))
		*lo -= 1, *hi += 1;
}

typedef struct frame {
	double x0, x1, y0, y1;
	int down;   /* y grows downwards */
} frame;

static double px(const frame *f, double x)
{
	return ML + (x - f->x0) / (f->x1 - f->x0) * (W - ML - MR);
}

static double py(const frame *f, double y)
{
	double a = (y - f->y0) / (f->y1 - f->y0) * (H - MT - MB);
	return f->down ? MT + a : H - MB - a;
}

static void axes(FILE *o, const frame *f, const svg_plot *pl)
{
	double sx = nice_step(f->x1 - f->x0, 6), sy = nice_step(f->y1 - f->y0, 6);
	fprintf(o, "<rect x='%d' y='%d' width='%d' height='%d' fill='none' stroke='#000'/>\n", ML, MT,
		W - ML - MR, H - MT - MB);
	for (double x = ceil(f->x0 / sx) * sx; x <= f->x1 + 1e-9 * sx; x += sx)
		fprintf(o, "<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='#ddd'/>"
			   "<text x='%.1f' y='%d' font-size='11' text-anchor='middle'>%g</text>\n",
			px(f, x), MT, px(f, x), H - MB, px(f, x), H - MB + 16, fabs(x) < 1e-12 ? 0 : x);
	for (double y = ceil(f->y0 / sy) * sy; y <= f->y1 + 1e-9 * sy; y += sy)
		fprintf(o, "<line x1='%d' y1='%.1f' x2='%d' y2='%.1f' stroke='#ddd'/>"
			   "<text x='%d' y='%.1f' font-size='11' text-anchor='end'>%g</text>\n",
			ML, py(f, y), W - MR, py(f, y), ML - 6, py(f, y) + 4, fabs(y) < 1e-12 ? 0 : y);
	fprintf(o, "<text x='%d' y='22' font-size='14' text-anchor='middle'>%s</text>\n",
		(W - MR + ML) / 2, pl->title);
	fprintf(o, "<text x='%d' y='%d' font-size='12' text-anchor='middle'>%s</text>\n",
		(W - MR + ML) / 2, H - 15, pl->xlabel);
	fprintf(o, "<text x='18' y='%d' font-size='12' text-anchor='middle' "
		   "transform='rotate(-90 18 %d)'>%s</text>\n", (H - MB + MT) / 2, (H - MB + MT) / 2,
		pl->ylabel);
}

static void series(FILE *o, const frame *f, const svg_series *s, int i)
{
	const char *c = colors[i % 8];
	fprintf(o, "<polyline fill='none' stroke='%s' stroke-width='1.5'%s points='", c,
		s->dashed ? " stroke-dasharray='6,3'" : "");
	for (int k = 0; k < s->n; k++)
		if (isfinite(s->y[k]))
			fprintf(o, "%.1f,%.1f ", px(f, s->x[k]), py(f, s->y[k]));
	fprintf(o, "'/>\n");
	for (int k = 0; s->markers && k < s->n; k++)
		if (isfinite(s->y[k]))
			fprintf(o, "<circle cx='%.1f' cy='%.1f' r='3' fill='%s'/>\n", px(f, s->x[k]),
				py(f, s->y[k]), c);
	int ly = MT + 10 + 18 * i;
	fprintf(o, "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='%s' stroke-width='2'%s/>"
		   "<text x='%d' y='%d' font-size='11'>%s</text>\n",
		W - MR + 10, ly, W - MR + 34, ly, c, s->dashed ? " stroke-dasharray='6,3'" : "",
		W - MR + 40, ly + 4, s->label);
}

int svg_write(const char *path, const svg_plot *pl, const svg_series *s, int ns)
{
	return svg_write_flags(path, pl, s, ns, 0);
}

int svg_write_flags(const char *path, const svg_plot *pl, const svg_series *s, int ns, int flags)
{
	FILE *o = fopen(path, "w");
	if (!o)
		return -errno;
	frame f = {0};
	data_range(s, ns, 0, &f.x0, &f.x1);
	data_range(s, ns, 1, &f.y0, &f.y1);
	if (pl->ymin != 0 || pl->ymax != 0)
		f.y0 = pl->ymin, f.y1 = pl->ymax;
	else {
		double pad = 0.05 * (f.y1 - f.y0);
		f.y0 -= pad, f.y1 += pad;
	}
	if (flags & SVG_EQUAL) {   /* the same metres a pixel both ways, each axis about its centre */
		double pad = 0.05 * (f.x1 - f.x0);
		f.x0 -= pad, f.x1 += pad;
		double u = fmax((f.x1 - f.x0) / (W - ML - MR), (f.y1 - f.y0) / (H - MT - MB));
		double cx = 0.5 * (f.x0 + f.x1), cy = 0.5 * (f.y0 + f.y1);
		f.x0 = cx - 0.5 * u * (W - ML - MR), f.x1 = cx + 0.5 * u * (W - ML - MR);
		f.y0 = cy - 0.5 * u * (H - MT - MB), f.y1 = cy + 0.5 * u * (H - MT - MB);
	}
	f.down = !!(flags & SVG_Y_DOWN);
	fprintf(o, "<?xml version='1.0' encoding='UTF-8'?>\n"
		   "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' "
		   "font-family='sans-serif'>\n<rect width='100%%' height='100%%' fill='#fff'/>\n", W, H);
	axes(o, &f, pl);
	for (int i = 0; i < ns; i++)
		series(o, &f, &s[i], i);
	fprintf(o, "</svg>\n");
	return fclose(o) ? -EIO : 0;
}
