/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_campaign.c - `hil campaign`: fault campaigns.  A campaign file names a
 * base scenario and a matrix of what varies (its fault's kind, target,
 * trigger time, parameters, the seed, any --set path); the runs are the
 * matrix's points, numbered, each one `hil test BASE --set ...` in its own
 * process (a crash or a hang is that run's, recorded, never the campaign's).
 * Here (plan, run, one), on a Slurm cluster (slurm: an sbatch array of
 * chunks) or over ssh with GNU parallel (parallel: the command line), each
 * run writes DIR/runs/K/ and its result.json last; collect merges whatever
 * engine wrote them into the report (JSON, a table, SVG plots, JUnit).
 */
#include "campaign.h"
#include "hil_cmd.h"
#include "yaml_tree.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static const char campaign_help[] =
	"usage: hil campaign plan FILE\n"
	"       hil campaign run FILE [--jobs N] [--out DIR] [--only A-B] [--no-report]\n"
	"       hil campaign one FILE --run K [--out DIR]\n"
	"       hil campaign slurm FILE [--out DIR] [--chunk N] [--jobs N] [--partition P]\n"
	"                                [--time T] [--no-submit]\n"
	"       hil campaign parallel FILE [--out DIR] [--jobs N] [--sshlogin LIST]\n"
	"       hil campaign collect DIR\n"
	"\n"
	"A fault campaign: one base scenario (hil test), run at every point of a\n"
	"matrix of what varies, to qualify a controller board against faults.\n"
	"\n"
	"  campaign:\n"
	"    name: encoders                 # default: the file's name\n"
	"    scenario: scenarios/manta_encoder_lost.yaml   # relative to this file\n"
	"    fault: enc_lost                # the fault the matrix varies (default: the first)\n"
	"    detect: CtrlHeartbeat.Ctrl_State == SAFE   # the board saw it (default)\n"
	"    detect_within_s: 1             # ... within this of the fault (default 1)\n"
	"    timeout_s: 120                 # a run's wall-clock limit (default 300)\n"
	"    ctrl: CMD                      # hil test --ctrl CMD (default: the reference board)\n"
	"  matrix:                          # every combination, the last key fastest\n"
	"    kind: [bus.drop, bus.freeze]   # the fault's kind, target and trigger keys\n"
	"    # a value as a map brings settings of its own with it:\n"
	"    #   kind: [bus.drop, {kind: bus.delay, params.delay_s: 0.15}]\n"
	"    message: [Encoder_L1, Encoder_R2]\n"
	"    at_s: {from: 1, to: 3, step: 1}    # a list, or a range\n"
	"    params.probability: [0.5, 1]   # its parameters (severities)\n"
	"    seed: {from: 1, count: 3}      # the scenario's seed\n"
	"    set.expect.0.never: abs(motor_i.L1) > 5   # any hil test --set path\n"
	"    ctrl: [default, ./my-board --iface vcan0]  # the controllers compared\n"
	"\n"
	"  plan      the runs, numbered, and an estimate of their cost\n"
	"  run       run them here, --jobs at a time (default: the CPUs), each in\n"
	"            DIR/runs/K/ (default DIR: out/campaign/NAME); resumable: a run\n"
	"            whose result.json is there is skipped, a crashed or timed-out\n"
	"            run is recorded as such; --only A-B runs those; then the report\n"
	"  one       run K alone (what GNU parallel and the Slurm tasks call)\n"
	"  slurm     write DIR/campaign.sbatch, a job array of --chunk runs a task\n"
	"            (default 10), --jobs CPUs each (default 1), and submit it with\n"
	"            sbatch when there is one (--no-submit: write only); then collect\n"
	"  parallel  print the GNU parallel command line that runs the campaign over\n"
	"            ssh (--sshlogin, default ':' this machine), then collect\n"
	"  collect   merge DIR/runs/*/ into DIR/report.json, report.txt, junit.xml,\n"
	"            latency.svg and matrix.svg, whichever engine ran them\n"
	"\n"
	"Every run is a lockstep run with a fixed seed: where it ran does not change\n"
	"its result, and the report holds no wall-clock time (runs/K/result.json\n"
	"does).  Exit status: 0 done, every run passed; 1 a run failed, crashed or\n"
	"timed out (or runs are missing); 2 bad input.\n";

#define MAX_AXES 12
#define MAX_VALS 512
#define RUN_BUF 8192   /* a run's --set strings, all of them */

typedef struct axis {
	int line, col;     /* in the campaign file */
	char key[96];      /* as in the file */
	char path[192];    /* the hil test --set path */
	size_t n;
	char *v[MAX_VALS];
	char *extra[MAX_VALS];   /* a value given as a map: its other settings, "PATH=VALUE\n"... */
} axis;

typedef struct campaign {
	char file[PATH_MAX], base[PATH_MAX], name[128], fault[64], fault_kind[64];
	char detect[256], ctrl[512];
	double detect_within_s, timeout_s, duration_s;
	size_t n_expect;   /* the base's expectations */
	size_t detect_ix;  /* where the detection one goes: after those and any the matrix adds */
	size_t n_axes;
	axis ax[MAX_AXES];
	size_t n_runs;
} campaign;

static int bad(const char *file, const ynode *n, const char *field, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static int bad(const char *file, const ynode *n, const char *field, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fprintf(stderr, "hil campaign: %s", file);
	if (n && n->line > 0)
		fprintf(stderr, ":%d:%d", n->line, n->col);
	fprintf(stderr, ": error: %s%s", field, *field ? ": " : "");
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	return -EINVAL;
}

static const char *scal(const ynode *n)
{
	return n && n->kind == Y_SCALAR && n->value ? n->value : NULL;
}

static int add_val(axis *a, const char *v)
{
	if (a->n == MAX_VALS)
		return -E2BIG;
	if (!(a->v[a->n] = strdup(v)))
		return -ENOMEM;
	a->n++;
	return 0;
}

/* A range {from, to, step} or {from, count[, step]}: its values, printed as
 * %.10g (so 0.1 steps stay 0.1, 0.2, ...). */
static int range_vals(const char *file, const ynode *m, const char *field, axis *a)
{
	const char *fs = scal(ymap_get(m, "from")), *ts = scal(ymap_get(m, "to")),
		   *ss = scal(ymap_get(m, "step")), *cs = scal(ymap_get(m, "count"));
	double from, to = 0, step = 1, count = 0;
	if (!fs || hil_cmd_num(fs, -1e12, 1e12, &from))
		return bad(file, m, field, "a range needs from: NUMBER (and to: with step:, or count:)");
	if (ss && (hil_cmd_num(ss, -1e12, 1e12, &step) || step == 0))
		return bad(file, m, field, "step: a number other than 0, got '%s'", ss);
	if (cs) {
		if (hil_cmd_num(cs, 1, MAX_VALS, &count) || count != floor(count))
			return bad(file, m, field, "count: a whole number 1..%d, got '%s'", MAX_VALS, cs);
	} else {
		if (!ts || hil_cmd_num(ts, -1e12, 1e12, &to))
			return bad(file, m, field, "a range needs to: NUMBER or count: N");
		if ((to - from) / step < -1e-9)
			return bad(file, m, field, "from %g does not reach to %g by step %g", from, to, step);
		count = floor((to - from) / step + 1e-9) + 1;
		if (count > MAX_VALS)
			return bad(file, m, field, "%g values: at most %d an axis", count, MAX_VALS);
	}
	for (int i = 0; i < (int)count; i++) {
		char b[48];
		double v = from + i * step;
		if (fabs(v) < 1e-12 * fmax(1, fabs(step)))
			v = 0;
		snprintf(b, sizeof b, "%.10g", v);
		if (add_val(a, b))
			return bad(file, m, field, "out of memory");
	}
	return 0;
}

/* The hil test --set path of a matrix key ("" for ctrl, the controller). */
static void key_path(const campaign *c, const char *key, char *path, size_t n)
{
	if (!strcmp(key, "seed"))
		snprintf(path, n, "scenario.seed");
	else if (!strcmp(key, "ctrl"))   /* the controller under test: hil test --ctrl (default: the board) */
		path[0] = 0;
	else if (!strncmp(key, "set.", 4) && key[4])
		snprintf(path, n, "%s", key + 4);
	else if (!strncmp(key, "scenario.", 9))
		snprintf(path, n, "%s", key);
	else
		snprintf(path, n, "faults.%s.%s", c->fault, key);
}

/* A value given as a map (kind: [bus.drop, {kind: bus.delay, params.delay_s:
 * 0.15}]): the axis's own key is its value, the others are settings of
 * their own that come with it. */
static int map_value(campaign *c, axis *a, const ynode *m, const char *field)
{
	const char *self = scal(ymap_get(m, a->key));
	if (!self)
		return bad(c->file, m, field, "a value given as a map names its %s: (%s: VALUE, and what comes with it)",
			   a->key, a->key);
	char *ex = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&ex, &len);
	for (size_t i = 0; f && i < m->n; i++) {
		const char *k = scal(m->keys[i]), *v = scal(m->vals[i]);
		if (!k || !strcmp(k, a->key))
			continue;
		char path[192];
		key_path(c, k, path, sizeof path);
		if (!v || !path[0]) {
			fclose(f);
			free(ex);
			return bad(c->file, m->keys[i], field, "'%s': a value (a number or a name) of a --set path", k);
		}
		fprintf(f, "%s=%s\n", path, v);
	}
	if (!f || fclose(f) || add_val(a, self)) {
		free(ex);
		return bad(c->file, m, field, "out of memory, or at most %d values", MAX_VALS);
	}
	a->extra[a->n - 1] = ex;
	return 0;
}

static int read_axis_in(campaign *c, const char *key, const ynode *v, const ynode *at);

/* One matrix key; an axis that fails half way leaves nothing behind. */
static int read_axis(campaign *c, const char *key, const ynode *v, const ynode *at)
{
	int rc = read_axis_in(c, key, v, at);
	if (rc && c->n_axes < MAX_AXES) {
		axis *a = &c->ax[c->n_axes];
		for (size_t j = 0; j < a->n; j++)
			free(a->v[j]), free(a->extra[j]);
		a->n = 0;
	}
	return rc;
}

static int read_axis_in(campaign *c, const char *key, const ynode *v, const ynode *at)
{
	if (c->n_axes == MAX_AXES)
		return bad(c->file, at, "matrix", "at most %d keys", MAX_AXES);
	axis *a = &c->ax[c->n_axes];
	memset(a, 0, sizeof *a);
	char field[128];
	snprintf(field, sizeof field, "matrix.%.100s", key);
	if (strlen(key) >= sizeof a->key || strlen(key) + strlen(c->fault) + 8 >= sizeof a->path)
		return bad(c->file, at, field, "the key is too long");
	snprintf(a->key, sizeof a->key, "%s", key);
	a->line = at ? at->line : 0, a->col = at ? at->col : 0;
	key_path(c, key, a->path, sizeof a->path);
	if (v->kind == Y_SCALAR) {
		if (add_val(a, v->value ? v->value : ""))
			return -ENOMEM;
	} else if (v->kind == Y_SEQ) {
		if (!v->n)
			return bad(c->file, v, field, "an empty list: no run would have a value");
		for (size_t i = 0; i < v->n; i++) {
			const char *s = scal(v->vals[i]);
			if (!s && v->vals[i]->kind == Y_MAP && a->path[0]) {
				if (map_value(c, a, v->vals[i], field))
					return -EINVAL;
				continue;
			}
			if (!s)
				return bad(c->file, v->vals[i], field, "expected values (numbers, names, or maps)");
			if (add_val(a, s))
				return bad(c->file, v->vals[i], field, "at most %d values", MAX_VALS);
		}
	} else if (range_vals(c->file, v, field, a)) {
		return -EINVAL;
	}
	c->n_axes++;
	return 0;
}

static void campaign_free(campaign *c)
{
	for (size_t i = 0; i < c->n_axes; i++)
		for (size_t j = 0; j < c->ax[i].n; j++)
			free(c->ax[i].v[j]), free(c->ax[i].extra[j]);
	c->n_axes = 0;
}

/* The base scenario's facts the campaign needs: the fault's name and kind,
 * the expectations' count, the duration. */
static int read_base(campaign *c, const ynode *at, const ynode *at_fault)
{
	ynode *root = NULL;
	ydiag yd;
	if (ytree_load(c->base, &root, &yd))
		return bad(c->file, at, "campaign.scenario", "%s: %s", c->base, yd.msg[0] ? yd.msg : "cannot read it");
	const ynode *sc = ymap_get(root, "scenario"), *fs = ymap_get(root, "faults"), *es = ymap_get(root, "expect");
	const char *d = sc ? scal(ymap_get(sc, "duration_s")) : NULL;
	c->duration_s = 10;
	if (d)
		hil_cmd_num(d, 0, 1e9, &c->duration_s);
	c->n_expect = es && es->kind == Y_SEQ ? es->n : 0;
	int rc = 0;
	if (!fs || fs->kind != Y_SEQ || !fs->n) {   /* needed only when the matrix aims at it */
		snprintf(c->fault_kind, sizeof c->fault_kind, "(no fault)");
		if (c->fault[0])
			rc = bad(c->file, at_fault ? at_fault : at, "campaign.fault", "%s has no faults", c->base);
	} else {
		const ynode *hit = NULL;
		for (size_t i = 0; i < fs->n && !hit; i++) {
			const char *nm = scal(ymap_get(fs->vals[i], "name"));
			if (!c->fault[0] ? i == 0 : (nm && !strcmp(nm, c->fault)) ||
							 (!nm && atoi(c->fault) == (int)i && isdigit((unsigned char)c->fault[0])))
				hit = fs->vals[i];
		}
		if (!hit) {
			rc = bad(c->file, at_fault ? at_fault : at, "campaign.fault", "%s has no fault named '%s'", c->base,
				 c->fault);
		} else {
			const char *nm = scal(ymap_get(hit, "name")), *k = scal(ymap_get(hit, "kind"));
			if (!nm)   /* its default name follows its kind, which the matrix may vary */
				rc = bad(c->file, at_fault ? at_fault : at, "campaign.fault",
					 "the fault the matrix varies needs a name in %s (name: NAME at line %d)", c->base,
					 hit->line);
			else if (!c->fault[0])
				snprintf(c->fault, sizeof c->fault, "%s", nm);
			snprintf(c->fault_kind, sizeof c->fault_kind, "%s", k ? k : "?");
		}
	}
	ytree_free(root);
	return rc;
}

static int campaign_load(const char *file, campaign *c)
{
	memset(c, 0, sizeof *c);
	snprintf(c->file, sizeof c->file, "%s", file);
	ynode *root = NULL;
	ydiag yd;
	int rc = ytree_load(file, &root, &yd);
	if (rc) {
		if (yd.line > 0)
			fprintf(stderr, "hil campaign: %s:%d:%d: error: %s\n", file, yd.line, yd.col, yd.msg);
		else
			fprintf(stderr, "hil campaign: %s: %s\n", file, yd.msg[0] ? yd.msg : strerror(-rc));
		return -EINVAL;
	}
	const ynode *cm = root ? ymap_get(root, "campaign") : NULL, *mx = root ? ymap_get(root, "matrix") : NULL;
	rc = -EINVAL;
	if (!root || root->kind != Y_MAP) {
		bad(file, root, "", "expected a map with campaign and matrix");
		goto out;
	}
	for (size_t i = 0; i < root->n; i++) {
		const char *k = scal(root->keys[i]);
		if (!k || (strcmp(k, "campaign") && strcmp(k, "matrix"))) {
			bad(file, root->keys[i], k ? k : "?", "unknown key (campaign, matrix)");
			goto out;
		}
	}
	if (!cm || cm->kind != Y_MAP) {
		bad(file, root, "campaign", "missing: a map with scenario (and name, fault, detect, timeout_s)");
		goto out;
	}
	static const char *const keys[] = {"name", "scenario", "fault", "detect", "detect_within_s", "timeout_s",
					   "ctrl", NULL};
	for (size_t i = 0; i < cm->n; i++) {
		const char *k = scal(cm->keys[i]);
		int ok = 0;
		for (size_t j = 0; keys[j] && k; j++)
			ok |= !strcmp(k, keys[j]);
		if (!ok) {
			bad(file, cm->keys[i], "campaign", "unknown key '%s' (name, scenario, fault, detect, "
							   "detect_within_s, timeout_s, ctrl)", k ? k : "?");
			goto out;
		}
	}
	const char *base = scal(ymap_get(cm, "scenario"));
	if (!base) {
		bad(file, cm, "campaign.scenario", "missing: the base scenario file");
		goto out;
	}
	char dir[PATH_MAX];
	snprintf(dir, sizeof dir, "%s", file);
	char *sl = strrchr(dir, '/');
	if (base[0] == '/' || !sl) {
		snprintf(c->base, sizeof c->base, "%s", base);
	} else {
		*sl = 0;
		if (strlen(dir) + strlen(base) + 2 > sizeof c->base) {
			bad(file, cm, "campaign.scenario", "the path is too long");
			goto out;
		}
		memcpy(c->base, dir, strlen(dir));
		c->base[strlen(dir)] = '/';
		memcpy(c->base + strlen(dir) + 1, base, strlen(base) + 1);
	}
	const char *nm = scal(ymap_get(cm, "name"));
	if (nm) {
		snprintf(c->name, sizeof c->name, "%s", nm);
	} else {
		const char *b = strrchr(file, '/') ? strrchr(file, '/') + 1 : file;
		snprintf(c->name, sizeof c->name, "%.*s", (int)strcspn(b, "."), b);
	}
	if (strspn(c->name, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != strlen(c->name) ||
	    !c->name[0]) {
		bad(file, ymap_get(cm, "name"), "campaign.name", "letters, digits, _ and -, got '%s'", c->name);
		goto out;
	}
	const char *fa = scal(ymap_get(cm, "fault")), *de = scal(ymap_get(cm, "detect")),
		   *ct = scal(ymap_get(cm, "ctrl"));
	if ((fa && strlen(fa) >= sizeof c->fault) || (de && strlen(de) >= sizeof c->detect) ||
	    (ct && strlen(ct) >= sizeof c->ctrl) || (nm && strlen(nm) >= sizeof c->name)) {
		const char *k = fa && strlen(fa) >= sizeof c->fault ? "fault" : de && strlen(de) >= sizeof c->detect ? "detect"
				: ct && strlen(ct) >= sizeof c->ctrl ? "ctrl" : "name";
		char fld[32];
		snprintf(fld, sizeof fld, "campaign.%s", k);
		bad(file, ymap_get(cm, k), fld, "too long");
		goto out;
	}
	if (fa)
		snprintf(c->fault, sizeof c->fault, "%s", fa);
	snprintf(c->detect, sizeof c->detect, "%s", de ? de : "CtrlHeartbeat.Ctrl_State == SAFE");
	if (ct)
		snprintf(c->ctrl, sizeof c->ctrl, "%s", ct);
	c->detect_within_s = 1, c->timeout_s = 300;
	const ynode *dw = ymap_get(cm, "detect_within_s"), *to = ymap_get(cm, "timeout_s");
	if (dw && (!scal(dw) || hil_cmd_num(scal(dw), 0, 86400, &c->detect_within_s))) {
		bad(file, dw, "campaign.detect_within_s", "seconds, 0..86400");
		goto out;
	}
	if (to && (!scal(to) || hil_cmd_num(scal(to), 1, 1e6, &c->timeout_s))) {
		bad(file, to, "campaign.timeout_s", "seconds, 1..1e6");
		goto out;
	}
	if (read_base(c, ymap_get(cm, "scenario"), ymap_get(cm, "fault")))
		goto out;
	if (mx && mx->kind != Y_MAP) {
		bad(file, mx, "matrix", "expected a map: KEY: [values] or KEY: {from, to, step}");
		goto out;
	}
	for (size_t i = 0; mx && i < mx->n; i++) {
		const char *k = scal(mx->keys[i]);
		if (!k) {
			bad(file, mx->keys[i], "matrix", "a key is a name");
			goto out;
		}
		if (!strcmp(k, "params") && mx->vals[i]->kind == Y_MAP) {   /* params: {NAME: values} */
			const ynode *pm = mx->vals[i];
			for (size_t j = 0; j < pm->n; j++) {
				char key[96];
				snprintf(key, sizeof key, "params.%s", scal(pm->keys[j]) ? scal(pm->keys[j]) : "?");
				if (read_axis(c, key, pm->vals[j], pm->keys[j]))
					goto out;
			}
			continue;
		}
		if (read_axis(c, k, mx->vals[i], mx->keys[i]))
			goto out;
	}
	for (size_t i = 0; i < c->n_axes; i++)
		if (!c->fault[0] && !strncmp(c->ax[i].path, "faults..", 8)) {
			bad(file, mx, "matrix", "'%s' varies a fault, and %s has none", c->ax[i].key, c->base);
			goto out;
		}
	if (!c->fault[0] && c->detect[0] && ymap_get(cm, "detect")) {
		bad(file, ymap_get(cm, "detect"), "campaign.detect", "%s has no fault to detect", c->base);
		goto out;
	}
	if (!c->fault[0])
		c->detect[0] = 0;
	for (size_t i = 0; i < c->n_axes; i++)   /* a duration the matrix sets: its longest for the estimate */
		if (!strcmp(c->ax[i].path, "scenario.duration_s"))
			for (size_t j = 0; j < c->ax[i].n; j++)
				if (j == 0 || atof(c->ax[i].v[j]) > c->duration_s)
					c->duration_s = atof(c->ax[i].v[j]);
	c->detect_ix = c->n_expect;
	for (size_t i = 0; i < c->n_axes; i++) {
		unsigned long ix;
		char tail;
		if (sscanf(c->ax[i].path, "expect.%lu%c", &ix, &tail) == 2 && tail == '.' && ix + 1 > c->detect_ix)
			c->detect_ix = ix + 1;
	}
	size_t worst = 64 + strlen(c->detect) + strlen(c->fault);   /* the detect settings */
	for (size_t i = 0; i < c->n_axes; i++) {
		size_t l = 0;
		for (size_t j = 0; j < c->ax[i].n; j++) {
			size_t lj = strlen(c->ax[i].v[j]) + (c->ax[i].extra[j] ? strlen(c->ax[i].extra[j]) + 8 : 0);
			l = lj > l ? lj : l;
		}
		worst += strlen(c->ax[i].path) + l + 2;
	}
	if (worst >= RUN_BUF) {
		bad(file, mx, "matrix", "a run's settings would take %zu bytes, more than %d: shorter values", worst,
		    RUN_BUF);
		goto out;
	}
	c->n_runs = 1;
	for (size_t i = 0; i < c->n_axes; i++) {
		c->n_runs *= c->ax[i].n;
		if (c->n_runs > 1000000) {
			bad(file, mx, "matrix", "more than a million runs");
			goto out;
		}
	}
	rc = 0;
out:
	ytree_free(root);
	if (rc)
		campaign_free(c);
	return rc;
}

/* Run k's value of each axis (mixed radix, the last axis fastest). */
static void run_point(const campaign *c, size_t k, size_t *ix)
{
	for (size_t i = c->n_axes; i-- > 0;) {
		ix[i] = k % c->ax[i].n;
		k /= c->ax[i].n;
	}
}

/* The hil test arguments of run k (argv from [0]), NULL-terminated. */
static size_t run_argv(const campaign *c, size_t k, const char *hil, const char *outk, char **av, size_t max,
		       char *buf, size_t bufn)
{
	size_t n = 0, used = 0;
	size_t ix[MAX_AXES];
	run_point(c, k, ix);
	av[n++] = (char *)hil;
	av[n++] = "test";
	av[n++] = (char *)c->base;
	av[n++] = "--out";
	av[n++] = (char *)outk;
	av[n++] = "--quiet";
	if (c->ctrl[0]) {
		av[n++] = "--ctrl";
		av[n++] = (char *)c->ctrl;
	}
	for (size_t i = 0; i < c->n_axes && n + 3 < max; i++) {
		if (!c->ax[i].path[0]) {   /* ctrl */
			if (strcmp(c->ax[i].v[ix[i]], "default")) {
				av[n++] = "--ctrl";
				av[n++] = c->ax[i].v[ix[i]];
			}
			continue;
		}
		int w = snprintf(buf + used, bufn - used, "%s=%s", c->ax[i].path, c->ax[i].v[ix[i]]);
		if (w < 0 || (size_t)w >= bufn - used)
			break;
		av[n++] = "--set";
		av[n++] = buf + used;
		used += (size_t)w + 1;
		for (const char *e = c->ax[i].extra[ix[i]]; e && *e && n + 3 < max;) {   /* what comes with it */
			size_t l = strcspn(e, "\n");
			if (l + 1 >= bufn - used)
				break;
			memcpy(buf + used, e, l);
			buf[used + l] = 0;
			av[n++] = "--set";
			av[n++] = buf + used;
			used += l + 1;
			e += l + (e[l] == '\n');
		}
	}
	if (c->detect[0]) {
		const char *keys[] = {"name", "within_s", "after", "that"};
		char wv[32];
		snprintf(wv, sizeof wv, "%g", c->detect_within_s);
		const char *vals[] = {"detected", wv, c->fault, c->detect};
		for (int j = 0; j < 4 && n + 3 < max; j++) {
			int w = snprintf(buf + used, bufn - used, "expect.%zu.%s=%s", c->detect_ix, keys[j], vals[j]);
			if (w < 0 || (size_t)w >= bufn - used)
				break;
			av[n++] = "--set";
			av[n++] = buf + used;
			used += (size_t)w + 1;
		}
	}
	av[n] = NULL;
	return n;
}

static const char *self_exe(void);

/* Every value of every axis, the others at their first, read and bound
 * against the robot as hil test --check does: a campaign whose matrix names
 * a fault kind, a message or a parameter the scenario cannot take is refused
 * here, at its line, not in each of its runs on a cluster. */
static int check_matrix(const campaign *c)
{
	int bad_n = 0;
	for (size_t i = 0; i < c->n_axes; i++)
		for (size_t j = 0; j < c->ax[i].n && bad_n < 5; j++) {
			/* the run whose axis i is at value j, the others at 0 */
			size_t k = 0;
			for (size_t a = 0; a < c->n_axes; a++)
				k = k * c->ax[a].n + (a == i ? j : 0);
			char *av[100], buf[RUN_BUF];
			size_t n = run_argv(c, k, self_exe(), "/nonexistent", av, 96, buf, sizeof buf);
			av[n++] = "--check", av[n] = NULL;
			int pfd[2];
			if (pipe(pfd))
				return -errno;
			pid_t pid = fork();
			if (pid == 0) {
				int nul = open("/dev/null", O_RDWR);
				dup2(nul, 0), dup2(nul, 1), dup2(pfd[1], 2);
				close(pfd[0]);
				execv(av[0], av);
				_exit(127);
			}
			close(pfd[1]);
			char msg[2048];
			size_t m = 0;
			ssize_t r;
			while (pid > 0 && (r = read(pfd[0], msg + m, sizeof msg - 1 - m)) > 0)
				m += (size_t)r;
			close(pfd[0]);
			msg[m] = 0;
			int st = 0;
			if (pid < 0 || waitpid(pid, &st, 0) < 0)
				return -errno;
			if (WIFEXITED(st) && WEXITSTATUS(st) == 0)
				continue;
			char *e = strstr(msg, "error: ");
			char *nl = e ? strchr(e, '\n') : NULL;
			if (nl)
				*nl = 0;
			static char last[2048];
			if (!bad_n || strcmp(last, e ? e + 7 : msg))   /* one line a cause */
				fprintf(stderr, "hil campaign: %s:%d:%d: error: matrix.%s: %s: %s\n", c->file, c->ax[i].line,
					c->ax[i].col, c->ax[i].key, c->ax[i].v[j], e ? e + 7 : msg);
			snprintf(last, sizeof last, "%s", e ? e + 7 : msg);
			bad_n++;
		}
	return bad_n ? -EINVAL : 0;
}

static int mkdirs(const char *p)
{
	char b[PATH_MAX];
	snprintf(b, sizeof b, "%s", p);
	for (char *s = b + 1; *s; s++)
		if (*s == '/') {
			*s = 0;
			if (mkdir(b, 0755) && errno != EEXIST)
				return -errno;
			*s = '/';
		}
	return mkdir(b, 0755) && errno != EEXIST ? -errno : 0;
}

/* s as one word of a POSIX shell: in single quotes, a quote as '\'' */
static const char *shq(const char *s, char *b, size_t n)
{
	size_t o = 0;
	if (n < 3)
		return "''";
	b[o++] = '\'';
	for (; *s && o + 6 < n; s++) {
		if (*s == '\'') {
			memcpy(b + o, "'\\''", 4);
			o += 4;
		} else {
			b[o++] = *s;
		}
	}
	b[o++] = '\'';
	b[o] = 0;
	return b;
}

static double mono_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *self_exe(void)
{
	static char p[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", p, sizeof p - 1);
	if (n <= 0)
		return "hil";
	p[n] = 0;
	return p;
}

static void default_out(const campaign *c, const char *out, char *dir, size_t n)
{
	if (out)
		snprintf(dir, n, "%s", out);
	else
		snprintf(dir, n, "out/campaign/%s", c->name);
}

static cJSON *read_json(const char *path);

/* What the runs' numbers stand for: the axes, their values, the detection,
 * the controller and the base scenario's bytes (FNV-1a, as hex). */
static void plan_hash(const campaign *c, char out[17])
{
	uint64_t h = 1469598103934665603ull;
#define MIX(p, n)                                                   \
	do {                                                        \
		const unsigned char *q_ = (const unsigned char *)(p); \
		for (size_t i_ = 0; i_ < (n); i_++)                 \
			h = (h ^ q_[i_]) * 1099511628211ull;        \
		h = (h ^ 0xff) * 1099511628211ull;                  \
	} while (0)
	MIX(c->fault, strlen(c->fault));
	MIX(c->detect, strlen(c->detect));
	MIX(c->ctrl, strlen(c->ctrl));
	char w[32];
	snprintf(w, sizeof w, "%g", c->detect_within_s);
	MIX(w, strlen(w));
	for (size_t i = 0; i < c->n_axes; i++) {
		MIX(c->ax[i].path, strlen(c->ax[i].path));
		MIX(c->ax[i].key, strlen(c->ax[i].key));
		for (size_t j = 0; j < c->ax[i].n; j++) {
			MIX(c->ax[i].v[j], strlen(c->ax[i].v[j]));
			if (c->ax[i].extra[j])
				MIX(c->ax[i].extra[j], strlen(c->ax[i].extra[j]));
		}
	}
	FILE *f = fopen(c->base, "rb");
	char b[4096];
	size_t n;
	while (f && (n = fread(b, 1, sizeof b, f)) > 0)
		MIX(b, n);
	if (f)
		fclose(f);
#undef MIX
	snprintf(out, 17, "%016llx", (unsigned long long)h);
}

/* Runs already in DIR must be of this plan: the same numbers, the same points. */
static int same_plan(const campaign *c, const char *dir)
{
	char p[PATH_MAX + 32], h[17];
	snprintf(p, sizeof p, "%s/campaign.json", dir);
	cJSON *j = read_json(p);
	if (!j)
		return 1;
	const char *old = cJSON_GetStringValue(cJSON_GetObjectItem(j, "plan_hash"));
	plan_hash(c, h);
	int same = old && !strcmp(old, h);
	cJSON_Delete(j);
	if (!same)
		fprintf(stderr, "hil campaign: %s holds the runs of another plan (the matrix, the detection, the controller "
				"or the base scenario changed since): give a new --out, or remove it\n", dir);
	return same;
}

/* The plan as the runs' engines and collect read it: DIR/campaign.json. */
static int write_plan(const campaign *c, const char *dir)
{
	char p[PATH_MAX + 32], tmp[PATH_MAX + 64];
	snprintf(p, sizeof p, "%s/campaign.json", dir);
	snprintf(tmp, sizeof tmp, "%s.%ld.tmp", p, (long)getpid());   /* engines write it side by side */
	cJSON *j = cJSON_CreateObject();
	cJSON_AddStringToObject(j, "name", c->name);
	char abs[PATH_MAX];
	cJSON_AddStringToObject(j, "file", realpath(c->file, abs) ? abs : c->file);
	cJSON_AddStringToObject(j, "scenario", realpath(c->base, abs) ? abs : c->base);
	cJSON_AddStringToObject(j, "fault", c->fault);
	cJSON_AddStringToObject(j, "fault_kind", c->fault_kind);
	cJSON_AddStringToObject(j, "detect", c->detect);
	cJSON_AddNumberToObject(j, "detect_within_s", c->detect_within_s);
	cJSON_AddNumberToObject(j, "runs", (double)c->n_runs);
	char h[17];
	plan_hash(c, h);
	cJSON_AddStringToObject(j, "plan_hash", h);
	cJSON *ax = cJSON_AddArrayToObject(j, "axes");
	for (size_t i = 0; i < c->n_axes; i++) {
		cJSON *a = cJSON_CreateObject();
		cJSON_AddStringToObject(a, "key", c->ax[i].key);
		cJSON_AddStringToObject(a, "set", c->ax[i].path);
		cJSON *v = cJSON_AddArrayToObject(a, "values");
		for (size_t k = 0; k < c->ax[i].n; k++)
			cJSON_AddItemToArray(v, cJSON_CreateString(c->ax[i].v[k]));
		cJSON_AddItemToArray(ax, a);
	}
	char *s = cJSON_Print(j);
	cJSON_Delete(j);
	FILE *f = s ? fopen(tmp, "w") : NULL;
	int ok = f && fputs(s, f) >= 0 && fputc('\n', f) != EOF;
	ok &= f && fclose(f) == 0;
	free(s);
	if (!ok || rename(tmp, p)) {
		fprintf(stderr, "hil campaign: %s: %s\n", p, strerror(errno));
		return -EIO;
	}
	return 0;
}

static int result_path(const char *dir, size_t k, char *p, size_t n)
{
	return snprintf(p, n, "%s/runs/%zu/result.json", dir, k) >= (int)n ? -ENAMETOOLONG : 0;
}

/* Done: a result.json that parses and says how the run ended. */
static int run_done(const char *dir, size_t k)
{
	char p[PATH_MAX + 64];
	if (result_path(dir, k, p, sizeof p))
		return 0;
	cJSON *j = read_json(p);
	const char *st = j ? cJSON_GetStringValue(cJSON_GetObjectItem(j, "status")) : NULL;
	static const char *const fin[] = {"pass", "fail", "timeout", "crashed", "bad_input", "error"};
	int ok = 0;
	for (size_t i = 0; st && i < sizeof fin / sizeof fin[0]; i++)
		ok |= !strcmp(st, fin[i]);
	cJSON_Delete(j);
	return ok;
}

/* A run's end, written last (a campaign killed before it reruns the run). */
static void write_result(const char *dir, size_t k, const char *status, int code, double wall_s)
{
	char p[PATH_MAX + 64], tmp[PATH_MAX + 96];
	if (result_path(dir, k, p, sizeof p))
		return;
	snprintf(tmp, sizeof tmp, "%s.%ld.tmp", p, (long)getpid());
	FILE *f = fopen(tmp, "w");
	if (!f)
		return;
	fprintf(f, "{\"run\": %zu, \"status\": \"%s\", \"code\": %d, \"wall_s\": %.3f}\n", k, status, code, wall_s);
	if (fclose(f) == 0)
		rename(tmp, p);
}

typedef struct child {
	pid_t pid;
	size_t k;
	double t0;
	int killed;
} child;

static pid_t start_run(const campaign *c, const char *dir, size_t k)
{
	char outk[PATH_MAX + 32], err[PATH_MAX + 48];
	snprintf(outk, sizeof outk, "%s/runs/%zu", dir, k);
	if (mkdirs(outk))
		return -1;
	unlink(strcat(strcpy(err, outk), "/result.json"));
	unlink(strcat(strcpy(err, outk), "/verdict.json"));   /* never a former attempt's */
	snprintf(err, sizeof err, "%s/stderr.txt", outk);
	char *av[96], buf[RUN_BUF];
	run_argv(c, k, self_exe(), outk, av, sizeof av / sizeof av[0], buf, sizeof buf);
	pid_t pid = fork();
	if (pid == 0) {
		setpgid(0, 0);   /* the run and its board: one group, killed together */
		prctl(PR_SET_PDEATHSIG, SIGKILL);   /* and with the campaign, however it ends */
		int fd = open(err, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
		int nul = open("/dev/null", O_RDWR | O_CLOEXEC);
		if (fd >= 0)
			dup2(fd, 2);
		if (nul >= 0)
			dup2(nul, 1), dup2(nul, 0);
		execv(av[0], av);
		_exit(127);
	}
	if (pid > 0)
		setpgid(pid, pid);
	return pid;
}

static volatile sig_atomic_t g_stop;
static void on_sig(int s)
{
	(void)s;
	g_stop = 1;
}

/* Runs [a, b] not done yet, jobs at a time.  The count that did not pass. */
static int run_range(const campaign *c, const char *dir, size_t a, size_t b, int jobs, int quiet)
{
	child ch[64];
	int nch = 0;
	size_t next = a, todo = 0, finished = 0, notok = 0;
	for (size_t k = a; k <= b; k++)
		todo += !run_done(dir, k);
	if (!quiet)
		fprintf(stderr, "hil campaign: %s: %zu of runs %zu-%zu to run (%zu done before), %d at a time -> %s\n",
			c->name, todo, a, b, (b - a + 1) - todo, jobs, dir);
	struct sigaction sa = {.sa_handler = on_sig}, old_int, old_term, old_hup, old_quit;
	sigaction(SIGINT, &sa, &old_int);
	sigaction(SIGTERM, &sa, &old_term);
	sigaction(SIGHUP, &sa, &old_hup);
	sigaction(SIGQUIT, &sa, &old_quit);
	double t_start = mono_s(), next_line = t_start + 2;
	while ((next <= b || nch) && !g_stop) {
		while (nch < jobs && next <= b && !g_stop) {
			size_t k = next++;
			if (run_done(dir, k))
				continue;
			pid_t pid = start_run(c, dir, k);
			if (pid < 0) {   /* not recorded: the next run of the campaign tries it again */
				fprintf(stderr, "hil campaign: run %zu could not start: %s\n", k, strerror(errno));
				notok++, finished++;
				continue;
			}
			ch[nch++] = (child){.pid = pid, .k = k, .t0 = mono_s()};
		}
		int st;
		pid_t w = waitpid(-1, &st, WNOHANG);
		if (w > 0) {
			for (int i = 0; i < nch; i++) {
				if (ch[i].pid != w)
					continue;
				double wall = mono_s() - ch[i].t0;
				const char *status;
				int code;
				if (ch[i].killed)
					status = "timeout", code = (int)c->timeout_s;
				else if (WIFSIGNALED(st))
					status = "crashed", code = WTERMSIG(st);
				else
					code = WEXITSTATUS(st),
					status = code == 0 ? "pass" : code == 1 ? "fail" : code == 2 ? "bad_input" : "error";
				kill(-w, SIGKILL);   /* what it left behind (a board) */
				if (g_stop && !ch[i].killed) {   /* ended by the campaign's own stop: not its result */
					ch[i] = ch[--nch];
					break;
				}
				write_result(dir, ch[i].k, status, code, wall);
				notok += strcmp(status, "pass") != 0;
				finished++;
				ch[i] = ch[--nch];
				break;
			}
			continue;
		}
		double now = mono_s();
		for (int i = 0; i < nch; i++)
			if (!ch[i].killed && now - ch[i].t0 > c->timeout_s) {
				kill(-ch[i].pid, SIGKILL);
				ch[i].killed = 1;
			}
		if (!quiet && now >= next_line) {
			next_line = now + 2;
			double rate = finished / fmax(1e-9, now - t_start);
			fprintf(stderr, "hil campaign: %zu of %zu runs, %zu not passed, %.1f runs/min, %.0f s to go\n",
				finished, todo, notok, 60 * rate, rate > 0 ? (double)(todo - finished) / rate : NAN);
		}
		struct timespec ts = {0, 5000000};
		nanosleep(&ts, NULL);
	}
	if (g_stop) {   /* interrupted: the runs under way are killed, not recorded */
		for (int i = 0; i < nch; i++)
			kill(-ch[i].pid, SIGKILL);
		for (int i = 0; i < nch; i++)
			waitpid(ch[i].pid, NULL, 0);
		fprintf(stderr, "hil campaign: interrupted: %zu of %zu runs done; run it again to go on\n", finished,
			todo);
	}
	sigaction(SIGINT, &old_int, NULL);
	sigaction(SIGTERM, &old_term, NULL);
	sigaction(SIGHUP, &old_hup, NULL);
	sigaction(SIGQUIT, &old_quit, NULL);
	double wall = mono_s() - t_start;
	if (!quiet && finished)
		fprintf(stderr, "hil campaign: %zu runs in %.1f s (%.1f runs/min), %zu not passed\n", finished, wall,
			60 * finished / fmax(wall, 1e-9), notok);
	return g_stop ? -EINTR : (int)notok;
}

/* ------------------------------------------------------------- collect */

static cJSON *read_json(const char *path)
{
	FILE *f = fopen(path, "r");
	if (!f)
		return NULL;
	char *b = NULL;
	size_t n = 0, cap = 0;
	char tmp[8192];
	size_t r;
	while ((r = fread(tmp, 1, sizeof tmp, f)) > 0) {
		if (n + r + 1 > cap) {
			cap = 2 * (n + r + 1);
			char *nb = realloc(b, cap);
			if (!nb) {
				free(b);
				fclose(f);
				return NULL;
			}
			b = nb;
		}
		memcpy(b + n, tmp, r);
		n += r;
	}
	fclose(f);
	if (!b)
		return NULL;
	b[n] = 0;
	cJSON *j = cJSON_Parse(b);
	free(b);
	return j;
}

static const char *or_(const char *s, const char *d)
{
	return s ? s : d;
}

static int dcmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static double pct(const double *v, size_t n, double p)
{
	if (!n)
		return NAN;
	double r = p * (double)(n - 1);
	size_t i = (size_t)floor(r);
	return i + 1 < n ? v[i] + (r - (double)i) * (v[i + 1] - v[i]) : v[n - 1];
}

static void xml_str(FILE *f, const char *s)
{
	for (; *s; s++)
		switch (*s) {
		case '<': fputs("&lt;", f); break;
		case '>': fputs("&gt;", f); break;
		case '&': fputs("&amp;", f); break;
		case '"': fputs("&quot;", f); break;
		default: fputc(*s, f);
		}
}

typedef struct group {
	char name[96];
	size_t runs, judged, detected, passed;
	double *lat;
	size_t n_lat;
} group;

static int svg_bars(const char *path, const group *g, size_t ng, double within_s)
{
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	int w = 140 + 110 * (int)ng, h = 360;
	double top = within_s > 0 ? within_s : 1;
	for (size_t i = 0; i < ng; i++)
		for (size_t j = 0; j < g[i].n_lat; j++)
			top = fmax(top, g[i].lat[j]);
	fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" "
		   "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n", w, h);
	fprintf(f, "<text x=\"%d\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">detection latency by fault "
		   "kind (p50 bar, p95 and max ticks; detected / runs below)</text>\n", w / 2);
	double y0 = 300, y1 = 40;
	fprintf(f, "<line x1=\"80\" y1=\"%g\" x2=\"%d\" y2=\"%g\" stroke=\"black\"/>\n", y0, w - 20, y0);
	fprintf(f, "<line x1=\"80\" y1=\"%g\" x2=\"80\" y2=\"%g\" stroke=\"black\"/>\n", y0, y1);
	for (int t = 0; t <= 4; t++) {
		double v = top * t / 4, y = y0 - (y0 - y1) * t / 4;
		fprintf(f, "<text x=\"74\" y=\"%g\" text-anchor=\"end\">%.0f ms</text>\n", y + 4, 1e3 * v);
		fprintf(f, "<line x1=\"80\" y1=\"%g\" x2=\"%d\" y2=\"%g\" stroke=\"#ddd\"/>\n", y, w - 20, y);
	}
	for (size_t i = 0; i < ng; i++) {
		double x = 110 + 110 * (double)i;
		if (g[i].n_lat) {
			double p50 = pct(g[i].lat, g[i].n_lat, 0.5), p95 = pct(g[i].lat, g[i].n_lat, 0.95),
			       mx = g[i].lat[g[i].n_lat - 1];
			double yb = y0 - (y0 - y1) * p50 / top;
			fprintf(f, "<rect x=\"%g\" y=\"%g\" width=\"50\" height=\"%g\" fill=\"#4a7ebb\"/>\n", x, yb, y0 - yb);
			double y95 = y0 - (y0 - y1) * p95 / top, ym = y0 - (y0 - y1) * mx / top;
			fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"#d04040\" stroke-width=\"2\"/>\n", x,
				y95, x + 50, y95);
			fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\" stroke-dasharray=\"3,2\"/>\n",
				x, ym, x + 50, ym);
		}
		fprintf(f, "<text x=\"%g\" y=\"318\" text-anchor=\"middle\">", x + 25);
		xml_str(f, g[i].name);
		fprintf(f, "</text>\n<text x=\"%g\" y=\"336\" text-anchor=\"middle\">%zu / %zu</text>\n", x + 25,
			g[i].detected, g[i].judged);
	}
	fprintf(f, "</svg>\n");
	return fclose(f) ? -errno : 0;
}

/* Pass/fail over the matrix: rows the first axis, columns the second, each
 * cell the share of its runs that passed (green) or not (red), grey when
 * none has finished. */
static int svg_matrix(const char *path, cJSON *axes, const int *status, size_t n_runs)
{
	int na = cJSON_GetArraySize(axes);
	cJSON *a0 = na > 0 ? cJSON_GetArrayItem(axes, 0) : NULL, *a1 = na > 1 ? cJSON_GetArrayItem(axes, 1) : NULL;
	int nr = a0 ? cJSON_GetArraySize(cJSON_GetObjectItem(a0, "values")) : 1;
	int nc = a1 ? cJSON_GetArraySize(cJSON_GetObjectItem(a1, "values")) : 1;
	size_t inner = n_runs / (size_t)(nr * nc);
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	int cw = 70, chh = 28, x0 = 180, y0 = 70;
	fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" "
		   "font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
		x0 + cw * nc + 20, y0 + chh * nr + 30);
	fprintf(f, "<text x=\"10\" y=\"20\" font-size=\"14\">pass / fail over the matrix: ");
	xml_str(f, a0 ? cJSON_GetObjectItem(a0, "key")->valuestring : "(one run)");
	if (a1) {
		fputs(" (rows) x ", f);
		xml_str(f, cJSON_GetObjectItem(a1, "key")->valuestring);
		fputs(" (columns)", f);
	}
	fprintf(f, "; %zu run(s) a cell</text>\n", inner);
	for (int c = 0; c < nc && a1; c++) {
		fprintf(f, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">", x0 + cw * c + cw / 2, y0 - 8);
		xml_str(f, cJSON_GetArrayItem(cJSON_GetObjectItem(a1, "values"), c)->valuestring);
		fputs("</text>\n", f);
	}
	for (int r = 0; r < nr; r++) {
		fprintf(f, "<text x=\"%d\" y=\"%d\" text-anchor=\"end\">", x0 - 6, y0 + chh * r + chh / 2 + 4);
		xml_str(f, a0 ? cJSON_GetArrayItem(cJSON_GetObjectItem(a0, "values"), r)->valuestring : "");
		fputs("</text>\n", f);
		for (int c = 0; c < nc; c++) {
			size_t pass = 0, done = 0;
			for (size_t q = 0; q < inner; q++) {
				size_t k = ((size_t)r * (size_t)nc + (size_t)c) * inner + q;
				if (k < n_runs && status[k] >= 0)
					done++, pass += status[k] == 1;
			}
			char col[16] = "#cccccc";
			if (done) {
				double s = (double)pass / (double)done;
				snprintf(col, sizeof col, "#%02x%02x50", (int)(220 * (1 - s)) + 30, (int)(190 * s) + 40);
			}
			fprintf(f, "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"%s\" stroke=\"white\"/>\n",
				x0 + cw * c, y0 + chh * r, cw, chh, col);
			fprintf(f, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\" fill=\"white\">%zu/%zu</text>\n",
				x0 + cw * c + cw / 2, y0 + chh * r + chh / 2 + 4, pass, done);
		}
	}
	fprintf(f, "</svg>\n");
	return fclose(f) ? -errno : 0;
}

/* campaign.json as collect needs it (another engine, or a hand, wrote it):
 * a name, 1..1e6 runs, at most MAX_AXES axes of a string key and a
 * non-empty list of string values whose counts multiply to the runs. */
static int check_plan(const char *path, const cJSON *plan)
{
	const char *why = NULL;
	char b[160];
	const cJSON *runs = cJSON_GetObjectItem(plan, "runs"), *axes = cJSON_GetObjectItem(plan, "axes");
	if (!cJSON_IsObject(plan))
		why = "not an object";
	else if (!cJSON_IsString(cJSON_GetObjectItem(plan, "name")))
		why = "name: not a string";
	else if (!cJSON_IsNumber(runs) || !(runs->valuedouble >= 1 && runs->valuedouble <= 1e6) ||
		 runs->valuedouble != floor(runs->valuedouble))
		why = "runs: not a whole number 1..1000000";
	else if (!cJSON_IsArray(axes) || cJSON_GetArraySize(axes) > MAX_AXES)
		why = "axes: not a list of at most 12";
	double prod = 1;
	for (int i = 0; !why && i < cJSON_GetArraySize(axes); i++) {
		const cJSON *a = cJSON_GetArrayItem(axes, i), *v = cJSON_GetObjectItem(a, "values");
		int nv = cJSON_IsArray(v) ? cJSON_GetArraySize(v) : 0;
		if (!cJSON_IsString(cJSON_GetObjectItem(a, "key")) || nv < 1 || nv > MAX_VALS) {
			snprintf(b, sizeof b, "axes[%d]: a string key and 1..%d values", i, MAX_VALS);
			why = b;
		}
		for (int j = 0; !why && j < nv; j++)
			if (!cJSON_IsString(cJSON_GetArrayItem(v, j))) {
				snprintf(b, sizeof b, "axes[%d].values[%d]: not a string", i, j);
				why = b;
			}
		prod *= nv;
	}
	if (!why && prod != runs->valuedouble) {
		snprintf(b, sizeof b, "runs: %g, but the axes make %g", runs->valuedouble, prod);
		why = b;
	}
	if (why)
		fprintf(stderr, "hil campaign collect: %s: %s\n", path, why);
	return why ? -EINVAL : 0;
}

static int collect(const char *dir, int quiet)
{
	char p[PATH_MAX + 64];
	snprintf(p, sizeof p, "%s/campaign.json", dir);
	cJSON *plan = read_json(p);
	if (!plan) {
		fprintf(stderr, "hil campaign collect: %s: no campaign here (campaign.json missing or unreadable)\n", dir);
		return HIL_EXIT_BADINPUT;
	}
	if (check_plan(p, plan)) {
		cJSON_Delete(plan);
		return HIL_EXIT_BADINPUT;
	}
	size_t n_runs = (size_t)cJSON_GetNumberValue(cJSON_GetObjectItem(plan, "runs"));
	cJSON *axes = cJSON_GetObjectItem(plan, "axes");
	int na = cJSON_GetArraySize(axes);
	const char *fault_kind = cJSON_GetStringValue(cJSON_GetObjectItem(plan, "fault_kind"));
	int kind_axis = -1;
	for (int i = 0; i < na; i++)
		if (!strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetArrayItem(axes, i), "key")), "kind"))
			kind_axis = i;
	int *status = malloc((n_runs + 1) * sizeof *status);   /* -1 missing, 1 pass, 0 not */
	group g[MAX_VALS];
	size_t ng = 0;
	memset(g, 0, sizeof g);
	cJSON *rep = cJSON_CreateObject(), *rows = cJSON_CreateArray();
	cJSON_AddStringToObject(rep, "campaign", cJSON_GetStringValue(cJSON_GetObjectItem(plan, "name")));
	cJSON_AddNumberToObject(rep, "runs", (double)n_runs);
	size_t counts[8] = {0};
	/* a run's status: hil test's exit (pass, fail, bad_input), "invalid"
	 * when it failed because the run itself was not valid (a controller that
	 * died, deadlines missed), or what the campaign saw (timeout, crashed) */
	static const char *const cname[] = {"pass", "fail", "invalid", "timeout", "crashed", "bad_input", "error",
					    "missing"};
	enum { N_ST = 8, ST_MISSING = 7 };
	FILE *junit = NULL;
	snprintf(p, sizeof p, "%s/junit.xml", dir);
	junit = fopen(p, "w");
	char *jbody = NULL;
	size_t jlen = 0;
	FILE *jb = open_memstream(&jbody, &jlen);
	for (size_t k = 0; k < n_runs && status; k++) {
		cJSON *row = cJSON_CreateObject(), *vals = cJSON_CreateObject();
		cJSON_AddNumberToObject(row, "run", (double)k);
		size_t rest = k;
		char label[512] = "", kind[96];
		snprintf(kind, sizeof kind, "%s", fault_kind ? fault_kind : "?");
		size_t ix[MAX_AXES] = {0};
		for (int i = na; i-- > 0;) {
			int nv = cJSON_GetArraySize(cJSON_GetObjectItem(cJSON_GetArrayItem(axes, i), "values"));
			ix[i] = rest % (size_t)nv;
			rest /= (size_t)nv;
		}
		for (int i = 0; i < na; i++) {
			cJSON *a = cJSON_GetArrayItem(axes, i);
			const char *key = cJSON_GetStringValue(cJSON_GetObjectItem(a, "key"));
			const char *v = cJSON_GetStringValue(cJSON_GetArrayItem(cJSON_GetObjectItem(a, "values"), (int)ix[i]));
			cJSON_AddStringToObject(vals, key, v);
			size_t l = strlen(label);
			snprintf(label + l, sizeof label - l, "%s%s=%s", l ? " " : "", key, v);
			if (i == kind_axis)
				snprintf(kind, sizeof kind, "%s", v);
		}
		cJSON_AddItemToObject(row, "values", vals);
		char rp[PATH_MAX + 64];
		snprintf(rp, sizeof rp, "%s/runs/%zu/result.json", dir, k);
		cJSON *res = read_json(rp);
		const char *st = res ? cJSON_GetStringValue(cJSON_GetObjectItem(res, "status")) : NULL;
		if (!st)
			st = "missing";
		int ci = ST_MISSING;
		for (int i = 0; i < N_ST; i++)
			if (!strcmp(st, cname[i]))
				ci = i;
		snprintf(rp, sizeof rp, "%s/runs/%zu/verdict.json", dir, k);
		cJSON *v = res && (ci == 0 || ci == 1) ? read_json(rp) : NULL;
		const char *vd = v ? cJSON_GetStringValue(cJSON_GetObjectItem(v, "verdict")) : NULL;
		if (ci == 1 && vd && !strcmp(vd, "invalid"))
			ci = 2, st = cname[2];
		counts[ci]++;
		status[k] = ci == ST_MISSING ? -1 : ci == 0;
		cJSON_AddStringToObject(row, "status", st);
		cJSON *det = NULL;
		cJSON *exps = cJSON_CreateArray();
		if (v) {
			cJSON_AddStringToObject(row, "verdict",
						or_(cJSON_GetStringValue(cJSON_GetObjectItem(v, "verdict")), "?"));
			cJSON *e;
			cJSON_ArrayForEach(e, cJSON_GetObjectItem(v, "expectations"))
			{
				cJSON *x = cJSON_CreateObject();
				const char *nm = cJSON_GetStringValue(cJSON_GetObjectItem(e, "name"));
				cJSON_AddStringToObject(x, "name", or_(nm, "?"));
				cJSON_AddBoolToObject(x, "ok", cJSON_IsTrue(cJSON_GetObjectItem(e, "ok")));
				cJSON *m = cJSON_GetObjectItem(e, "margin");
				if (cJSON_IsNumber(m))
					cJSON_AddNumberToObject(x, "margin", m->valuedouble);
				else
					cJSON_AddNullToObject(x, "margin");
				cJSON_AddItemToArray(exps, x);
				if (nm && !strcmp(nm, "detected"))
					det = e;
				if (!cJSON_IsTrue(cJSON_GetObjectItem(e, "ok")) && !cJSON_GetObjectItem(row, "why"))
					cJSON_AddStringToObject(row, "why",
								or_(cJSON_GetStringValue(cJSON_GetObjectItem(e, "why")), ""));
			}
		}
		cJSON_AddItemToObject(row, "expectations", exps);
		/* the group: the fault kind of the run */
		size_t gi = 0;
		while (gi < ng && strcmp(g[gi].name, kind))
			gi++;
		if (gi == ng && ng < MAX_VALS) {
			snprintf(g[ng].name, sizeof g[ng].name, "%s", kind);
			ng++;
		}
		if (gi < ng) {
			g[gi].runs++;
			g[gi].passed += ci == 0;
		}
		if (det) {
			int ok = cJSON_IsTrue(cJSON_GetObjectItem(det, "ok"));
			cJSON_AddBoolToObject(row, "detected", ok);
			cJSON *lat = cJSON_GetObjectItem(det, "worst_latency_s");
			if (ok && cJSON_IsNumber(lat)) {
				cJSON_AddNumberToObject(row, "latency_s", lat->valuedouble);
				if (gi < ng) {   /* grown as it fills */
					double *nl = realloc(g[gi].lat, (g[gi].n_lat + 1) * sizeof *nl);
					if (nl)
						g[gi].lat = nl, g[gi].lat[g[gi].n_lat++] = lat->valuedouble;
				}
			} else {
				cJSON_AddNullToObject(row, "latency_s");
			}
			if (gi < ng)
				g[gi].judged++, g[gi].detected += ok;
		} else {
			cJSON_AddNullToObject(row, "detected");
			cJSON_AddNullToObject(row, "latency_s");
		}
		cJSON_AddItemToArray(rows, row);
		if (jb) {
			fprintf(jb, "  <testcase classname=\"campaign\" name=\"run %zu: ", k);
			xml_str(jb, label);
			fputs("\">", jb);
			if (ci != 0) {
				fputs("<failure message=\"", jb);
				xml_str(jb, st);
				fputs("\">", jb);
				cJSON *why = cJSON_GetObjectItem(row, "why");
				if (cJSON_IsString(why)) {
					xml_str(jb, why->valuestring);
					fputs(": ", jb);
				}
				cJSON *e;
				cJSON_ArrayForEach(e, exps)
				if (!cJSON_IsTrue(cJSON_GetObjectItem(e, "ok"))) {
					xml_str(jb, or_(cJSON_GetStringValue(cJSON_GetObjectItem(e, "name")), "?"));
					fputs("; ", jb);
				}
				fputs("</failure>", jb);
			}
			fputs("</testcase>\n", jb);
		}
		cJSON_Delete(v);
		cJSON_Delete(res);
	}
	if (jb)
		fclose(jb);
	cJSON_AddItemToObject(rep, "rows", rows);
	cJSON *cnt = cJSON_CreateObject();
	for (int i = 0; i < N_ST; i++)
		cJSON_AddNumberToObject(cnt, cname[i], (double)counts[i]);
	cJSON_AddItemToObject(rep, "counts", cnt);
	cJSON *sum = cJSON_CreateArray();
	for (size_t i = 0; i < ng; i++) {
		if (g[i].n_lat)
			qsort(g[i].lat, g[i].n_lat, sizeof(double), dcmp);
		cJSON *s = cJSON_CreateObject();
		cJSON_AddStringToObject(s, "kind", g[i].name);
		cJSON_AddNumberToObject(s, "runs", (double)g[i].runs);
		cJSON_AddNumberToObject(s, "passed", (double)g[i].passed);
		cJSON_AddNumberToObject(s, "judged", (double)g[i].judged);
		cJSON_AddNumberToObject(s, "detected", (double)g[i].detected);
		if (g[i].judged)
			cJSON_AddNumberToObject(s, "detection_rate", (double)g[i].detected / (double)g[i].judged);
		else
			cJSON_AddNullToObject(s, "detection_rate");
		const char *pn[] = {"latency_p50_s", "latency_p95_s", "latency_max_s"};
		double pv[] = {pct(g[i].lat, g[i].n_lat, 0.5), pct(g[i].lat, g[i].n_lat, 0.95),
			       g[i].n_lat ? g[i].lat[g[i].n_lat - 1] : NAN};
		for (int q = 0; q < 3; q++)
			if (isfinite(pv[q]))
				cJSON_AddNumberToObject(s, pn[q], pv[q]);
			else
				cJSON_AddNullToObject(s, pn[q]);
		cJSON_AddItemToArray(sum, s);
	}
	cJSON_AddItemToObject(rep, "summary", sum);
	char *txt = cJSON_Print(rep);
	snprintf(p, sizeof p, "%s/report.json", dir);
	FILE *f = fopen(p, "w");
	if (f && txt) {
		fputs(txt, f);
		fputc('\n', f);
	}
	if (f)
		fclose(f);
	free(txt);
	/* the table */
	snprintf(p, sizeof p, "%s/report.txt", dir);
	FILE *t = fopen(p, "w");
	FILE *outs[2] = {t, quiet ? NULL : stdout};
	for (int o = 0; o < 2; o++) {
		FILE *x = outs[o];
		if (!x)
			continue;
		fprintf(x, "campaign %s: %zu runs: %zu passed, %zu failed, %zu not valid, %zu timed out, %zu crashed, "
			   "%zu bad input, %zu errors, %zu missing\n",
			cJSON_GetStringValue(cJSON_GetObjectItem(plan, "name")), n_runs, counts[0], counts[1], counts[2],
			counts[3], counts[4], counts[5], counts[6], counts[7]);
		fprintf(x, "  %-26s %5s %6s %9s %8s %9s %9s %9s\n", "fault kind", "runs", "passed", "detected", "rate",
			"p50 [ms]", "p95 [ms]", "max [ms]");
		for (size_t i = 0; i < ng; i++) {
			double p50 = pct(g[i].lat, g[i].n_lat, 0.5), p95 = pct(g[i].lat, g[i].n_lat, 0.95),
			       mx = g[i].n_lat ? g[i].lat[g[i].n_lat - 1] : NAN;
			fprintf(x, "  %-26s %5zu %6zu %4zu/%-4zu %7.0f%% %9.0f %9.0f %9.0f\n", g[i].name, g[i].runs,
				g[i].passed, g[i].detected, g[i].judged,
				g[i].judged ? 100.0 * (double)g[i].detected / (double)g[i].judged : NAN, 1e3 * p50, 1e3 * p95,
				1e3 * mx);
		}
		if (x == t) {
			cJSON *r;
			fprintf(x, "\n  run  status     detected  latency [ms]  values\n");
			cJSON_ArrayForEach(r, rows)
			{
				cJSON *d = cJSON_GetObjectItem(r, "detected"), *l = cJSON_GetObjectItem(r, "latency_s");
				char ls[32] = "-";
				if (cJSON_IsNumber(l))
					snprintf(ls, sizeof ls, "%.0f", 1e3 * l->valuedouble);
				fprintf(x, "  %3d  %-10s %-9s %12s  ", (int)cJSON_GetNumberValue(cJSON_GetObjectItem(r, "run")),
					cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")),
					!d || cJSON_IsNull(d) ? "-" : cJSON_IsTrue(d) ? "yes" : "no", ls);
				cJSON *v;
				cJSON_ArrayForEach(v, cJSON_GetObjectItem(r, "values"))
				fprintf(x, "%s=%s ", v->string, v->valuestring);
				cJSON *why = cJSON_GetObjectItem(r, "why");
				if (cJSON_IsString(why) && strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")), "pass"))
					fprintf(x, " (%s)", why->valuestring);
				fputc('\n', x);
			}
		}
	}
	if (t)
		fclose(t);
	if (junit) {
		fprintf(junit, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"campaign ");
		xml_str(junit, cJSON_GetStringValue(cJSON_GetObjectItem(plan, "name")));
		fprintf(junit, "\" tests=\"%zu\" failures=\"%zu\">\n%s</testsuite>\n</testsuites>\n", n_runs,
			n_runs - counts[0], jbody ? jbody : "");
		fclose(junit);
	}
	free(jbody);
	snprintf(p, sizeof p, "%s/latency.svg", dir);
	svg_bars(p, g, ng, cJSON_GetNumberValue(cJSON_GetObjectItem(plan, "detect_within_s")));
	snprintf(p, sizeof p, "%s/matrix.svg", dir);
	if (status)
		svg_matrix(p, axes, status, n_runs);
	for (size_t i = 0; i < ng; i++)
		free(g[i].lat);
	free(status);
	cJSON_Delete(rep);
	cJSON_Delete(plan);
	if (!quiet)
		fprintf(stderr, "hil campaign: report in %s/report.txt, report.json, junit.xml, latency.svg, matrix.svg\n",
			dir);
	return counts[0] == n_runs ? HIL_EXIT_OK : HIL_EXIT_RUNTIME;
}

/* The two readers of outside input, alone (tests/fuzz/fuzz_campaign.c). */
int hil_campaign_read(const char *file)
{
	static campaign c;
	int rc = campaign_load(file, &c);
	if (rc == 0)
		campaign_free(&c);
	return rc;
}

int hil_campaign_collect(const char *dir, int quiet)
{
	return collect(dir, quiet);
}

/* ------------------------------------------------------------- the face */

typedef struct copts {
	const char *file, *out, *partition, *time, *sshlogin, *only;
	int jobs, chunk, no_submit, no_report, have_run;
	size_t run;
} copts;

static int parse(int argc, char **argv, int first, copts *o)
{
	for (int i = first; i < argc; i++) {
		const char *a = argv[i];
		const char **dst = !strcmp(a, "--out") ? &o->out : !strcmp(a, "--partition") ? &o->partition
				 : !strcmp(a, "--time") ? &o->time : !strcmp(a, "--sshlogin") ? &o->sshlogin
				 : !strcmp(a, "--only") ? &o->only : NULL;
		double v;
		if (dst) {
			if (i + 1 >= argc)
				goto need;
			*dst = argv[++i];
		} else if (!strcmp(a, "--jobs") || !strcmp(a, "--chunk") || !strcmp(a, "--run")) {
			if (i + 1 >= argc || hil_cmd_num(argv[i + 1], a[2] == 'r' ? 0 : 1, a[2] == 'j' ? 64 : 1e6, &v) ||
			    v != floor(v)) {
				fprintf(stderr, "hil campaign: %s: a whole number (%s)\n", a,
					a[2] == 'j' ? "1..64" : a[2] == 'c' ? "1.." : "0..");
				return HIL_EXIT_BADINPUT;
			}
			i++;
			if (a[2] == 'j')
				o->jobs = (int)v;
			else if (a[2] == 'c')
				o->chunk = (int)v;
			else
				o->run = (size_t)v, o->have_run = 1;
		} else if (!strcmp(a, "--no-submit")) {
			o->no_submit = 1;
		} else if (!strcmp(a, "--no-report")) {
			o->no_report = 1;
		} else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			fputs(campaign_help, stdout);
			return -1;
		} else if (a[0] == '-') {
			fprintf(stderr, "hil campaign: unknown option %s (hil campaign --help)\n", a);
			return HIL_EXIT_BADINPUT;
		} else if (!o->file) {
			o->file = a;
		} else {
			fprintf(stderr, "hil campaign: one campaign file (or directory), not '%s' too\n", a);
			return HIL_EXIT_BADINPUT;
		}
	}
	return 0;
need:
	fprintf(stderr, "hil campaign: %s needs a value (hil campaign --help)\n", argv[argc - 1]);
	return HIL_EXIT_BADINPUT;
}

static void plan_print(const campaign *c)
{
	printf("campaign %s: %zu runs of %s (%g s each; the fault it varies: %s, %s)\n", c->name, c->n_runs, c->base, c->duration_s,
	       c->fault, c->fault_kind);
	for (size_t i = 0; i < c->n_axes; i++) {
		printf("  %-22s %3zu value%s:", c->ax[i].key, c->ax[i].n, c->ax[i].n == 1 ? " " : "s");
		for (size_t j = 0; j < c->ax[i].n && j < 12; j++)
			printf(" %s", c->ax[i].v[j]);
		printf("%s   (%s %s)\n", c->ax[i].n > 12 ? " ..." : "", c->ax[i].path[0] ? "--set" : "--ctrl",
		       c->ax[i].path);
	}
	if (c->detect[0])
		printf("  detected: %s within %g s of %s\n", c->detect, c->detect_within_s, c->fault);
	/* a lockstep run goes at some 40-60x real time with its board, plus
	 * about 0.1 s to start (docs/BENCHMARKS.md) */
	double per = c->duration_s / 45 + 0.1;
	printf("estimated: %.2f s a run, %.0f s of CPU; on %ld CPUs %.0f s (%.1f runs/min)\n", per,
	       per * (double)c->n_runs, sysconf(_SC_NPROCESSORS_ONLN),
	       per * (double)c->n_runs / (double)sysconf(_SC_NPROCESSORS_ONLN),
	       60.0 * (double)sysconf(_SC_NPROCESSORS_ONLN) / per);
	size_t show = c->n_runs < 5 ? c->n_runs : 5;
	char *av[96], buf[RUN_BUF];
	for (size_t k = 0; k < show; k++) {
		run_argv(c, k, "hil", "DIR/runs/K", av, sizeof av / sizeof av[0], buf, sizeof buf);
		printf("  run %zu:", k);
		for (size_t j = 2; av[j]; j++)
			printf(strchr(av[j], ' ') ? " '%s'" : " %s", av[j]);
		putchar('\n');
	}
	if (show < c->n_runs)
		printf("  ... run %zu\n", c->n_runs - 1);
}

int cmd_campaign(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		fputs(campaign_help, argc < 2 ? stderr : stdout);
		return argc < 2 ? HIL_EXIT_BADINPUT : HIL_EXIT_OK;
	}
	const char *sub = argv[1];
	copts o = {0};
	int rc = parse(argc, argv, 2, &o);
	if (rc)
		return rc < 0 ? HIL_EXIT_OK : rc;
	if (!o.file) {
		fprintf(stderr, "hil campaign %s: no %s given (hil campaign --help)\n", sub,
			strcmp(sub, "collect") ? "campaign file" : "directory");
		return HIL_EXIT_BADINPUT;
	}
	if (!strcmp(sub, "collect"))
		return collect(o.file, 0);
	if (strcmp(sub, "plan") && strcmp(sub, "run") && strcmp(sub, "one") && strcmp(sub, "slurm") &&
	    strcmp(sub, "parallel")) {
		fprintf(stderr, "hil campaign: no command '%s' (plan, run, one, slurm, parallel, collect)\n", sub);
		return HIL_EXIT_BADINPUT;
	}
	static campaign c;
	if (campaign_load(o.file, &c))
		return HIL_EXIT_BADINPUT;
	char dir[PATH_MAX];
	default_out(&c, o.out, dir, sizeof dir);
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
	int jobs = o.jobs ? o.jobs : (int)(ncpu > 0 ? (ncpu < 64 ? ncpu : 64) : 1);
	if (strcmp(sub, "one") && check_matrix(&c)) {
		campaign_free(&c);
		return HIL_EXIT_BADINPUT;
	}
	if (!strcmp(sub, "plan")) {
		plan_print(&c);
		campaign_free(&c);
		return HIL_EXIT_OK;
	}
	if (!same_plan(&c, dir)) {
		campaign_free(&c);
		return HIL_EXIT_BADINPUT;
	}
	if (mkdirs(dir) || write_plan(&c, dir)) {
		fprintf(stderr, "hil campaign: --out %s: %s\n", dir, strerror(errno));
		campaign_free(&c);
		return HIL_EXIT_RUNTIME;
	}
	char abs_file[PATH_MAX], abs_dir[PATH_MAX];
	if (!realpath(o.file, abs_file))
		snprintf(abs_file, sizeof abs_file, "%s", o.file);
	if (!realpath(dir, abs_dir))
		snprintf(abs_dir, sizeof abs_dir, "%s", dir);
	if (!strcmp(sub, "one")) {
		if (!o.have_run || o.run >= c.n_runs) {
			fprintf(stderr, "hil campaign one: --run K, 0..%zu\n", c.n_runs - 1);
			campaign_free(&c);
			return HIL_EXIT_BADINPUT;
		}
		rc = run_range(&c, dir, o.run, o.run, 1, 1);
		campaign_free(&c);
		return rc < 0 ? HIL_EXIT_RUNTIME : rc ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
	}
	if (!strcmp(sub, "run")) {
		size_t a = 0, b = c.n_runs - 1;
		if (o.only) {
			unsigned long long x, y;
			char tail;
			int m = sscanf(o.only, "%llu-%llu%c", &x, &y, &tail);
			if (m == 1 && sscanf(o.only, "%llu%c", &x, &tail) == 1)
				y = x, m = 2;
			if (m != 2 || x > y || x >= c.n_runs) {
				fprintf(stderr, "hil campaign run: --only A-B within 0-%zu, got '%s'\n", c.n_runs - 1, o.only);
				campaign_free(&c);
				return HIL_EXIT_BADINPUT;
			}
			a = (size_t)x, b = y < c.n_runs ? (size_t)y : c.n_runs - 1;
		}
		rc = run_range(&c, dir, a, b, jobs, 0);
		campaign_free(&c);
		if (rc == -EINTR)
			return HIL_EXIT_RUNTIME;
		if (o.no_report)
			return rc ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
		return collect(dir, 0);
	}
	if (!strcmp(sub, "parallel")) {
		char q1[PATH_MAX * 2], q2[PATH_MAX * 2], q3[PATH_MAX * 2], q4[1024];
		/* parallel runs its command through a shell again: the words quoted
		 * twice, once for this shell and once for that one */
		char e1[PATH_MAX * 4], e2[PATH_MAX * 4], e3[PATH_MAX * 4];
		shq(shq(self_exe(), q1, sizeof q1), e1, sizeof e1);
		shq(shq(abs_file, q2, sizeof q2), e2, sizeof e2);
		shq(shq(abs_dir, q3, sizeof q3), e3, sizeof e3);
		printf("seq 0 %zu | parallel --will-cite --sshlogin %s --jobs %d --halt never %s campaign one %s --out %s "
		       "--run {}\n",
		       c.n_runs - 1, shq(o.sshlogin ? o.sshlogin : ":", q4, sizeof q4), jobs, e1, e2, e3);
		printf("%s campaign collect %s\n", shq(self_exe(), q1, sizeof q1), shq(abs_dir, q3, sizeof q3));
		fprintf(stderr, "hil campaign: the lines above run the %zu runs with GNU parallel (each machine of "
				"--sshlogin sees this program, the campaign and the directory at the same paths: a "
				"shared file system) and collect them\n",
			c.n_runs);
		campaign_free(&c);
		return HIL_EXIT_OK;
	}
	/* slurm */
	int chunk = o.chunk ? o.chunk : 10;
	size_t tasks = (c.n_runs + (size_t)chunk - 1) / (size_t)chunk;
	char sp[PATH_MAX + 32], logs[PATH_MAX + 16];
	snprintf(sp, sizeof sp, "%s/campaign.sbatch", abs_dir);
	snprintf(logs, sizeof logs, "%s/slurm", abs_dir);
	mkdirs(logs);
	FILE *f = fopen(sp, "w");
	if (!f) {
		fprintf(stderr, "hil campaign slurm: %s: %s\n", sp, strerror(errno));
		campaign_free(&c);
		return HIL_EXIT_RUNTIME;
	}
	int tj = o.jobs ? o.jobs : 1;
	fprintf(f, "#!/bin/bash\n# %s: %zu runs, %d a task, as a Slurm job array (hil campaign slurm)\n", c.name,
		c.n_runs, chunk);
	fprintf(f, "#SBATCH --job-name=hil-%s\n#SBATCH --array=0-%zu\n#SBATCH --cpus-per-task=%d\n", c.name,
		tasks - 1, tj);
	fprintf(f, "#SBATCH --output=%s/%%A_%%a.out\n", logs);
	if (o.partition)
		fprintf(f, "#SBATCH --partition=%s\n", o.partition);
	if (o.time)
		fprintf(f, "#SBATCH --time=%s\n", o.time);
	fprintf(f, "set -u\nfirst=$((SLURM_ARRAY_TASK_ID * %d))\nlast=$((first + %d))\n", chunk, chunk - 1);
	fprintf(f, "[ $last -gt %zu ] && last=%zu\n", c.n_runs - 1, c.n_runs - 1);
	char q1[PATH_MAX * 2], q2[PATH_MAX * 2], q3[PATH_MAX * 2];
	fprintf(f, "jobs=${SLURM_CPUS_PER_TASK:-%d}\n[ \"$jobs\" -gt 64 ] && jobs=64\n", tj);
	fprintf(f, "exec %s campaign run %s --out %s --jobs \"$jobs\" --only \"$first-$last\" --no-report\n",
		shq(self_exe(), q1, sizeof q1), shq(abs_file, q2, sizeof q2), shq(abs_dir, q3, sizeof q3));
	fclose(f);
	chmod(sp, 0755);
	printf("%s\n", sp);
	fprintf(stderr, "hil campaign: %s: %zu tasks of %d runs; then: hil campaign collect %s\n", sp, tasks, chunk,
		abs_dir);
	campaign_free(&c);
	if (o.no_submit)
		return HIL_EXIT_OK;
	if (system("command -v sbatch > /dev/null 2>&1") != 0) {
		fprintf(stderr, "hil campaign: no sbatch here: submit it on the cluster with sbatch %s\n", sp);
		return HIL_EXIT_OK;
	}
	char cmd[PATH_MAX * 2 + 64], id[128] = "", qs[PATH_MAX * 2];
	snprintf(cmd, sizeof cmd, "sbatch --parsable %s", shq(sp, qs, sizeof qs));
	fflush(stdout);
	FILE *pp = popen(cmd, "r");
	if (pp && fgets(id, sizeof id, pp))
		id[strcspn(id, "\n;")] = 0;
	rc = pp ? pclose(pp) : -1;
	if (rc != 0 || !id[0]) {
		fprintf(stderr, "hil campaign: sbatch %s failed (status %d)\n", sp, rc);
		return HIL_EXIT_RUNTIME;
	}
	printf("%s\n", id);   /* the job's id, last: what a script waits on */
	fprintf(stderr, "hil campaign: submitted job %s (squeue -j %s); when it is done: hil campaign collect %s\n", id,
		id, abs_dir);
	return HIL_EXIT_OK;
}
