/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_sched.c - setpoint schedules: the format, holding and carrying values,
 * gains header lines, enum and 'off' values, and every bad line rejected at
 * its line and column with a message naming the field.
 */
#include "ctrl.h"
#include "../check.h"

#include <string.h>

enum { K_F, K_BETA, K_DEPTH, K_MODE, N_KEYS };
static const char *const modes[] = {"spin", "sine", "burst", "rest", NULL};
static const ctrl_key keys[N_KEYS] = {
	{"f", "Hz", 0, 5, NULL, 0, 0, ""},
	{"beta", "deg", -180, 180, NULL, 0, 45, ""},
	{"depth", "m", 0, 16, NULL, 1, NAN, ""},
	{"mode", "", 0, 3, modes, 0, 3, ""},
};
static const ctrl_key gkeys[2] = {
	{"kp", "V/rad", 0, 100, NULL, 0, 30, ""},
	{"ki", "V/(rad s)", 0, 100, NULL, 0, 40, ""},
};

static int parse(ctrl_sched *s, const char *text, can_diag *d)
{
	ctrl_sched_init(s, keys, N_KEYS, gkeys, 2);
	memset(d, 0, sizeof *d);
	return ctrl_sched_parse(s, text, strlen(text), "t.sched", d);
}

static void test_good(void)
{
	ctrl_sched s;
	can_diag d;
	const char *text =
		"# a comment line\n"
		"\n"
		"gains kp=12.5   # header\n"
		"  1.0  f=1 beta=30 # trailing comment\n"
		"2.5\tdepth=0.8 mode=sine\r\n"
		"2.5 f=0.5\n"
		"10 depth=off beta=-60\n";
	int rc = parse(&s, text, &d);
	CHECK(rc == 0, "parse: %d %s:%d:%d %s", rc, d.file, d.line, d.col, d.msg);
	if (rc)
		return;
	CHECK(s.n == 4, "4 timed lines: %zu", s.n);
	CHECK_NEAR(s.gains[0], 12.5, 0, "kp from the header");
	CHECK_NEAR(s.gains[1], 40, 0, "ki default");
	CHECK(s.gains_set == 1u, "gains_set");
	CHECK(ctrl_sched_at(&s, 0.5, NULL) == NULL, "nothing before the first line");
	size_t hint = 0;
	const ctrl_sched_line *l = ctrl_sched_at(&s, 1.0, &hint);
	CHECK(l && l->line == 4, "line 4 from t = 1");
	CHECK_NEAR(l->v[K_F], 1, 0, "f");
	CHECK(isnan(l->v[K_DEPTH]), "depth default off");
	CHECK_NEAR(l->v[K_MODE], 3, 0, "mode default rest");
	l = ctrl_sched_at(&s, 2.4999, &hint);
	CHECK(l && l->line == 4, "holds until the next line");
	l = ctrl_sched_at(&s, 2.5, &hint);
	CHECK(l && l->line == 6, "two lines at one time: the last wins");
	CHECK_NEAR(l->v[K_F], 0.5, 0, "f at 2.5");
	CHECK_NEAR(l->v[K_BETA], 30, 0, "beta carried forward");
	CHECK_NEAR(l->v[K_DEPTH], 0.8, 0, "depth carried forward");
	CHECK_NEAR(l->v[K_MODE], 1, 0, "mode=sine");
	l = ctrl_sched_at(&s, 1e6, &hint);
	CHECK(l && l->line == 7 && isnan(l->v[K_DEPTH]) && l->v[K_BETA] == -60, "last line holds for ever");
	l = ctrl_sched_at(&s, 1.5, &hint);
	CHECK(l && l->line == 4, "time going back is found too");
	ctrl_sched_free(&s);

	size_t ki;
	double v;
	char err[256];
	CHECK(ctrl_key_parse(gkeys, 2, "ki=7", &ki, &v, err, sizeof err) == 0 && ki == 1 && v == 7,
	      "--gain style key=value");
}

static void test_bad(void)
{
	static const struct {
		const char *text;
		int line, col;
		const char *msg;
	} bad[] = {
		{"0 f=1\n1 f=x\n", 2, 3, "f: expected a number"},
		{"0 f=1\n\n# c\n  3 fq=2\n", 4, 5, "unknown key 'fq'"},
		{"0 f=9\n", 1, 3, "f: 9 Hz outside [0, 5]"},
		{"0 beta=-181\n", 1, 3, "beta: -181 deg outside"},
		{"0 f=1\nx f=1\n", 2, 1, "expected a time"},
		{"-1 f=1\n", 1, 1, "expected a time >= 0"},
		{"5 f=1\n4 f=2\n", 2, 1, "goes back before 5 s (line 1)"},
		{"0 f=1\n1\n", 2, 1, "at least one key=value"},
		{"0 f\n", 1, 3, "expected key=value, got 'f'"},
		{"0 =3\n", 1, 3, "expected key=value"},
		{"0 f=\n", 1, 3, "f: expected a number"},
		{"0 mode=dive\n", 1, 3, "mode: expected one of spin|sine|burst|rest, got 'dive'"},
		{"0 depth=of\n", 1, 3, "depth: expected a number or 'off'"},
		{"0 f=nan\n", 1, 3, "f: expected a number"},
		{"0 f=1e999\n", 1, 3, "f: expected a number"},
		{"0 f=1\ngains kp=1\n", 2, 1, "'gains' lines belong before"},
		{"gains kp=200\n0 f=1\n", 1, 7, "kp: 200 V/rad outside"},
		{"gains kd=1\n0 f=1\n", 1, 7, "unknown key 'kd' (keys: kp ki)"},
		{"# only comments\n\n", 2, 1, "no timed line"},
		{"", 1, 1, "no timed line"},
		{"0 f=1 beta=10deg\n", 1, 7, "beta: expected a number, got '10deg'"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		ctrl_sched s;
		can_diag d;
		int rc = parse(&s, bad[i].text, &d);
		CHECK(rc < 0, "case %zu rejected", i);
		CHECK(d.line == bad[i].line && d.col == bad[i].col, "case %zu at %d:%d, want %d:%d (%s)", i,
		      d.line, d.col, bad[i].line, bad[i].col, d.msg);
		CHECK(strstr(d.msg, bad[i].msg) != NULL, "case %zu message '%s', want '%s'", i, d.msg,
		      bad[i].msg);
		CHECK(strcmp(d.file, "t.sched") == 0, "case %zu names the file", i);
		ctrl_sched_free(&s);
	}
	/* a file that is not there */
	ctrl_sched s;
	can_diag d;
	ctrl_sched_init(&s, keys, N_KEYS, gkeys, 2);
	CHECK(ctrl_sched_load(&s, "/nonexistent/x.sched", &d) < 0, "missing file");
	ctrl_sched_free(&s);
}

int main(void)
{
	test_good();
	test_bad();
	return check_done("test_sched");
}
