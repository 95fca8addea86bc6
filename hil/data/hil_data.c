/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_data.c - reading measured data (candump logs through a DBC, channel
 * CSVs), reporting its irregularities, and resampling it.
 */
#include "hil_data.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const ev_names[HIL_DATA_EV_N] = {
	"backward", "duplicate", "gap", "unknown_id", "missing",
};

const char *hil_data_ev_name(hil_data_ev_kind k)
{
	return (unsigned)k < HIL_DATA_EV_N ? ev_names[k] : "?";
}

void hil_data_diag_print(const hil_data_diag *d, FILE *f)
{
	fprintf(f, "%s", d->file);
	if (d->line > 0)
		fprintf(f, ":%d", d->line);
	if (d->col > 0)
		fprintf(f, ":%d", d->col);
	fprintf(f, ": error: ");
	if (d->field[0])
		fprintf(f, "%s: ", d->field);
	fprintf(f, "%s\n", d->msg);
}

static int fail(hil_data_diag *dg, const char *file, int line, int col, const char *field,
		const char *fmt, ...)
{
	va_list ap;
	snprintf(dg->file, sizeof dg->file, "%s", file);
	dg->line = line, dg->col = col;
	snprintf(dg->field, sizeof dg->field, "%s", field ? field : "");
	va_start(ap, fmt);
	vsnprintf(dg->msg, sizeof dg->msg, fmt, ap);
	va_end(ap);
	return -EINVAL;
}

/* Open a record's file: a directory or a file that cannot be read is
 * refused by name (fopen takes a directory, and its first read fails). */
static FILE *open_record(const char *path, hil_data_diag *dg, int *rc)
{
	FILE *f = fopen(path, "r");
	struct stat st;
	if (!f) {
		*rc = -errno;
		fail(dg, path, 0, 0, "", "cannot open: %s", strerror(errno));
		return NULL;
	}
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		fclose(f);
		*rc = -EISDIR;
		fail(dg, path, 0, 0, "", "is a directory, not a data file");
		return NULL;
	}
	*rc = 0;
	return f;
}

/* The next line of f into *buf (grown up to HIL_DATA_MAX_LINE, newline
 * kept), its length, or -1 at the end; -2 with dg set for a line past the
 * limit or one that holds a NUL byte (a text file has none: what follows
 * it would be lost unseen). */
static ssize_t next_line(FILE *f, char **buf, size_t *cap, const char *path, unsigned lineno,
			 hil_data_diag *dg)
{
	size_t n = 0;
	int c;
	while ((c = getc(f)) != EOF) {
		if (n + 2 > *cap) {
			if (*cap >= HIL_DATA_MAX_LINE) {
				fail(dg, path, (int)lineno, (int)n + 1, "", "a line longer than %d characters",
				     HIL_DATA_MAX_LINE);
				return -2;
			}
			size_t nc = *cap ? *cap * 2 : 256;
			char *g = realloc(*buf, nc > HIL_DATA_MAX_LINE ? HIL_DATA_MAX_LINE : nc);
			if (!g) {
				fail(dg, path, (int)lineno, 0, "", "out of memory");
				return -2;
			}
			*buf = g, *cap = nc > HIL_DATA_MAX_LINE ? HIL_DATA_MAX_LINE : nc;
		}
		if (c == 0) {
			fail(dg, path, (int)lineno, (int)n + 1, "", "a NUL byte: not a text line");
			return -2;
		}
		(*buf)[n++] = (char)c;
		if (c == '\n')
			break;
	}
	if (n == 0)
		return ferror(f) ? (fail(dg, path, (int)lineno, 0, "", "read failed: %s", strerror(errno)), -2) : -1;
	(*buf)[n] = 0;
	return (ssize_t)n;
}

void hil_data_init(hil_data *d) { memset(d, 0, sizeof *d); }

void hil_data_free(hil_data *d)
{
	for (size_t i = 0; i < d->n_ch; i++) {
		free(d->ch[i].t_s);
		free(d->ch[i].v);
		free(d->ch[i].line);
	}
	free(d->ch);
	memset(d, 0, sizeof *d);
}

void hil_data_report_init(hil_data_report *r) { memset(r, 0, sizeof *r); }

int hil_data_find(const hil_data *d, const char *name)
{
	for (size_t i = 0; i < d->n_ch; i++)
		if (strcmp(d->ch[i].name, name) == 0)
			return (int)i;
	return -1;
}

/* Count an irregularity and list it while the list has room. */
static void report(hil_data_report *r, hil_data_ev_kind k, const char *file, unsigned line,
		   int ch, double t, double dt)
{
	r->count[k]++;
	if (r->n_events >= HIL_DATA_MAX_EVENTS) {
		r->events_unlisted++;
		return;
	}
	hil_data_event *e = &r->ev[r->n_events++];
	e->kind = k;
	snprintf(e->file, sizeof e->file, "%s", file);
	e->line = line, e->ch = ch, e->t_s = t, e->dt_s = dt;
}

/* Add a channel (or find it); returns its index or -ENOMEM. */
static int chan_add(hil_data *d, const char *name, const char *unit)
{
	int i = hil_data_find(d, name);
	if (i >= 0)
		return i;
	if (d->n_ch == d->cap) {
		size_t cap = d->cap ? 2 * d->cap : 32;
		hil_data_chan *p = realloc(d->ch, cap * sizeof *p);
		if (!p)
			return -ENOMEM;
		d->ch = p, d->cap = cap;
	}
	hil_data_chan *c = &d->ch[d->n_ch];
	memset(c, 0, sizeof *c);
	snprintf(c->name, sizeof c->name, "%s", name);
	snprintf(c->unit, sizeof c->unit, "%s", unit ? unit : "");
	return (int)d->n_ch++;
}

static int chan_push(hil_data_chan *c, double t, double v, unsigned line)
{
	if (c->n == c->cap) {
		size_t cap = c->cap ? 2 * c->cap : 256;
		double *nt = realloc(c->t_s, cap * sizeof *nt);
		if (!nt)
			return -ENOMEM;
		c->t_s = nt;
		double *nv = realloc(c->v, cap * sizeof *nv);
		if (!nv)
			return -ENOMEM;
		c->v = nv;
		unsigned *nl = realloc(c->line, cap * sizeof *nl);
		if (!nl)
			return -ENOMEM;
		c->line = nl;
		c->cap = cap;
	}
	c->t_s[c->n] = t, c->v[c->n] = v, c->line[c->n] = line;
	c->n++;
	return 0;
}

/* Append one sample, noting a stamp that runs backward. */
static int sample(hil_data *d, int ch, double t, double v, unsigned line, const char *file,
		  hil_data_report *r, int check)
{
	hil_data_chan *c = &d->ch[ch];
	if (check && c->n && t < c->t_s[c->n - 1])
		report(r, HIL_DATA_EV_BACKWARD, file, line, ch, t, c->t_s[c->n - 1] - t);
	r->samples++;
	return chan_push(c, t, v, line);
}

/* Sort key: the stamp, then the reading order (a stable sort by qsort). */
typedef struct sort_key {
	double t;
	size_t i;
} sort_key;

static int cmp_key(const void *a, const void *b)
{
	const sort_key *x = a, *y = b;
	if (x->t != y->t)
		return x->t < y->t ? -1 : 1;
	return (x->i > y->i) - (x->i < y->i);
}

/* Stably sort n stamps t[] with their values v[] (may be NULL) and lines. */
static int sort_by_time(double *t, double *v, unsigned *line, size_t n)
{
	size_t i = 1;
	while (i < n && t[i] >= t[i - 1])
		i++;
	if (i >= n)
		return 0;     /* already in order: the usual case */
	sort_key *k = malloc(n * sizeof *k);
	double *tmp = malloc(n * sizeof *tmp);
	unsigned *ltmp = malloc(n * sizeof *ltmp);
	int rc = -ENOMEM;
	if (!k || !tmp || !ltmp)
		goto out;
	for (i = 0; i < n; i++)
		k[i].t = t[i], k[i].i = i;
	qsort(k, n, sizeof *k, cmp_key);
	if (v) {
		for (i = 0; i < n; i++)
			tmp[i] = v[k[i].i];
		memcpy(v, tmp, n * sizeof *v);
	}
	for (i = 0; i < n; i++)
		ltmp[i] = line[k[i].i], t[i] = k[i].t;
	memcpy(line, ltmp, n * sizeof *line);
	rc = 0;
out:
	free(k), free(tmp), free(ltmp);
	return rc;
}

static int cmp_dbl(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* The gap limit of sorted stamps t[0..n): the option, or 5 x the median
 * interval. */
static int gap_limit(const double *t, size_t n, const hil_data_opts *o, double *lim)
{
	*lim = o && o->gap_s > 0 ? o->gap_s : 0;
	if (*lim > 0 || n < 3)
		return 0;
	double *dt = malloc((n - 1) * sizeof *dt);
	if (!dt)
		return -ENOMEM;
	for (size_t i = 1; i < n; i++)
		dt[i - 1] = t[i] - t[i - 1];
	qsort(dt, n - 1, sizeof *dt, cmp_dbl);
	*lim = 5 * dt[(n - 1) / 2];
	free(dt);
	return 0;
}

int hil_data_gap_limit(const hil_data_chan *c, double gap_s, double *lim)
{
	hil_data_opts o = {.gap_s = gap_s};
	return gap_limit(c->t_s, c->n, &o, lim);
}

/* Sort, fold duplicates (the later sample wins), find gaps; per_chan: report
 * duplicates and gaps of this channel (a CSV reports them by row instead). */
static int finish_chan(hil_data *d, int ch, int per_chan, const char *file,
		       const hil_data_opts *o, hil_data_report *r)
{
	hil_data_chan *c = &d->ch[ch];
	int rc = sort_by_time(c->t_s, c->v, c->line, c->n);
	if (rc < 0)
		return rc;
	size_t w = 0;
	for (size_t i = 0; i < c->n; i++) {
		if (w && c->t_s[i] == c->t_s[w - 1]) {
			if (per_chan)
				report(r, HIL_DATA_EV_DUPLICATE, file, c->line[i], ch, c->t_s[i], 0);
			c->v[w - 1] = c->v[i], c->line[w - 1] = c->line[i];
			continue;
		}
		c->t_s[w] = c->t_s[i], c->v[w] = c->v[i], c->line[w] = c->line[i];
		w++;
	}
	c->n = w;
	double lim;
	if (!per_chan || c->n < 2)
		return 0;
	rc = gap_limit(c->t_s, c->n, o, &lim);
	if (rc < 0)
		return rc;
	for (size_t i = 1; lim > 0 && i < c->n; i++) {
		double g = c->t_s[i] - c->t_s[i - 1];
		if (g > lim)
			report(r, HIL_DATA_EV_GAP, file, c->line[i], ch, c->t_s[i], g);
	}
	return 0;
}

/* ------------------------------------------------------------ form (b) */

/* One CSV field [s, e): trimmed copy into buf. */
static void field_copy(const char *s, const char *e, char *buf, size_t n)
{
	while (s < e && (*s == ' ' || *s == '\t'))
		s++;
	while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
		e--;
	size_t k = (size_t)(e - s) < n - 1 ? (size_t)(e - s) : n - 1;
	memcpy(buf, s, k);
	buf[k] = 0;
}

/* "name [unit]" -> name, unit.  -1 when the form is not kept. */
static int split_header(const char *f, char *name, size_t nn, char *unit, size_t un)
{
	const char *lb = strrchr(f, '[');
	size_t len = strlen(f);
	if (!lb || len < 3 || f[len - 1] != ']' || lb == f)
		return -1;
	const char *ne = lb;
	while (ne > f && ne[-1] == ' ')
		ne--;
	if (ne == f)
		return -1;
	field_copy(f, ne, name, nn);
	field_copy(lb + 1, f + len - 1, unit, un);
	if (strchr(name, '[') || strchr(name, ']') || strchr(unit, '['))
		return -1;
	return 0;
}

#define CSV_MAX_COLS 512

typedef struct csv_ctx {
	const char *path;
	FILE *f;
	char *line;
	size_t cap;
	unsigned lineno;
} csv_ctx;

static int parse_header(csv_ctx *x, const char *prefix, hil_data *d, int *col_ch, size_t *n_cols,
			hil_data_diag *dg)
{
	ssize_t len;
	do {
		x->lineno++;
		len = next_line(x->f, &x->line, &x->cap, x->path, x->lineno, dg);
	} while (len > 0 && (x->line[0] == '#'));
	if (len == -2)
		return -EINVAL;
	if (len <= 0)
		return fail(dg, x->path, 1, 0, "", "empty file: expected a header 't [s],NAME [UNIT],...'");
	size_t nc = 0;
	const char *s = x->line;
	for (;;) {
		const char *e = s + strcspn(s, ",\n");
		char fld[160], name[96], unit[24];
		int col = (int)(s - x->line) + 1;
		field_copy(s, e, fld, sizeof fld);
		if (nc >= CSV_MAX_COLS)
			return fail(dg, x->path, (int)x->lineno, col, "", "more than %d columns", CSV_MAX_COLS);
		if (split_header(fld, name, sizeof name, unit, sizeof unit))
			return fail(dg, x->path, (int)x->lineno, col, fld,
				    "expected a column header 'NAME [UNIT]'");
		if (nc == 0) {
			if (strcmp(name, "t") != 0 || strcmp(unit, "s") != 0)
				return fail(dg, x->path, (int)x->lineno, col, fld,
					    "expected the time column 't [s]' first");
			col_ch[nc++] = -1;
		} else {
			char full[128];
			snprintf(full, sizeof full, "%s%s", prefix, name);
			for (size_t k = 1; k < nc; k++)
				if (strcmp(d->ch[col_ch[k]].name, full) == 0)
					return fail(dg, x->path, (int)x->lineno, col, fld, "channel named twice");
			int ch = chan_add(d, full, unit);
			if (ch < 0)
				return ch;
			col_ch[nc++] = ch;
		}
		if (*e != ',')
			break;
		s = e + 1;
	}
	if (nc < 2)
		return fail(dg, x->path, (int)x->lineno, 0, "", "a header with 't [s]' and at least one channel expected");
	*n_cols = nc;
	return 0;
}

/* A number filling [s, e) exactly, or -1 (1 for an empty field). */
static int parse_num(const char *s, const char *e, double *v)
{
	char buf[64];
	while (s < e && (*s == ' ' || *s == '\t'))
		s++;
	while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
		e--;
	if ((size_t)(e - s) >= sizeof buf)
		return -1; /* no number is that long: junk past the copy would go unseen */
	field_copy(s, e, buf, sizeof buf);
	if (!buf[0])
		return 1;
	char *end;
	errno = 0;
	*v = strtod(buf, &end);
	if (*end || errno == ERANGE || isnan(*v) || isinf(*v))
		return -1;
	return 0;
}

/* The stamps of a CSV's rows: backward, duplicate and gap are row events. */
typedef struct row_times {
	size_t n, cap;
	double *t;
	unsigned *line;
} row_times;

static int row_push(row_times *rt, double t, unsigned line)
{
	if (rt->n == rt->cap) {
		size_t cap = rt->cap ? 2 * rt->cap : 256;
		double *nt = realloc(rt->t, cap * sizeof *nt);
		if (!nt)
			return -ENOMEM;
		rt->t = nt;
		unsigned *nl = realloc(rt->line, cap * sizeof *nl);
		if (!nl)
			return -ENOMEM;
		rt->line = nl, rt->cap = cap;
	}
	rt->t[rt->n] = t, rt->line[rt->n++] = line;
	return 0;
}

static int row_events(row_times *rt, const char *file, const hil_data_opts *o, hil_data_report *r)
{
	int rc = sort_by_time(rt->t, NULL, rt->line, rt->n);
	if (rc < 0)
		return rc;
	size_t w = 0;
	for (size_t i = 0; i < rt->n; i++) {
		if (w && rt->t[i] == rt->t[w - 1]) {
			report(r, HIL_DATA_EV_DUPLICATE, file, rt->line[i], -1, rt->t[i], 0);
			continue;
		}
		rt->t[w] = rt->t[i], rt->line[w++] = rt->line[i];
	}
	double lim;
	rc = gap_limit(rt->t, w, o, &lim);
	for (size_t i = 1; rc == 0 && lim > 0 && i < w; i++)
		if (rt->t[i] - rt->t[i - 1] > lim)
			report(r, HIL_DATA_EV_GAP, file, rt->line[i], -1, rt->t[i], rt->t[i] - rt->t[i - 1]);
	return rc;
}

static int parse_rows(csv_ctx *x, hil_data *d, const int *col_ch, size_t nc, hil_data_report *r,
		      hil_data_diag *dg, row_times *rt)
{
	ssize_t len;
	while ((len = next_line(x->f, &x->line, &x->cap, x->path, x->lineno + 1, dg)) > 0) {
		x->lineno++;
		r->lines++;
		if (x->line[0] == '#' || x->line[strspn(x->line, " \t\r\n")] == 0)
			continue;
		const char *s = x->line;
		double t = 0;
		for (size_t k = 0;; k++) {
			const char *e = s + strcspn(s, ",\n");
			int col = (int)(s - x->line) + 1;
			if (k >= nc)
				return fail(dg, x->path, (int)x->lineno, col, "",
					    "more fields than the header's %zu", nc);
			double v;
			int rc = parse_num(s, e, &v);
			const char *nm = k ? d->ch[col_ch[k]].name : "t";
			if (rc < 0 || (rc == 1 && k == 0))
				return fail(dg, x->path, (int)x->lineno, col, nm, "expected a finite number");
			if (k == 0 && fabs(v) > HIL_DATA_MAX_T_S)
				return fail(dg, x->path, (int)x->lineno, col, nm,
					    "%g s is past +-%g s (the year 2286): not a clock's time", v,
					    HIL_DATA_MAX_T_S);
			if (k == 0) {
				t = v;
				if (rt->n && t < rt->t[rt->n - 1])
					report(r, HIL_DATA_EV_BACKWARD, x->path, x->lineno, -1, t,
					       rt->t[rt->n - 1] - t);
				if ((rc = row_push(rt, t, x->lineno)) < 0)
					return rc;
			} else if (rc == 1)
				report(r, HIL_DATA_EV_MISSING, x->path, x->lineno, col_ch[k], t, 0);
			else if ((rc = sample(d, col_ch[k], t, v, x->lineno, x->path, r, 0)) < 0)
				return rc;
			if (*e != ',') {
				if (k + 1 != nc)
					return fail(dg, x->path, (int)x->lineno, (int)(e - x->line) + 1, "",
						    "%zu fields, the header has %zu", k + 1, nc);
				break;
			}
			s = e + 1;
		}
	}
	return len == -2 ? -EINVAL : 0;
}

int hil_data_read_csv_prefixed(const char *path, const char *prefix, const hil_data_opts *o,
			       hil_data *d, hil_data_report *r, hil_data_diag *dg)
{
	csv_ctx x = {.path = path};
	row_times rt = {0};
	int col_ch[CSV_MAX_COLS];
	size_t nc = 0;
	int rc;
	if (!(x.f = open_record(path, dg, &rc)))
		return rc;
	rc = parse_header(&x, prefix ? prefix : "", d, col_ch, &nc, dg);
	if (rc == 0)
		rc = parse_rows(&x, d, col_ch, nc, r, dg, &rt);
	if (rc == 0)
		rc = row_events(&rt, path, o, r);
	for (size_t k = 1; rc == 0 && k < nc; k++)
		rc = finish_chan(d, col_ch[k], 0, path, o, r);
	free(rt.t);
	free(rt.line);
	free(x.line);
	fclose(x.f);
	return rc;
}

int hil_data_read_csv(const char *path, const hil_data_opts *o, hil_data *d, hil_data_report *r,
		      hil_data_diag *dg)
{
	return hil_data_read_csv_prefixed(path, "", o, d, r, dg);
}

/* ------------------------------------------------------------ form (a) */

/* The channels of message m, created on its first frame. */
typedef struct msg_chans {
	const can_msgdef *m;
	int first;          /* channel index of signal 0 */
	double last_t;      /* stamp of its previous frame */
} msg_chans;

static int msg_channels(hil_data *d, const can_msgdef *m, msg_chans *tab, size_t *n_tab,
			size_t cap, msg_chans **mc)
{
	for (size_t i = 0; i < *n_tab; i++)
		if (tab[i].m == m) {
			*mc = &tab[i];
			return tab[i].first;
		}
	*mc = &tab[*n_tab];
	if (*n_tab == cap)
		return -ENOSPC;
	int first = (int)d->n_ch;
	for (size_t s = 0; s < m->n_sigs; s++) {
		char name[128];
		snprintf(name, sizeof name, "%s.%s", m->name, m->sigs[s].name);
		int ch = chan_add(d, name, m->sigs[s].unit);
		if (ch < 0)
			return ch;
	}
	tab[*n_tab].m = m, tab[*n_tab].first = first, tab[*n_tab].last_t = -INFINITY;
	(*n_tab)++;
	return first;
}

static int can_line(const char *path, unsigned ln, const char *line, const can_dbc *dbc,
		    hil_data *d, msg_chans *tab, size_t *n_tab, hil_data_report *r, hil_data_diag *dg)
{
	can_msg f;
	can_diag cd;
	char iface[32];
	memset(&cd, 0, sizeof cd);
	if (can_log_parse(line, &f, iface, sizeof iface, &cd) < 0)
		return fail(dg, path, (int)ln, cd.col, "", "%s", cd.msg);
	if (f.t_ns < 0)
		return fail(dg, path, (int)ln, 1, "", "expected a time stamp '(sec.usec)'");
	double t = (double)f.t_ns / 1e9; /* correctly rounded: as strtod of the stamp */
	if (f.flags & CAN_MSG_ERR) {
		r->error_frames++;
		return 0;
	}
	const can_msgdef *m = can_dbc_find_id(dbc, f.id, (f.flags & CAN_MSG_EFF) != 0);
	if (!m) {
		report(r, HIL_DATA_EV_UNKNOWN_ID, path, ln, -1, t, 0);
		return 0;
	}
	if (f.flags & CAN_MSG_RTR)
		return 0;
	double phys[CAN_MAX_SIGS];   /* the catalog holds no message with more */
	uint8_t act[CAN_MAX_SIGS];
	if (f.len < m->dlc)
		return fail(dg, path, (int)ln, 0, m->name, "frame of %u bytes, the catalog says %u",
			    f.len, m->dlc);
	int rc = can_msg_decode(m, &f, phys, act);
	if (rc < 0)
		return fail(dg, path, (int)ln, 0, m->name, "frame does not decode");
	msg_chans *mc;
	int first = msg_channels(d, m, tab, n_tab, HIL_DATA_MAX_MSGS, &mc);
	if (first == -ENOSPC)
		return fail(dg, path, (int)ln, 1, m->name, "a log of more than %d of the catalog's messages",
			    HIL_DATA_MAX_MSGS);
	if (first < 0)
		return fail(dg, path, (int)ln, 1, m->name, "out of memory");
	if (t < mc->last_t)
		report(r, HIL_DATA_EV_BACKWARD, path, ln, first, t, mc->last_t - t);
	else
		mc->last_t = t;
	for (size_t s = 0; s < m->n_sigs; s++) {
		if (!act[s])
			continue;
		if ((rc = sample(d, first + (int)s, t, phys[s], ln, path, r, 0)) < 0)
			return rc;
	}
	return 0;
}

int hil_data_read_can(const char *log_path, const can_dbc *dbc, const char *tracking_path,
		      const hil_data_opts *o, hil_data *d, hil_data_report *r, hil_data_diag *dg)
{
	msg_chans tab[HIL_DATA_MAX_MSGS];
	size_t n_tab = 0;
	char *line = NULL;
	size_t cap = 0;
	unsigned ln = 0;
	int rc = 0;
	FILE *f = open_record(log_path, dg, &rc);
	if (!f)
		return rc;
	ssize_t len;
	while (rc == 0 && (len = next_line(f, &line, &cap, log_path, ln + 1, dg)) > 0) {
		ln++;
		r->lines++;
		while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r'))
			line[--len] = 0;
		if (line[strspn(line, " \t")] == 0 || line[0] == '#')
			continue;
		rc = can_line(log_path, ln, line, dbc, d, tab, &n_tab, r, dg);
	}
	if (rc == 0 && len == -2)
		rc = -EINVAL;
	free(line);
	fclose(f);
	/* duplicates and gaps once per message: on its first signal's channel */
	for (size_t i = 0; rc == 0 && i < n_tab; i++)
		for (size_t k = 0; rc == 0 && k < tab[i].m->n_sigs; k++)
			rc = finish_chan(d, tab[i].first + (int)k, k == 0, log_path, o, r);
	if (rc == 0 && tracking_path)
		rc = hil_data_read_csv_prefixed(tracking_path, "tracking.", o, d, r, dg);
	return rc;
}

/* ---------------------------------------------------------- resampling */

double hil_data_at(const hil_data_chan *c, double t, size_t *hint, double *gap_s)
{
	if (c->n == 0) {
		*gap_s = INFINITY;
		return NAN;
	}
	if (t <= c->t_s[0] || c->n == 1) {
		*gap_s = t == c->t_s[0] ? 0 : INFINITY;
		return c->v[0];
	}
	if (t >= c->t_s[c->n - 1]) {
		*gap_s = t == c->t_s[c->n - 1] ? 0 : INFINITY;
		return c->v[c->n - 1];
	}
	size_t i = hint && *hint < c->n ? *hint : 0;
	if (c->t_s[i] > t)
		i = 0;
	while (i + 1 < c->n && c->t_s[i + 1] <= t)
		i++;
	if (hint)
		*hint = i;
	if (c->t_s[i] == t) {
		*gap_s = 0;
		return c->v[i];
	}
	double t0 = c->t_s[i], t1 = c->t_s[i + 1];
	*gap_s = t1 - t0;
	double a = (t - t0) / (t1 - t0);
	return c->v[i] + a * (c->v[i + 1] - c->v[i]);
}

int hil_data_resample(const hil_data *d, double t0_s, double dt_s, size_t n, double max_gap_s,
		      hil_data_grid *g)
{
	memset(g, 0, sizeof *g);
	if (!(dt_s > 0) || n == 0)
		return -EINVAL;
	g->v = malloc(n * (d->n_ch ? d->n_ch : 1) * sizeof *g->v);
	g->flag = calloc(n * (d->n_ch ? d->n_ch : 1), 1);
	if (!g->v || !g->flag) {
		hil_data_grid_free(g);
		return -ENOMEM;
	}
	g->t0_s = t0_s, g->dt_s = dt_s, g->n = n, g->n_ch = d->n_ch;
	for (size_t c = 0; c < d->n_ch; c++) {
		size_t hint = 0;
		for (size_t k = 0; k < n; k++) {
			double gap, t = t0_s + (double)k * dt_s;
			g->v[c * n + k] = hil_data_at(&d->ch[c], t, &hint, &gap);
			if (gap > max_gap_s) {
				g->flag[c * n + k] = 1;
				g->n_flagged++;
			}
		}
	}
	return 0;
}

void hil_data_grid_free(hil_data_grid *g)
{
	free(g->v);
	free(g->flag);
	memset(g, 0, sizeof *g);
}
