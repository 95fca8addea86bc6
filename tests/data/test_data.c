/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_data.c - measured data in and synthetic data out: the readers of
 * hil/data on both forms, their irregularity reports and the resampler, a
 * corpus of bad files, and `hil simulate` (round trip, form a against form
 * b, determinism, bad options).
 *
 * usage: test_data HIL_EXE SOURCE_ROOT BAD_FILE...
 */
#include "hil.h"
#include "hil_data.h"
#include "hil_replay.h"
#include "../check.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *g_hil, *g_root;
static char g_tmp[256];

static int sh(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int sh(const char *fmt, ...)
{
	char cmd[4096];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(cmd, sizeof cmd, fmt, ap);
	va_end(ap);
	int st = system(cmd);
	return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int simulate(const char *robot, const char *args, const char *dir)
{
	return sh("'%s' simulate '%s/configs/%s.yaml' %s --out '%s/%s' 2>/dev/null", g_hil, g_root,
		  robot, args, g_tmp, dir);
}

static char *slurp(const char *path, size_t *n)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	long len = ftell(f);
	fseek(f, 0, SEEK_SET);
	char *p = malloc((size_t)len + 1);
	if (p && fread(p, 1, (size_t)len, f) != (size_t)len) {
		free(p);
		p = NULL;
	}
	if (p)
		p[len] = 0;
	*n = (size_t)len;
	fclose(f);
	return p;
}

static int same_file(const char *a, const char *b)
{
	size_t na, nb;
	char *pa = slurp(a, &na), *pb = slurp(b, &nb);
	int same = pa && pb && na == nb && memcmp(pa, pb, na) == 0;
	free(pa);
	free(pb);
	return same;
}

static void path(char *buf, size_t n, const char *dir, const char *file)
{
	snprintf(buf, n, "%s/%s/%s", g_tmp, dir, file);
}

/* ------------------------------------------------------------ readers */

static void write_text(const char *p, const char *text)
{
	FILE *f = fopen(p, "w");
	fputs(text, f);
	fclose(f);
}

static void test_csv_irregular(void)
{
	char p[512];
	snprintf(p, sizeof p, "%s/irregular.csv", g_tmp);
	char text[8192] = "t [s],a [m],b [V]\n"
			  "0.00,0,10\n0.01,1,11\n0.02,2,12\n0.04,4,14\n"
			  "0.03,3,13\n"        /* line 6: backward */
			  "0.05,5,\n"          /* line 7: b missing */
			  "0.05,5.5,15.5\n";   /* line 8: duplicate, the later kept */
	for (int k = 6; k <= 20; k++) {
		char row[64];
		snprintf(row, sizeof row, "%.2f,%d,%d\n", k / 100.0, k, 10 + k);
		strcat(text, row);
	}
	strcat(text, "0.50,50,60\n");        /* line 24: after a gap of 0.3 s */
	write_text(p, text);
	hil_data d;
	hil_data_report r;
	hil_data_diag dg;
	hil_data_init(&d);
	hil_data_report_init(&r);
	int rc = hil_data_read_csv(p, NULL, &d, &r, &dg);
	CHECK(rc == 0, "read: %s", dg.msg);
	CHECK(d.n_ch == 2, "%zu channels", d.n_ch);
	CHECK(r.count[HIL_DATA_EV_BACKWARD] == 1, "backward %zu", r.count[HIL_DATA_EV_BACKWARD]);
	CHECK(r.count[HIL_DATA_EV_DUPLICATE] == 1, "duplicate %zu", r.count[HIL_DATA_EV_DUPLICATE]);
	CHECK(r.count[HIL_DATA_EV_GAP] == 1, "gap %zu", r.count[HIL_DATA_EV_GAP]);
	CHECK(r.count[HIL_DATA_EV_MISSING] == 1, "missing %zu", r.count[HIL_DATA_EV_MISSING]);
	CHECK(r.n_events == 4, "%zu events listed", r.n_events);
	for (size_t i = 0; i < r.n_events; i++) {
		const hil_data_event *e = &r.ev[i];
		unsigned want = e->kind == HIL_DATA_EV_BACKWARD ? 6 : e->kind == HIL_DATA_EV_MISSING ? 7
			      : e->kind == HIL_DATA_EV_DUPLICATE ? 8 : 24;
		CHECK(e->line == want, "%s at line %u, want %u", hil_data_ev_name(e->kind), e->line, want);
		if (e->kind == HIL_DATA_EV_GAP)
			CHECK_NEAR(e->dt_s, 0.30, 1e-12, "gap length");
	}
	const hil_data_chan *a = &d.ch[hil_data_find(&d, "a")];
	CHECK(strcmp(a->unit, "m") == 0, "unit %s", a->unit);
	CHECK(a->n == 22, "a: %zu samples", a->n);
	for (size_t i = 1; i < a->n; i++)
		CHECK(a->t_s[i] > a->t_s[i - 1], "a sorted at %zu", i);
	size_t hint = 0;
	double gap;
	CHECK_NEAR(hil_data_at(a, 0.05, &hint, &gap), 5.5, 1e-12, "duplicate: the later wins");
	CHECK_NEAR(hil_data_at(a, 0.035, &hint, &gap), 3.5, 1e-9, "linear interpolation");
	hil_data_grid g;
	CHECK(hil_data_resample(&d, 0, 0.01, 51, 0.05, &g) == 0, "resample");
	int ia = hil_data_find(&d, "a");
	CHECK(g.n_ch == 2 && g.n == 51, "grid %zux%zu", g.n_ch, g.n);
	size_t fl = 0;
	for (size_t k = 0; k < g.n; k++)
		fl += g.flag[(size_t)ia * g.n + k];
	CHECK(fl == 29, "flagged across the gap: %zu, want 29", fl);
	CHECK_NEAR(g.v[(size_t)ia * g.n + 35], 35, 1e-9, "a at 0.35 across the gap");
	CHECK_NEAR(g.v[(size_t)ia * g.n + 12], 12, 1e-9, "a at 0.12");
	hil_data_grid_free(&g);
	hil_data_free(&d);
}

/* Rows in reverse order: every one counted, the channel sorted. */
static void test_csv_reversed(void)
{
	char p[512];
	snprintf(p, sizeof p, "%s/reversed.csv", g_tmp);
	FILE *f = fopen(p, "w");
	fprintf(f, "t [s],x [m]\n");
	for (int k = 999; k >= 0; k--)
		fprintf(f, "%.3f,%d\n", k * 0.001, k);
	fclose(f);
	hil_data d;
	hil_data_report r;
	hil_data_diag dg;
	hil_data_init(&d);
	hil_data_report_init(&r);
	CHECK(hil_data_read_csv(p, NULL, &d, &r, &dg) == 0, "read: %s", dg.msg);
	CHECK(r.count[HIL_DATA_EV_BACKWARD] == 999, "backward %zu", r.count[HIL_DATA_EV_BACKWARD]);
	CHECK(r.n_events == HIL_DATA_MAX_EVENTS && r.events_unlisted == 999 - HIL_DATA_MAX_EVENTS,
	      "listed %zu, unlisted %zu", r.n_events, r.events_unlisted);
	CHECK(r.ev[0].line == 3, "first backward at line %u", r.ev[0].line);
	size_t bad = 0;
	for (size_t i = 0; i < d.ch[0].n; i++)
		bad += d.ch[0].v[i] != (double)i || d.ch[0].line[i] != 1001 - i;
	CHECK(d.ch[0].n == 1000 && bad == 0, "sorted: %zu out of place", bad);
	hil_data_free(&d);
}

static void put(FILE *f, const can_msgdef *m, double t, double depth, int alive)
{
	double v[8] = {0};
	v[0] = 101325 + 9810 * depth, v[1] = depth, v[2] = 20, v[3] = alive & 15;
	can_msg fr;
	char line[128];
	memset(&fr, 0, sizeof fr);
	can_msg_encode(m, v, CAN_RANGE_CLAMP, &fr, NULL);
	fr.t_ns = (int64_t)llround(t * 1e9);
	can_log_format(&fr, "vcan0", line, sizeof line);
	fprintf(f, "%s\n", line);
}

static void test_can_irregular(void)
{
	char p[512], dbcp[512];
	snprintf(p, sizeof p, "%s/irregular.log", g_tmp);
	snprintf(dbcp, sizeof dbcp, "%s/configs/manta.dbc", g_root);
	can_dbc *dbc;
	can_diag cd;
	CHECK(can_dbc_load(dbcp, &dbc, &cd) == 0, "dbc: %s", cd.msg);
	const can_msgdef *m = can_dbc_find_name(dbc, "Depth");
	FILE *f = fopen(p, "w");
	unsigned line = 0, want_back = 0, want_dup = 0, want_gap = 0, want_unk = 0;
	for (int k = 0; k < 50; k++) {
		if (k >= 20 && k < 25)
			continue;     /* a gap of 0.12 s */
		double t = (k < 40 ? k : k + 20) * 0.02;
		if (k == 10) {        /* swapped with the next */
			put(f, m, t + 0.02, 0.1, k + 1), line++;
			put(f, m, t, 0.1, k), line++;
			want_back = line;
			k++;
			continue;
		}
		put(f, m, t, 0.1 + 0.001 * k, k), line++;
		if (k == 30)
			put(f, m, t, 0.2, k), line++, want_dup = line;
		if (k == 40)
			want_gap = line;
		if (k == 5)
			fprintf(f, "(%.6f) vcan0 7FF#00\n", t), line++, want_unk = line;
	}
	fclose(f);
	hil_data d;
	hil_data_report r;
	hil_data_diag dg;
	hil_data_init(&d);
	hil_data_report_init(&r);
	int rc = hil_data_read_can(p, dbc, NULL, NULL, &d, &r, &dg);
	CHECK(rc == 0, "read: %s:%d: %s", dg.file, dg.line, dg.msg);
	CHECK(r.count[HIL_DATA_EV_BACKWARD] == 1, "backward %zu", r.count[HIL_DATA_EV_BACKWARD]);
	CHECK(r.count[HIL_DATA_EV_DUPLICATE] == 1, "duplicate %zu", r.count[HIL_DATA_EV_DUPLICATE]);
	CHECK(r.count[HIL_DATA_EV_GAP] == 2, "gaps %zu (0.12 s and 0.42 s)", r.count[HIL_DATA_EV_GAP]);
	CHECK(r.count[HIL_DATA_EV_UNKNOWN_ID] == 1, "unknown %zu", r.count[HIL_DATA_EV_UNKNOWN_ID]);
	for (size_t i = 0; i < r.n_events; i++) {
		const hil_data_event *e = &r.ev[i];
		if (e->kind == HIL_DATA_EV_BACKWARD)
			CHECK(e->line == want_back, "backward at %u, want %u", e->line, want_back);
		if (e->kind == HIL_DATA_EV_DUPLICATE)
			CHECK(e->line == want_dup, "duplicate at %u, want %u", e->line, want_dup);
		if (e->kind == HIL_DATA_EV_UNKNOWN_ID)
			CHECK(e->line == want_unk, "unknown at %u, want %u", e->line, want_unk);
		if (e->kind == HIL_DATA_EV_GAP && e->dt_s > 0.3)
			CHECK(e->line == want_gap, "gap at %u, want %u", e->line, want_gap);
	}
	int ch = hil_data_find(&d, "Depth.Depth_Depth");
	CHECK(ch >= 0 && strcmp(d.ch[ch].unit, "m") == 0, "Depth.Depth_Depth [m]");
	if (ch >= 0) {
		const hil_data_chan *c = &d.ch[ch];
		CHECK(c->n == 45, "%zu samples", c->n);
		for (size_t i = 1; i < c->n; i++)
			CHECK(c->t_s[i] > c->t_s[i - 1], "sorted at %zu", i);
	}
	hil_data_free(&d);
	can_dbc_free(dbc);
}

/* Each bad file's first line: "# expect: LINE [TEXT]". */
static void test_bad(int n, char **files)
{
	char dbcp[512];
	snprintf(dbcp, sizeof dbcp, "%s/configs/manta.dbc", g_root);
	can_dbc *dbc;
	can_diag cd;
	if (can_dbc_load(dbcp, &dbc, &cd)) {
		CHECK(0, "dbc");
		return;
	}
	CHECK(n >= 10, "%d bad files", n);
	for (int i = 0; i < n; i++) {
		size_t len;
		char *text = slurp(files[i], &len);
		int want = 0;
		char sub[128] = "";
		if (text)
			text[strcspn(text, "\n")] = 0;
		if (!text || sscanf(text, "# expect: %d %127[^\n]", &want, sub) < 1) {
			CHECK(0, "%s: no '# expect:' line", files[i]);
			free(text);
			continue;
		}
		free(text);
		hil_data d;
		hil_data_report r;
		hil_data_diag dg;
		memset(&dg, 0, sizeof dg);
		hil_data_init(&d);
		hil_data_report_init(&r);
		size_t fl = strlen(files[i]);
		int rc = fl > 4 && strcmp(files[i] + fl - 4, ".log") == 0
				 ? hil_data_read_can(files[i], dbc, NULL, NULL, &d, &r, &dg)
				 : hil_data_read_csv(files[i], NULL, &d, &r, &dg);
		char msg[512];
		snprintf(msg, sizeof msg, "%s: %s", dg.field, dg.msg);
		CHECK(rc < 0, "%s accepted", files[i]);
		CHECK(dg.line == want, "%s: error at line %d, want %d (%s)", files[i], dg.line, want, msg);
		CHECK(!sub[0] || strstr(msg, sub), "%s: '%s' lacks '%s'", files[i], msg, sub);
		CHECK(strcmp(dg.file, files[i]) == 0, "%s: diag names %s", files[i], dg.file);
		hil_data_free(&d);
	}
	can_dbc_free(dbc);
}

/* ----------------------------------------------------------- simulate */

/* data.csv read back equals the file's own numbers. */
static void test_round_trip(void)
{
	char p[512];
	CHECK(simulate("manta", "--seed 5 --duration 2 --set delay.delay_s=0.01", "rt") == 0, "simulate");
	path(p, sizeof p, "rt", "data.csv");
	hil_data d;
	hil_data_report r;
	hil_data_diag dg;
	hil_data_init(&d);
	hil_data_report_init(&r);
	CHECK(hil_data_read_csv(p, NULL, &d, &r, &dg) == 0, "read: %s", dg.msg);
	size_t ev = 0;
	for (int k = 0; k < HIL_DATA_EV_N; k++)
		ev += r.count[k];
	CHECK(ev == 0, "%zu irregularities in simulated data", ev);
	CHECK(hil_data_find(&d, "motor_v.L1") >= 0 && hil_data_find(&d, "enc_counts.L1") >= 0,
	      "outputs and commands present");
	FILE *f = fopen(p, "r");
	char line[65536];
	size_t row = 0, bad = 0;
	CHECK(fgets(line, sizeof line, f) != NULL, "header");
	while (fgets(line, sizeof line, f)) {
		char *s = line, *end;
		strtod(s, &end);
		for (size_t c = 0; c < d.n_ch; c++) {
			s = end + 1;
			double v = strtod(s, &end);
			if (d.ch[c].n <= row || d.ch[c].v[row] != v)
				bad++;
		}
		row++;
	}
	fclose(f);
	/* record.state_rate_hz is 100, but the crank commands come every 5 ms:
	 * the rows are at 200 Hz so that every command is in the file */
	CHECK(row == 401, "%zu rows (200 Hz x 2 s + 1)", row);
	CHECK(bad == 0, "%zu values differ", bad);
	path(p, sizeof p, "rt", "truth.json");
	size_t n;
	char *t = slurp(p, &n);
	CHECK(t && strstr(t, "\"delay.delay_s\": 0.01") && strstr(t, "\"seed\": 5"), "truth.json: %s",
	      t ? t : "(none)");
	/* a nominal run: every feedback value within its signal's range */
	CHECK(t && strstr(t, "\"feedback_clamped\": 0,") && strstr(t, "\"feedback_not_encoded\": 0,"),
	      "truth.json feedback losses: %s", t ? t : "(none)");
	CHECK(t && strstr(t, "\"data_rate_hz\": 200,") && strstr(t, "\"commands_lost\": false,"),
	      "truth.json data rate: %s", t ? t : "(none)");
	free(t);
	hil_data_free(&d);
	/* rows asked for slower than the commands: written, warned, and said */
	CHECK(simulate("manta", "--seed 5 --duration 1 --state-rate 100", "rt100") == 0, "simulate 100 Hz");
	path(p, sizeof p, "rt100", "truth.json");
	t = slurp(p, &n);
	CHECK(t && strstr(t, "\"data_rate_hz\": 100,") && strstr(t, "\"commands_lost\": true,"),
	      "truth.json at 100 Hz: %s", t ? t : "(none)");
	free(t);
	/* a rate that is no whole number of ticks: refused before anything is written */
	CHECK(simulate("manta", "--seed 5 --duration 1 --state-rate 300", "rt300") == 2,
	      "--state-rate 300 refused with exit status 2");
	snprintf(p, sizeof p, "%s/rt300", g_tmp);
	CHECK(access(p, F_OK) != 0, "nothing written for a refused rate (no %s)", p);
	CHECK(simulate("manta", "--seed 5 --duration 1 --form a --tracking-rate 30", "tr30") == 2,
	      "--tracking-rate 30 refused with exit status 2");
}

/* Form (a) decoded = form (b) of the same seed within the DBC resolution. */
static void compare_forms(const char *robot)
{
	char pa[512], pb[512], pt[512], cfgp[512];
	char da[32], db[32];
	snprintf(da, sizeof da, "fa_%s", robot);
	snprintf(db, sizeof db, "fb_%s", robot);
	CHECK(simulate(robot, "--seed 11 --duration 2 --form a", da) == 0, "simulate a");
	CHECK(simulate(robot, "--seed 11 --duration 2 --form b --state-rate 1000", db) == 0, "simulate b");
	path(pa, sizeof pa, da, "can.log");
	path(pt, sizeof pt, da, "tracking.csv");
	path(pb, sizeof pb, db, "data.csv");
	snprintf(cfgp, sizeof cfgp, "%s/configs/%s.yaml", g_root, robot);
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	CHECK(hil_config_load(cfgp, c, &cd) == 0, "config: %s", cd.msg);
	hil_data a, b;
	hil_data_report ra, rb;
	hil_data_diag dg;
	hil_data_init(&a), hil_data_init(&b);
	hil_data_report_init(&ra), hil_data_report_init(&rb);
	CHECK(hil_data_read_can(pa, c->dbc, pt, NULL, &a, &ra, &dg) == 0, "read a: %s:%d %s", dg.file,
	      dg.line, dg.msg);
	CHECK(hil_data_read_csv(pb, NULL, &b, &rb, &dg) == 0, "read b: %s", dg.msg);
	CHECK(ra.count[HIL_DATA_EV_BACKWARD] == 0 && ra.count[HIL_DATA_EV_UNKNOWN_ID] == 0 &&
	      ra.count[HIL_DATA_EV_GAP] == 0, "form a irregular");
	size_t compared = 0, off = 0;
	/* feedback frames (plant outputs) and command frames (plant inputs) */
	for (int dir = 0; dir < 2; dir++) {
		size_t nm = dir ? c->n_rx : c->n_tx;
		for (size_t i = 0; i < nm; i++) {
			const can_msgdef *m = dir ? c->rx[i].msg : c->tx[i].msg;
			size_t nb = dir ? c->rx[i].n : c->tx[i].n;
			for (size_t k = 0; k < nb; k++) {
				const hil_bind *bd = dir ? &c->rx[i].b[k] : &c->tx[i].b[k];
				if (!dir && (size_t)bd->port >= c->ops->n_out)
					continue; /* the bridge's own count: no plant column in data.csv */
				const can_sigdef *sd = &m->sigs[bd->sig];
				const char *port = dir ? c->ops->in[bd->port].name : hil_out_port_name(c->ops, bd->port);
				char name[160];
				snprintf(name, sizeof name, "%s.%s", m->name, sd->name);
				int ia = hil_data_find(&a, name), ib = hil_data_find(&b, port);
				CHECK(ia >= 0 && ib >= 0, "%s / %s", name, port);
				if (ia < 0 || ib < 0)
					continue;
				double tol = 0.5 * fabs(sd->factor * bd->scale) * (1 + 1e-9) + 1e-12;
				const hil_data_chan *ca = &a.ch[ia], *cb = &b.ch[ib];
				size_t hint = 0;
				for (size_t j = 0; j < ca->n; j++) {
					double gap, vb = hil_data_at(cb, ca->t_s[j], &hint, &gap);
					if (!can_sig_in_range(sd, (vb - bd->offset) / bd->scale))
						continue;  /* clamped on the bus */
					double va = ca->v[j] * bd->scale + bd->offset;
					compared++;
					if (!(fabs(va - vb) <= tol + 1e-12 * fabs(vb))) {
						if (off++ < 5)
							printf("  %s at %.6f: %.9g vs %s %.9g (tol %g)\n", name,
							       ca->t_s[j], va, port, vb, tol);
					}
				}
			}
		}
	}
	CHECK(compared > 1000, "%s: %zu samples compared", robot, compared);
	CHECK(off == 0, "%s: %zu samples outside the DBC resolution", robot, off);
	int tx = hil_data_find(&a, "tracking.x");
	CHECK(tx >= 0 && a.ch[tx].n == 51, "tracking.x: %zu rows", tx >= 0 ? a.ch[tx].n : 0);
	hil_data_free(&a), hil_data_free(&b);
	hil_config_free(c);
	free(c);
}

static void test_determinism(void)
{
	char a[512], b[512];
	CHECK(simulate("manta", "--seed 9 --duration 1 --form a", "da1") == 0, "a1");
	CHECK(simulate("manta", "--seed 9 --duration 1 --form a", "da2") == 0, "a2");
	CHECK(simulate("manta", "--seed 10 --duration 1 --form a", "da3") == 0, "a3");
	CHECK(simulate("fish", "--seed 9 --duration 1", "db1") == 0, "b1");
	CHECK(simulate("fish", "--seed 9 --duration 1", "db2") == 0, "b2");
	path(a, sizeof a, "da1", "can.log"), path(b, sizeof b, "da2", "can.log");
	CHECK(same_file(a, b), "same seed, same can.log");
	path(b, sizeof b, "da3", "can.log");
	CHECK(!same_file(a, b), "another seed, another can.log");
	path(a, sizeof a, "da1", "tracking.csv"), path(b, sizeof b, "da2", "tracking.csv");
	CHECK(same_file(a, b), "same tracking.csv");
	path(a, sizeof a, "db1", "data.csv"), path(b, sizeof b, "db2", "data.csv");
	CHECK(same_file(a, b), "same seed, same data.csv");
}

/* Replay of a simulated record with its own seed: the same trajectory. */
static double replay_max(const char *robot, const char *dir, int form_a, uint64_t seed,
			 const char *port, double *rms)
{
	char cfgp[512], p[512], pt[512];
	snprintf(cfgp, sizeof cfgp, "%s/configs/%s.yaml", g_root, robot);
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	double worst = -1;
	*rms = NAN;
	if (hil_config_load(cfgp, c, &cd)) {
		CHECK(0, "config %s", cd.msg);
		free(c);
		return -1;
	}
	hil_data d;
	hil_data_report r;
	hil_data_diag dg;
	hil_data_init(&d);
	hil_data_report_init(&r);
	path(p, sizeof p, dir, form_a ? "can.log" : "data.csv");
	path(pt, sizeof pt, dir, "tracking.csv");
	int rc = form_a ? hil_data_read_can(p, c->dbc, pt, NULL, &d, &r, &dg)
			: hil_data_read_csv(p, NULL, &d, &r, &dg);
	CHECK(rc == 0, "read %s: %s", p, dg.msg);
	hil_replay_opts o = {.seed_set = 1, .seed = seed};
	hil_replay_result res;
	char err[256];
	rc = hil_replay_open_loop(c, &d, &o, &res, err, sizeof err);
	CHECK(rc == 0, "replay %s: %s", dir, err);
	if (rc == 0) {
		CHECK(res.n_inputs_found == c->ops->n_in || form_a, "%zu inputs found", res.n_inputs_found);
		CHECK(res.n_ch >= 5, "%zu residual channels", res.n_ch);
		worst = 0;
		for (size_t i = 0; i < res.n_ch; i++) {
			const hil_replay_chan *ch = &res.ch[i];
			if (port && strcmp(ch->port, port))
				continue;
			/* in units of the DBC resolution for form a, absolute for b */
			double q = 1;
			if (form_a) {
				int ix = hil_data_find(&d, ch->source);
				(void)ix;
				for (size_t m = 0; m < c->n_tx; m++)
					for (size_t k = 0; k < c->tx[m].n; k++)
						if (strcmp(hil_out_port_name(c->ops, c->tx[m].b[k].port), ch->port) == 0)
							q = 0.5 * fabs(c->tx[m].msg->sigs[c->tx[m].b[k].sig].factor *
								       c->tx[m].b[k].scale) * (1 + 1e-9) + 1e-12;
			}
			for (size_t j = 0; j < ch->n; j++) {
				double e = fabs(ch->resid[j]) / q;
				if (form_a && fabs(ch->resid[j]) <= q)
					e = 0;
				worst = fmax(worst, e);
			}
			if (port)
				*rms = ch->rms;
		}
		hil_replay_free(&res);
	}
	hil_data_free(&d);
	hil_config_free(c);
	free(c);
	return worst;
}

static void test_replay(void)
{
	double rms;
	CHECK(simulate("manta", "--seed 5 --duration 2 --state-rate 1000", "rp_b") == 0, "sim b");
	CHECK(simulate("manta", "--seed 5 --duration 2 --form a", "rp_a") == 0, "sim a");
	CHECK(simulate("fish", "--seed 5 --duration 2 --state-rate 1000", "rp_fb") == 0, "sim fish b");
	CHECK(simulate("manta", "--seed 5 --duration 2 --state-rate 1000 --set delay.delay_s=0.05",
		       "rp_d") == 0, "sim delay");
	double w = replay_max("manta", "rp_b", 0, 5, NULL, &rms);
	CHECK(w == 0, "manta form b replayed with its seed: residual %g", w);
	w = replay_max("fish", "rp_fb", 0, 5, NULL, &rms);
	CHECK(w == 0, "fish form b replayed with its seed: residual %g", w);
	w = replay_max("manta", "rp_a", 1, 5, NULL, &rms);
	CHECK(w == 0, "manta form a replayed: residual beyond the DBC resolution (%g)", w);
	double rms0, rmsd;
	replay_max("manta", "rp_b", 0, 6, "enc_counts.L1", &rms0);
	replay_max("manta", "rp_d", 0, 5, "enc_counts.L1", &rmsd);
	CHECK(rms0 < 1 && rmsd > 5 * (rms0 + 1), "delay shows in the residual: %g counts vs %g", rmsd, rms0);
}

/* ------------------------------------------------------- bench stamps */

/* Commands stamped this much earlier than they came [s]: a host whose
 * receive stamps lie (only the bridge's applied.csv then places them). */
static double g_cmd_shift;

/* hil simulate's fish log (on the ticks) restamped as a bridge on a host
 * sends it: a tick's frames at the end of the step before it, 50-650 us
 * after the grid's tick, with late wake-ups (some past a whole tick, which
 * skip ticks and push the grid on for good), a command arriving before the
 * wake-up of the step that applies it.  ref[] keeps each line's tick.  With
 * syncs the frames must come back on their ticks exactly; without them (the
 * grid method) on a grid with a constant offset, jitter kept under a tick. */
static int restamp(const char *in, const char *out, int syncs, int jitter, int *ref, int nref,
		   int *n_lost)
{
	FILE *f = fopen(in, "r"), *g = fopen(out, "w");
	if (!f || !g)
		return -1;
	char l[256], last_cmd[256] = "";
	int n = 0, last_k = -1, lost_done = 0;
	double skew = 0, wake = 0, within = 0, sync_at = 0;
	unsigned seed = 12345;
	*n_lost = 0;
	while (fgets(l, sizeof l, f)) {
		double t;
		char id[8];
		if (sscanf(l, "(%lf) %*s %7[0-9A-F]#", &t, id) != 2)
			continue;
		int k = (int)lround(t * 1000), cmd = !strcmp(id, "100") || !strcmp(id, "010");
		if (!strcmp(id, "141") && k == 13 && !lost_done) {   /* a frame lost */
			lost_done = 1, (*n_lost)++;
			continue;
		}
		if (k != last_k && k % 100 == 40 && last_cmd[0]) {
			/* a command applied at tick 39, which sends no frame: it came
			 * after those of tick 38, 0.2 ms before the wake-up (past the
			 * wake-ups' jitter: within it, it may land a tick early) */
			fprintf(g, "(%.6f%s", 0.999 + (k - 2) * 1e-3 + skew + 0.0008 - g_cmd_shift,
				strchr(last_cmd, ')'));
			if (n < nref)
				ref[n++] = k - 1;
		}
		if (cmd && !strcmp(id, "100"))
			snprintf(last_cmd, sizeof last_cmd, "%s", l);
		if (k != last_k) {   /* a new tick: its step's wake-up */
			seed = seed * 1103515245u + 12345u;
			double u = (double)(seed >> 8) / 16777216.0;
			wake = jitter && u < 0.03 ? 0.0012 + 0.004 * u / 0.03 : 0.0006 * u;
			within = 0, last_k = k;
		}
		double st;
		if (cmd) {   /* after the sync it answers, before the next wake-up */
			st = sync_at + 0.00008 - g_cmd_shift;
		} else {
			st = 0.999 + (k - 1) * 1e-3 + skew + 0.00005 + wake + within;
			within += 0.00002;
			if (!strcmp(id, "020"))
				sync_at = st;
		}
		if (!cmd && jitter && wake > 0.001 && within == 0.00002)
			skew += 0.001 * ceil(wake / 0.001);   /* an overrun: the grid moves on */
		if (!strcmp(id, "020") && !syncs)
			continue;   /* a log without them: the sync still sets when commands come */
		const char *rest = strchr(l, ')');
		fprintf(g, "(%.6f%s", st, rest);
		if (n < nref)
			ref[n++] = k;
	}
	fclose(f);
	fclose(g);
	return n;
}

static void test_sync_ticks(void)
{
	char cfgp[512], a[512], b[512];
	CHECK(simulate("fish", "--seed 5 --duration 2 --form a", "st_a") == 0, "simulate fish form a");
	snprintf(cfgp, sizeof cfgp, "%s/configs/fish.yaml", g_root);
	path(a, sizeof a, "st_a", "can.log");
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	CHECK(hil_config_load(cfgp, c, &cd) == 0, "config: %s", cd.msg);
	static int ref[20000];
	for (int v = 0; v < 3; v++) {   /* syncs + jitter, syncs + skips, no syncs (grid) */
		int syncs = v < 2, jitter = v == 1, lost;
		snprintf(b, sizeof b, "%s/st_%d.log", g_tmp, v);
		int nref = restamp(a, b, syncs, jitter, ref, 20000, &lost);
		CHECK(nref > 1000, "restamped %d lines", nref);
		hil_data d;
		hil_data_report r;
		hil_data_diag dg;
		hil_data_init(&d);
		hil_data_report_init(&r);
		CHECK(hil_data_read_can(b, c->dbc, NULL, NULL, &d, &r, &dg) == 0, "read: %s", dg.msg);
		hil_sync_info si;
		hil_snap_info sn;
		CHECK(hil_replay_sync_ticks(c, &d, &si) == 0, "sync ticks");
		CHECK(si.applied == syncs, "variant %d: sync method applied %d", v, si.applied);
		if (!syncs) {
			CHECK(hil_replay_snap_stamps(c, &d, &sn) == 0 && sn.snapped, "grid method snapped");
		} else {
			CHECK(si.n_dropped == 0 && si.n_sync == 401, "variant %d: %zu syncs, %zu dropped", v,
			      si.n_sync, si.n_dropped);
			if (jitter)
				CHECK(si.max_shift_s > 0.005, "skipped ticks moved the stamps by %g s", si.max_shift_s);
		}
		/* every sample of a frame the bridge sends or receives on its own
		 * tick, all at one offset */
		double off = NAN;
		size_t n = 0, bad = 0;
		for (size_t i = 0; i < d.n_ch; i++) {
			const hil_data_chan *ch = &d.ch[i];
			if (strncmp(ch->name, "tracking", 8) == 0)
				continue;
			for (size_t j = 0; j < ch->n; j++) {
				unsigned ln = ch->line[j];
				if (ln < 1 || (int)ln > nref)
					continue;
				double o = ch->t_s[j] - ref[ln - 1] * 1e-3;
				if (isnan(off))
					off = o;
				bad += fabs(o - off) > 1e-7;
				n++;
			}
		}
		CHECK(n > 2000 && bad == 0, "variant %d: %zu of %zu samples off their tick", v, bad, n);
		hil_data_free(&d);
	}
	hil_config_free(c);
	free(c);
}

/* The bridge's own record: applied.csv gives each command's tick, so
 * commands stamped 5 ms earlier than they came (the stamps alone put a few
 * dozen of them on other ticks) all land on their ticks, and a frame the
 * bridge rejected is left out. */
static void test_applied_ticks(void)
{
	char cfgp[512], a[512], b[512], ap[512];
	CHECK(simulate("fish", "--seed 5 --duration 2 --form a", "st_b") == 0, "simulate fish form a");
	snprintf(cfgp, sizeof cfgp, "%s/configs/fish.yaml", g_root);
	path(a, sizeof a, "st_b", "can.log");
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	CHECK(hil_config_load(cfgp, c, &cd) == 0, "config: %s", cd.msg);
	static int ref[20000];
	snprintf(b, sizeof b, "%s/ap.log", g_tmp);
	int lost;
	g_cmd_shift = 0.005;
	int nref = restamp(a, b, 1, 1, ref, 20000, &lost);
	g_cmd_shift = 0;
	CHECK(nref > 1000, "restamped %d lines", nref);
	/* applied.csv for the command lines (ids 100, 010), the tenth rejected */
	snprintf(ap, sizeof ap, "%s/ap_applied.csv", g_tmp);
	FILE *f = fopen(b, "r"), *g = fopen(ap, "w");
	CHECK(f && g, "open %s, %s", b, ap);
	fprintf(g, "can_log_line,tick,result\n");
	char l[256];
	unsigned ln = 0, n_cmd = 0, rejected_line = 0;
	while (fgets(l, sizeof l, f)) {
		ln++;
		if (!strstr(l, " 100#") && !strstr(l, " 010#"))
			continue;
		n_cmd++;
		int rej = n_cmd == 10;
		if (rej)
			rejected_line = ln;
		fprintf(g, "%u,%d,%s\n", ln, ref[ln - 1], rej ? "rejected" : "applied");
	}
	fclose(f);
	fclose(g);
	hil_applied apl;
	hil_data_diag dg;
	CHECK(hil_applied_read(ap, &apl, &dg) == 0 && apl.n == n_cmd, "applied.csv read: %s (%zu of %u)",
	      dg.msg, apl.n, n_cmd);
	for (int with = 0; with < 2; with++) {
		hil_data d;
		hil_data_report r;
		hil_data_init(&d);
		hil_data_report_init(&r);
		CHECK(hil_data_read_can(b, c->dbc, NULL, NULL, &d, &r, &dg) == 0, "read: %s", dg.msg);
		hil_sync_info si;
		CHECK(hil_replay_sync_ticks_applied(c, &d, with ? &apl : NULL, &si) == 0 && si.applied,
		      "sync ticks");
		double off = NAN;
		size_t n = 0, bad = 0, seen_rejected = 0;
		for (size_t i = 0; i < d.n_ch; i++) {
			const hil_data_chan *ch = &d.ch[i];
			for (size_t j = 0; j < ch->n; j++) {
				unsigned l2 = ch->line[j];
				if (l2 < 1 || (int)l2 > nref)
					continue;
				seen_rejected += l2 == rejected_line;
				double o = ch->t_s[j] - ref[l2 - 1] * 1e-3;
				if (isnan(off))
					off = o;
				bad += fabs(o - off) > 1e-7;
				n++;
			}
		}
		if (with) {
			CHECK(n > 2000 && bad == 0, "with applied.csv: %zu of %zu samples off their tick", bad, n);
			CHECK(si.n_cmd_exact == n_cmd - 1 && si.n_not_applied == 1 && !seen_rejected,
			      "applied.csv: %zu exact, %zu not applied (want %u, 1), rejected frame kept %zu",
			      si.n_cmd_exact, si.n_not_applied, n_cmd - 1, seen_rejected);
			CHECK(si.n_cmd_moved >= 10, "the lying stamps would have moved only %zu of %u",
			      si.n_cmd_moved, n_cmd);
		} else {
			CHECK(bad >= 10, "without applied.csv the lying stamps must show: %zu off", bad);
		}
		hil_data_free(&d);
	}
	hil_applied_free(&apl);
	/* applied.csv that does not read as one: file and line */
	static const struct { const char *text; int line; } badf[] = {
		{"can_log_line,tick\n", 1},
		{"can_log_line,tick,result\n1,2,applied\n1,3,applied\n", 3},
		{"can_log_line,tick,result\n1,5,applied\n2,4,applied\n", 3},
		{"can_log_line,tick,result\n1,5,maybe\n", 2},
		{"can_log_line,tick,result\n1,5,applied", 2},
		{"can_log_line,tick,result\n-3,5,applied\n", 2},
	};
	for (size_t k = 0; k < sizeof badf / sizeof badf[0]; k++) {
		g = fopen(ap, "w");
		fputs(badf[k].text, g);
		fclose(g);
		CHECK(hil_applied_read(ap, &apl, &dg) == -EBADMSG && dg.line == badf[k].line &&
			      strstr(dg.file, "ap_applied.csv"),
		      "bad applied.csv %zu: line %d (want %d): %s", k, dg.line, badf[k].line, dg.msg);
	}
	hil_config_free(c);
	free(c);
}

static void test_bad_options(void)
{
	CHECK(simulate("manta", "--set nosuch.param=1", "x") == 2, "unknown --set");
	CHECK(simulate("manta", "--set delay.delay_s=5", "x") == 2, "--set out of range");
	CHECK(simulate("manta", "--set delay.delay_s=abc", "x") == 2, "--set not a number");
	CHECK(simulate("manta", "--form c", "x") == 2, "--form c");
	CHECK(simulate("manta", "--duration -1", "x") == 2, "--duration -1");
	CHECK(simulate("manta", "--schedule /nonexistent.sched", "x") == 2, "missing schedule");
	CHECK(sh("'%s' simulate --help >/dev/null", g_hil) == 0, "--help");
}

int main(int argc, char **argv)
{
	if (argc < 3) {
		fprintf(stderr, "usage: test_data HIL_EXE SOURCE_ROOT BAD_FILE...\n");
		return 2;
	}
	g_hil = argv[1], g_root = argv[2];
	snprintf(g_tmp, sizeof g_tmp, "test-data-XXXXXX");
	if (!mkdtemp(g_tmp)) {
		perror("mkdtemp");
		return 1;
	}
	test_csv_irregular();
	test_csv_reversed();
	test_can_irregular();
	test_bad(argc - 3, argv + 3);
	test_applied_ticks();
	test_round_trip();
	compare_forms("manta");
	compare_forms("fish");
	test_determinism();
	test_replay();
	test_sync_ticks();
	test_bad_options();
	int rc = check_done("test_data");
	if (rc == 0)
		sh("rm -rf '%s'", g_tmp);
	return rc;
}
