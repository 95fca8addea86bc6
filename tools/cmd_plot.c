/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_plot.c - `hil plot STATE.csv`: SVG plots of a recording's state, one
 * file per group of columns (speed, depth, attitude, joints...), so that a
 * run is looked at rather than read.
 */
#include "hil_cmd.h"
#include "svg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char help[] =
	"usage: hil plot STATE.csv [--out DIR] [--group NAME:COL,COL...]...\n"
	"\n"
	"Plots the columns of a state CSV as `hil run` writes it (a header of\n"
	"\"name [unit]\" columns, time first) into SVG files in DIR (default: the\n"
	"CSV's folder), one per group.  Without --group the standard groups are\n"
	"drawn for whichever of their columns the file has: the track seen from\n"
	"above (north up, east right, one scale both ways: pos.n/pos.e or the fish's\n"
	"pos.x/pos.y) and the depth profile along it (depth downwards against the\n"
	"distance travelled), heading (unwrapped), speed (vel.*), depth, attitude\n"
	"(att.*), rates (rate.*), cranks (crank.*), servos (servo_pos.*), tail\n"
	"(hinge.*), motors (motor_i.*), encoders (enc_vel.*); position (pos.*)\n"
	"against time only where there is no track.  Angles in rad are drawn in\n"
	"degrees.\n"
	"\n"
	"example:  hil plot out/demo/run/state.csv --group yaw:att.yaw,rate.r\n";

#define MAX_COLS 96
#define MAX_GROUPS 16

typedef struct table {
	int n_cols, n_rows, cap;
	char name[MAX_COLS][48], unit[MAX_COLS][16];
	double *v; /* row-major n_rows x n_cols */
} table;

static int parse_header(table *t, char *line)
{
	t->n_cols = 0;
	for (char *tok = strtok(line, ",\n"); tok && t->n_cols < MAX_COLS; tok = strtok(NULL, ",\n")) {
		char *br = strchr(tok, '[');
		int k = t->n_cols++;
		snprintf(t->name[k], sizeof t->name[k], "%.*s", br ? (int)(br - tok) : (int)strlen(tok), tok);
		char *sp = t->name[k] + strlen(t->name[k]);
		while (sp > t->name[k] && sp[-1] == ' ')
			*--sp = 0;
		snprintf(t->unit[k], sizeof t->unit[k], "%s", br ? br + 1 : "");
		char *cl = strchr(t->unit[k], ']');
		if (cl)
			*cl = 0;
	}
	return t->n_cols > 1 ? 0 : -EINVAL;
}

static int load_csv(const char *path, table *t)
{
	FILE *f = fopen(path, "r");
	char line[16384];
	if (!f) {
		fprintf(stderr, "hil plot: cannot open %s: %s\n", path, strerror(errno));
		return HIL_EXIT_BADINPUT;
	}
	if (!fgets(line, sizeof line, f) || parse_header(t, line)) {
		fprintf(stderr, "%s:1: error: expected a header of \"name [unit]\" columns\n", path);
		fclose(f);
		return HIL_EXIT_BADINPUT;
	}
	int lineno = 1;
	while (fgets(line, sizeof line, f)) {
		lineno++;
		if (t->n_rows == t->cap) {
			t->cap = t->cap ? t->cap * 2 : 1024;
			double *g = realloc(t->v, (size_t)t->cap * (size_t)t->n_cols * sizeof *g);
			if (!g) {
				fclose(f);
				return HIL_EXIT_RUNTIME;
			}
			t->v = g;
		}
		double *row = t->v + (size_t)t->n_rows * (size_t)t->n_cols;
		char *p = line;
		int k = 0;
		for (; k < t->n_cols; k++) {
			char *end;
			row[k] = strtod(p, &end);
			if (end == p) {
				fprintf(stderr, "%s:%d: error: column %d (%s) is not a number\n", path, lineno,
					k + 1, t->name[k]);
				fclose(f);
				return HIL_EXIT_BADINPUT;
			}
			p = *end == ',' ? end + 1 : end;
		}
		t->n_rows++;
	}
	fclose(f);
	return 0;
}

static int col_of(const table *t, const char *name)
{
	for (int k = 0; k < t->n_cols; k++)
		if (!strcmp(t->name[k], name))
			return k;
	return -1;
}

/* Columns of the group: exact names, or prefixes ending in '.' or '*'. */
static int group_cols(const table *t, const char *spec, int *cols)
{
	char buf[512];
	int n = 0;
	snprintf(buf, sizeof buf, "%s", spec);
	for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
		size_t l = strlen(tok);
		int prefix = l && (tok[l - 1] == '*' || tok[l - 1] == '.');
		if (prefix && tok[l - 1] == '*')
			tok[--l] = 0;
		for (int k = 1; k < t->n_cols && n < 16; k++)
			if (prefix ? !strncmp(t->name[k], tok, l) : !strcmp(t->name[k], tok))
				cols[n++] = k;
	}
	return n;
}

/* Write one plot of the series; says where. */
static int write_plot(const char *dir, const char *name, const svg_plot *pl, const svg_series *s, int ns,
		      int flags)
{
	char path[600];
	snprintf(path, sizeof path, "%s/%s.svg", dir, name);
	int rc = svg_write_flags(path, pl, s, ns, flags);
	if (rc == 0)
		printf("hil plot: %s\n", path);
	else
		fprintf(stderr, "hil plot: cannot write %s: %s\n", path, strerror(-rc));
	return rc;
}

static int plot_group(const table *t, const char *dir, const char *name, const char *spec)
{
	int cols[16];
	int n = group_cols(t, spec, cols);
	if (n == 0)
		return 0;
	double *x = malloc((size_t)t->n_rows * sizeof *x);
	double *ys = malloc((size_t)t->n_rows * (size_t)n * sizeof *ys);
	svg_series s[16];
	char unit[24];
	if (!x || !ys) {
		free(x);
		free(ys);
		return -ENOMEM;
	}
	int deg = !strcmp(t->unit[cols[0]], "rad") || !strcmp(t->unit[cols[0]], "rad/s");
	snprintf(unit, sizeof unit, "%s", deg ? (strcmp(t->unit[cols[0]], "rad") ? "deg/s" : "deg")
					     : t->unit[cols[0]]);
	for (int r = 0; r < t->n_rows; r++)
		x[r] = t->v[(size_t)r * (size_t)t->n_cols];
	for (int i = 0; i < n; i++) {
		for (int r = 0; r < t->n_rows; r++) {
			double v = t->v[(size_t)r * (size_t)t->n_cols + (size_t)cols[i]];
			ys[(size_t)i * (size_t)t->n_rows + (size_t)r] = deg ? v * 57.29577951308232 : v;
		}
		s[i] = (svg_series){.label = t->name[cols[i]], .x = x,
				    .y = ys + (size_t)i * (size_t)t->n_rows, .n = t->n_rows};
	}
	char ylabel[64];
	snprintf(ylabel, sizeof ylabel, "%s [%s]", name, unit);
	svg_plot pl = {.title = name, .xlabel = "t [s]", .ylabel = ylabel};
	int rc = write_plot(dir, name, &pl, s, n, 0);
	free(x);
	free(ys);
	return rc;
}

/* The horizontal track seen from above (north up, east to the right, one
 * scale both ways; NED: pos.n/pos.e, the fish's pos.x/pos.y) and, where the
 * file has a depth, the depth profile along it (depth downwards against
 * the distance travelled).  0 also when the file has no position. */
static int plot_track(const table *t, const char *dir, int *drawn)
{
	int cn = col_of(t, "pos.n"), ce = col_of(t, "pos.e");
	if (cn < 0 || ce < 0)
		cn = col_of(t, "pos.x"), ce = col_of(t, "pos.y");
	int cd = col_of(t, "pos.d");   /* the state's own, else the sensor's */
	if (cd < 0)
		cd = col_of(t, "depth");
	*drawn = 0;
	if (cn < 0 || ce < 0 || t->n_rows < 1)
		return 0;
	size_t nr = (size_t)t->n_rows, nc = (size_t)t->n_cols;
	double *n = malloc(nr * sizeof *n), *e = malloc(nr * sizeof *e);
	double *dist = malloc(nr * sizeof *dist), *dep = malloc(nr * sizeof *dep);
	int rc = -ENOMEM;
	if (!n || !e || !dist || !dep)
		goto out;
	for (size_t r = 0; r < nr; r++) {
		n[r] = t->v[r * nc + (size_t)cn], e[r] = t->v[r * nc + (size_t)ce];
		dep[r] = cd >= 0 ? t->v[r * nc + (size_t)cd] : NAN;
		double step = r ? hypot(n[r] - n[r - 1], e[r] - e[r - 1]) : 0;
		dist[r] = (r ? dist[r - 1] : 0) + (isfinite(step) ? step : 0);
	}
	svg_series s[3] = {
		{.label = "track", .x = e, .y = n, .n = (int)nr},
		{.label = "start", .x = e, .y = n, .n = 1, .markers = 1},
		{.label = "end", .x = e + nr - 1, .y = n + nr - 1, .n = 1, .markers = 1},
	};
	svg_plot pl = {.title = "track, seen from above", .xlabel = "east [m]", .ylabel = "north [m]"};
	if ((rc = write_plot(dir, "track", &pl, s, 3, SVG_EQUAL)))
		goto out;
	*drawn = 1;
	if (cd >= 0) {
		svg_series p[1] = {{.label = t->name[cd], .x = dist, .y = dep, .n = (int)nr}};
		svg_plot pp = {.title = "depth profile along the track", .xlabel = "distance travelled [m]",
			       .ylabel = "depth [m]"};
		rc = write_plot(dir, "profile", &pp, p, 1, SVG_Y_DOWN);
	}
out:
	free(n), free(e), free(dist), free(dep);
	return rc;
}

/* The heading in degrees, unwrapped (a turn of more than 180 degrees reads
 * as one), against time.  0 also when the file has none. */
static int plot_heading(const table *t, const char *dir)
{
	int ch = col_of(t, "heading");
	if (ch < 0 || t->n_rows < 1)
		return 0;
	size_t nr = (size_t)t->n_rows, nc = (size_t)t->n_cols;
	double *x = malloc(nr * sizeof *x), *h = malloc(nr * sizeof *h);
	int rc = -ENOMEM;
	if (x && h) {
		double prev = NAN, turns = 0;
		for (size_t r = 0; r < nr; r++) {
			double v = t->v[r * nc + (size_t)ch];
			if (isfinite(prev) && isfinite(v))
				turns -= 2 * M_PI * round((v + turns - prev) / (2 * M_PI));
			h[r] = (v + turns) * 57.29577951308232;
			if (isfinite(v))
				prev = v + turns;
			x[r] = t->v[r * nc];
		}
		svg_series s[1] = {{.label = "heading", .x = x, .y = h, .n = (int)nr}};
		svg_plot pl = {.title = "heading (unwrapped)", .xlabel = "t [s]", .ylabel = "heading [deg]"};
		rc = write_plot(dir, "heading", &pl, s, 1, 0);
	}
	free(x), free(h);
	return rc;
}

int cmd_plot(int argc, char **argv)
{
	static const char *const std_groups[][2] = {
		{"speed", "vel.*"}, {"depth", "depth"}, {"attitude", "att.*"},
		{"rates", "rate.*"}, {"cranks", "crank.*"}, {"servos", "servo_pos.*"},
		{"tail", "hinge.*"}, {"motors", "motor_i.*"}, {"encoders", "enc_vel.*"},
		{"position", "pos.*"},   /* only where no track can be drawn */
	};
	const char *csv = NULL, *out = NULL;
	const char *groups[MAX_GROUPS];
	int n_groups = 0;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
			fputs(help, stdout);
			return HIL_EXIT_OK;
		} else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
			out = argv[++i];
		} else if (!strcmp(argv[i], "--group") && i + 1 < argc && n_groups < MAX_GROUPS) {
			groups[n_groups++] = argv[++i];
		} else if (!csv && argv[i][0] != '-') {
			csv = argv[i];
		} else {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], argv[i], help);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!csv) {
		fprintf(stderr, "%s: which state CSV?\n\n%s", argv[0], help);
		return HIL_EXIT_BADINPUT;
	}
	char dir[512];
	snprintf(dir, sizeof dir, "%s", out ? out : csv);
	if (!out) {
		char *sl = strrchr(dir, '/');
		if (sl)
			*sl = 0;
		else
			snprintf(dir, sizeof dir, ".");
	}
	if (out && mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "%s: cannot create %s: %s\n", argv[0], out, strerror(errno));
		return HIL_EXIT_RUNTIME;
	}
	static table t;
	int rc = load_csv(csv, &t);
	if (rc)
		return rc;
	if (col_of(&t, "t") != 0) {
		fprintf(stderr, "%s:1: error: the first column must be time, \"t [s]\"\n", csv);
		free(t.v);
		return HIL_EXIT_BADINPUT;
	}
	for (int g = 0; g < n_groups && !rc; g++) {
		char name[64];
		const char *colon = strchr(groups[g], ':');
		if (!colon) {
			fprintf(stderr, "%s: --group wants NAME:COL,COL..., not '%s'\n", argv[0], groups[g]);
			rc = HIL_EXIT_BADINPUT;
			break;
		}
		snprintf(name, sizeof name, "%.*s", (int)(colon - groups[g]), groups[g]);
		rc = plot_group(&t, dir, name, colon + 1) ? HIL_EXIT_RUNTIME : 0;
	}
	int track = 0;
	if (!n_groups && !rc)
		rc = plot_track(&t, dir, &track) || plot_heading(&t, dir) ? HIL_EXIT_RUNTIME : 0;
	for (size_t g = 0; !n_groups && g < sizeof std_groups / sizeof std_groups[0] && !rc; g++)
		if (!track || strcmp(std_groups[g][0], "position"))
			rc = plot_group(&t, dir, std_groups[g][0], std_groups[g][1]) ? HIL_EXIT_RUNTIME : 0;
	free(t.v);
	return rc;
}
