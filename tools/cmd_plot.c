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
	"drawn for whichever of their columns the file has: speed (vel.*), depth,\n"
	"attitude (att.*, heading; in degrees), rates (rate.*), cranks (crank.*),\n"
	"servos (servo_pos.*), tail (hinge.*), motors (motor_i.*), encoders (enc_vel.*).\n"
	"Angles in rad are drawn in degrees.\n"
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
	char path[600], ylabel[64];
	snprintf(path, sizeof path, "%s/%s.svg", dir, name);
	snprintf(ylabel, sizeof ylabel, "%s [%s]", name, unit);
	svg_plot pl = {.title = name, .xlabel = "t [s]", .ylabel = ylabel};
	int rc = svg_write(path, &pl, s, n);
	if (rc == 0)
		printf("hil plot: %s\n", path);
	else
		fprintf(stderr, "hil plot: cannot write %s: %s\n", path, strerror(-rc));
	free(x);
	free(ys);
	return rc;
}

int cmd_plot(int argc, char **argv)
{
	static const char *const std_groups[][2] = {
		{"speed", "vel.*"}, {"depth", "depth"}, {"attitude", "att.*,heading"},
		{"rates", "rate.*"}, {"cranks", "crank.*"}, {"servos", "servo_pos.*"},
		{"tail", "hinge.*"}, {"motors", "motor_i.*"}, {"encoders", "enc_vel.*"},
		{"position", "pos.*"},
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
	for (size_t g = 0; !n_groups && g < sizeof std_groups / sizeof std_groups[0] && !rc; g++)
		rc = plot_group(&t, dir, std_groups[g][0], std_groups[g][1]) ? HIL_EXIT_RUNTIME : 0;
	free(t.v);
	return rc;
}
