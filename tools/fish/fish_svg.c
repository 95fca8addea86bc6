/* SPDX-License-Identifier: GPL-3.0-or-later */
/* fish_svg.c - line plots as SVG, axes with ticks, a legend. */
#include "fish_svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

#define W 640.0
#define H 420.0
#define ML 70.0
#define MR 150.0
#define MT 40.0
#define MB 50.0

static double nice_step(double span)
{
	double raw = span / 6, p = pow(10, floor(log10(raw))), f = raw / p;
	return p * (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10);
}

static void range(const fsvg_series *s, int ns, double *x0, double *x1, double *y0, double *y1)
{
	*x0 = *y0 = INFINITY;
	*x1 = *y1 = -INFINITY;
	for (int k = 0; k < ns; k++)
		for (int i = 0; i < s[k].n; i++) {
			if (!isfinite(s[k].x[i]) || !isfinite(s[k].y[i]))
				continue;
			*x0 = fmin(*x0, s[k].x[i]), *x1 = fmax(*x1, s[k].x[i]);
			*y0 = fmin(*y0, s[k].y[i]), *y1 = fmax(*y1, s[k].y[i]);
		}
	if (!isfinite(*x0))
		*x0 = 0, *x1 = 1, *y0 = 0, *y1 = 1;
	if (*x1 - *x0 < 1e-12)
		*x1 = *x0 + 1;
	if (*y1 - *y0 < 1e-12)
		*y1 = *y0 + 1;
	double py = 0.05 * (*y1 - *y0);
	*y0 -= py, *y1 += py;
}

int fsvg_plot(const char *path, const char *title, const char *xlabel, const char *ylabel,
	      const fsvg_series *s, int ns, int equal_axes)
{
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	double x0, x1, y0, y1;
	range(s, ns, &x0, &x1, &y0, &y1);
	double pw = W - ML - MR, ph = H - MT - MB;
	if (equal_axes) { /* same scale on both axes */
		double sx = (x1 - x0) / pw, sy = (y1 - y0) / ph, sc = fmax(sx, sy);
		double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
		x0 = cx - sc * pw / 2, x1 = cx + sc * pw / 2;
		y0 = cy - sc * ph / 2, y1 = cy + sc * ph / 2;
	}
#define PX(v) (ML + ((v) - x0) / (x1 - x0) * pw)
#define PY(v) (MT + ph - ((v) - y0) / (y1 - y0) * ph)
	fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
		   "font-family=\"sans-serif\" font-size=\"12\">\n", W, H);
	fprintf(f, "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n");
	fprintf(f, "<text x=\"%.0f\" y=\"22\" font-size=\"14\">%s</text>\n", ML, title);
	fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
		   "stroke=\"black\"/>\n", ML, MT, pw, ph);
	double st = nice_step(x1 - x0);
	for (double v = ceil(x0 / st) * st; v <= x1 + 1e-9; v += st)
		fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
			   "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n",
			PX(v), MT, PX(v), MT + ph, PX(v), MT + ph + 16, fabs(v) < 1e-12 ? 0 : v);
	st = nice_step(y1 - y0);
	for (double v = ceil(y0 / st) * st; v <= y1 + 1e-9; v += st)
		fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
			   "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
			ML, PY(v), ML + pw, PY(v), ML - 6, PY(v) + 4, fabs(v) < 1e-12 ? 0 : v);
	fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n", ML + pw / 2,
		H - 12, xlabel);
	fprintf(f, "<text transform=\"translate(16,%.1f) rotate(-90)\" text-anchor=\"middle\">%s</text>\n",
		MT + ph / 2, ylabel);
	for (int k = 0; k < ns; k++) {
		const fsvg_series *e = &s[k];
		if (e->markers) {
			for (int i = 0; i < e->n; i++)
				if (isfinite(e->y[i]))
					fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"none\" "
						   "stroke=\"%s\" stroke-width=\"2\"/>\n",
						PX(e->x[i]), PY(e->y[i]), e->color);
		} else {
			fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\"%s points=\"",
				e->color, e->dashed ? " stroke-dasharray=\"6,4\"" : "");
			for (int i = 0; i < e->n; i++)
				if (isfinite(e->y[i]))
					fprintf(f, "%.1f,%.1f ", PX(e->x[i]), PY(e->y[i]));
			fprintf(f, "\"/>\n");
		}
		double ly = MT + 14 + 18 * k;
		fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
			   "stroke-width=\"2\"%s/><text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
			ML + pw + 10, ly, ML + pw + 30, ly, e->color,
			e->dashed ? " stroke-dasharray=\"6,4\"" : "", ML + pw + 36, ly + 4, e->label);
	}
	fprintf(f, "</svg>\n");
#undef PX
#undef PY
	if (fclose(f))
		return -errno;
	return 0;
}
