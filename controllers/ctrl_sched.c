/* SPDX-License-Identifier: GPL-3.0-or-later */
/* ctrl_sched.c - setpoint schedules: "TIME key=value ..." lines (see README.md). */
#include "ctrl.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void ctrl_sched_init(ctrl_sched *s, const ctrl_key *keys, size_t n_keys,
		     const ctrl_key *gkeys, size_t n_gkeys)
{
	memset(s, 0, sizeof *s);
	s->keys = keys;
	s->n_keys = n_keys < CTRL_MAX_KEYS ? n_keys : CTRL_MAX_KEYS;
	s->gkeys = gkeys;
	s->n_gkeys = n_gkeys < CTRL_MAX_KEYS ? n_gkeys : CTRL_MAX_KEYS;
	for (size_t i = 0; i < s->n_gkeys; i++)
		s->gains[i] = gkeys[i].def;
}

void ctrl_sched_free(ctrl_sched *s)
{
	free(s->lines);
	s->lines = NULL;
	s->n = s->cap = 0;
}

int ctrl_key_index(const ctrl_key *keys, size_t n_keys, const char *name)
{
	for (size_t i = 0; i < n_keys; i++)
		if (strcmp(keys[i].name, name) == 0)
			return (int)i;
	return -1;
}

/* The list of key names, for "unknown key" messages. */
static void key_list(const ctrl_key *keys, size_t n_keys, char *buf, size_t n)
{
	size_t used = 0;
	buf[0] = 0;
	for (size_t i = 0; i < n_keys && used < n; i++)
		used += (size_t)snprintf(buf + used, n - used, "%s%s", i ? " " : "", keys[i].name);
}

/* A number, all of tok consumed; finite. */
static int parse_num(const char *tok, double *v)
{
	char *end;
	errno = 0;
	*v = strtod(tok, &end);
	if (end == tok || *end || errno == ERANGE || !isfinite(*v))
		return -EINVAL;
	return 0;
}

static int enum_value(const ctrl_key *k, const char *val, double *v)
{
	for (size_t i = 0; k->names[i]; i++)
		if (strcmp(k->names[i], val) == 0) {
			*v = (double)i;
			return 0;
		}
	return -EINVAL;
}

int ctrl_key_parse(const ctrl_key *keys, size_t n_keys, const char *tok, size_t *ki,
		   double *v, char *err, size_t errn)
{
	char name[64], list[512];
	const char *eq = strchr(tok, '=');
	if (!eq || eq == tok || (size_t)(eq - tok) >= sizeof name) {
		snprintf(err, errn, "expected key=value, got '%s'", tok);
		return -EINVAL;
	}
	memcpy(name, tok, (size_t)(eq - tok));
	name[eq - tok] = 0;
	int i = ctrl_key_index(keys, n_keys, name);
	if (i < 0) {
		key_list(keys, n_keys, list, sizeof list);
		snprintf(err, errn, "unknown key '%s' (keys: %s)", name, list);
		return -ENOENT;
	}
	const ctrl_key *k = &keys[i];
	const char *val = eq + 1;
	*ki = (size_t)i;
	if (k->off_ok && strcmp(val, "off") == 0) {
		*v = NAN;
		return 0;
	}
	if (k->names) {
		if (enum_value(k, val, v) == 0)
			return 0;
		size_t used = 0;
		list[0] = 0;
		for (size_t j = 0; k->names[j] && used < sizeof list; j++)
			used += (size_t)snprintf(list + used, sizeof list - used, "%s%s",
						 j ? "|" : "", k->names[j]);
		snprintf(err, errn, "%s: expected one of %s, got '%s'", name, list, val);
		return -EINVAL;
	}
	if (parse_num(val, v)) {
		snprintf(err, errn, "%s: expected a number%s, got '%s'", name,
			 k->off_ok ? " or 'off'" : "", val);
		return -EINVAL;
	}
	if (*v < k->min || *v > k->max) {
		snprintf(err, errn, "%s: %g %s outside [%g, %g]", name, *v, k->unit, k->min, k->max);
		return -ERANGE;
	}
	return 0;
}

static void diag(can_diag *d, const char *name, unsigned line, int col, const char *msg)
{
	if (!d)
		return;
	snprintf(d->file, sizeof d->file, "%s", name);
	d->line = (int)line;
	d->col = col;
	snprintf(d->msg, sizeof d->msg, "%s", msg);
}

static int push_line(ctrl_sched *s, const ctrl_sched_line *l)
{
	if (s->n == s->cap) {
		size_t cap = s->cap ? 2 * s->cap : 16;
		ctrl_sched_line *p = realloc(s->lines, cap * sizeof *p);
		if (!p)
			return -ENOMEM;
		s->lines = p;
		s->cap = cap;
	}
	s->lines[s->n++] = *l;
	return 0;
}

/* Split line (modified in place) into tokens; cols[] their 1-based columns. */
static size_t tokenize(char *line, char **tok, int *cols, size_t max)
{
	size_t n = 0;
	char *p = line;
	char *hash = strchr(line, '#');
	if (hash)
		*hash = 0;
	while (*p && n < max) {
		while (*p == ' ' || *p == '\t' || *p == '\r')
			p++;
		if (!*p)
			break;
		tok[n] = p;
		cols[n++] = (int)(p - line) + 1;
		while (*p && *p != ' ' && *p != '\t' && *p != '\r')
			p++;
		if (*p)
			*p++ = 0;
	}
	return n;
}

/* One "gains k=v ..." header line. */
static int parse_gains(ctrl_sched *s, char **tok, const int *cols, size_t nt, const char *name,
		       unsigned ln, can_diag *d)
{
	char err[256];
	if (s->n) {
		diag(d, name, ln, cols[0], "'gains' lines belong before the first timed line");
		return -EINVAL;
	}
	if (!s->n_gkeys) {
		diag(d, name, ln, cols[0], "this controller takes no gains");
		return -EINVAL;
	}
	for (size_t i = 1; i < nt; i++) {
		size_t ki;
		double v;
		if (ctrl_key_parse(s->gkeys, s->n_gkeys, tok[i], &ki, &v, err, sizeof err)) {
			diag(d, name, ln, cols[i], err);
			return -EINVAL;
		}
		s->gains[ki] = v;
		s->gains_set |= 1u << ki;
	}
	return 0;
}

/* One "TIME key=value ..." line. */
static int parse_timed(ctrl_sched *s, char **tok, const int *cols, size_t nt, const char *name,
		       unsigned ln, can_diag *d)
{
	char err[256];
	ctrl_sched_line l = {.line = ln};
	if (parse_num(tok[0], &l.t_s) || l.t_s < 0) {
		snprintf(err, sizeof err, "expected a time >= 0 [s] or 'gains', got '%s'", tok[0]);
		diag(d, name, ln, cols[0], err);
		return -EINVAL;
	}
	if (s->n && l.t_s < s->lines[s->n - 1].t_s) {
		snprintf(err, sizeof err, "time %g s goes back before %g s (line %u)", l.t_s,
			 s->lines[s->n - 1].t_s, s->lines[s->n - 1].line);
		diag(d, name, ln, cols[0], err);
		return -EINVAL;
	}
	if (nt < 2) {
		diag(d, name, ln, cols[0], "a time needs at least one key=value");
		return -EINVAL;
	}
	for (size_t i = 0; i < s->n_keys; i++)
		l.v[i] = s->n ? s->lines[s->n - 1].v[i] : s->keys[i].def;
	for (size_t i = 1; i < nt; i++) {
		size_t ki;
		double v;
		if (ctrl_key_parse(s->keys, s->n_keys, tok[i], &ki, &v, err, sizeof err)) {
			diag(d, name, ln, cols[i], err);
			return -EINVAL;
		}
		l.v[ki] = v;
	}
	if (push_line(s, &l)) {
		diag(d, name, ln, 1, "out of memory");
		return -ENOMEM;
	}
	return 0;
}

int ctrl_sched_parse(ctrl_sched *s, const char *text, size_t n, const char *name, can_diag *d)
{
	char buf[1024], *tok[64];
	int cols[64];
	unsigned ln = 0;
	size_t pos = 0;
	while (pos < n) {
		size_t end = pos;
		while (end < n && text[end] != '\n')
			end++;
		ln++;
		if (end - pos >= sizeof buf) {
			diag(d, name, ln, 1, "line too long");
			return -EINVAL;
		}
		memcpy(buf, text + pos, end - pos);
		buf[end - pos] = 0;
		pos = end + 1;
		size_t nt = tokenize(buf, tok, cols, 64);
		if (nt == 0)
			continue;
		int rc = strcmp(tok[0], "gains") == 0 ? parse_gains(s, tok, cols, nt, name, ln, d)
						       : parse_timed(s, tok, cols, nt, name, ln, d);
		if (rc)
			return rc;
	}
	if (s->n == 0) {
		diag(d, name, ln ? ln : 1, 1, "no timed line: a schedule needs at least one 'TIME key=value'");
		return -EINVAL;
	}
	return 0;
}

int ctrl_sched_load(ctrl_sched *s, const char *path, can_diag *d)
{
	FILE *f = fopen(path, "r");
	char *text = NULL;
	size_t n = 0, cap = 0;
	int rc = 0;
	if (!f) {
		rc = -errno;
		diag(d, path, 0, 0, strerror(errno));
		return rc;
	}
	for (;;) {
		if (n + 4096 > cap) {
			char *p = realloc(text, cap + 65536);
			if (!p) {
				rc = -ENOMEM;
				diag(d, path, 0, 0, "out of memory");
				goto out;
			}
			text = p;
			cap += 65536;
		}
		size_t got = fread(text + n, 1, cap - n, f);
		n += got;
		if (got == 0)
			break;
	}
	if (ferror(f)) {
		rc = -EIO;
		diag(d, path, 0, 0, "read error");
		goto out;
	}
	rc = ctrl_sched_parse(s, text ? text : "", n, path, d);
out:
	free(text);
	fclose(f);
	return rc;
}

const ctrl_sched_line *ctrl_sched_at(const ctrl_sched *s, double t, size_t *hint)
{
	size_t i = hint && *hint < s->n ? *hint : 0;
	if (i < s->n && s->lines[i].t_s > t)
		i = 0;   /* time went back: search from the start */
	if (s->n == 0 || s->lines[0].t_s > t)
		return NULL;
	while (i + 1 < s->n && s->lines[i + 1].t_s <= t)
		i++;
	if (hint)
		*hint = i;
	return &s->lines[i];
}
