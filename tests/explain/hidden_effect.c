/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hidden_effect.c - the hidden-effect tests of the discrepancy engine.
 *
 * From each seed the harness draws the robot, the effect (one of the
 * plant's extension terms, none, or a decoy that is not in the library),
 * the excitation (the reference controller's schedule), the sensor noise
 * (its level and its colour, AR(1) per tick) and a target residual
 * signal-to-noise ratio in [2, 5].  It scales the effect's size until the
 * residual it leaves on the base model, replayed open loop on the record's
 * own commands, has that ratio in its most visible channel; generates the
 * record with `hil simulate` (closed loop, the effect on, the noise on);
 * then runs `hil explain --json` as a separate process that sees only the
 * record and the base config, and scores its answer:
 *   - an effect class is right when the verdict is "effect" and the first
 *     effect named is the hidden term; its parameter must come within 20 %;
 *   - "none" is right when the verdict is "none" (anything else is a false
 *     alarm); the decoy is right when the verdict is "unexplained";
 *   - every --shuffle-every'th case is analysed again with the library in a
 *     shuffled order: the answer must not change.
 * --can-log records each case as the bus carries it (hil simulate --form a:
 * can.log, its signals quantized by the DBC) instead of data.csv.
 * --restart S passes the engine's restart interval (0: never) to its
 * replays, the harness's own included; without it the plant's horizon holds.
 * With --no-commands the engine gets the record without its command columns
 * and the schedule the controller ran (--schedule): it must close the loop
 * through the reference controller to replay it.
 * A case answered right keeps its base config, schedule and the engine's
 * answer (answer.json) but not its data (--keep keeps all).  It prints one line per case, the confusion matrix and the per-class
 * figures, and exits 1 when a class's accuracy is below 90 %, false alarms
 * exceed 10 %, fewer than 90 % of the fitted parameters are within 20 %,
 * or a shuffled answer differs.
 *
 * usage: hidden_effect --hil HIL --configs DIR --work DIR [--seeds N]
 *                      [--first S] [--duration S] [--jobs J] [--json FILE]
 *                      [--class ROBOT[/NAME]] [--shuffle-every K] [--fish-variant V[,V...]]
 *                      [--no-commands] [--can-log] [--restart S] [--keep] [-v]
 * N seeds per class (default 10), seed = first + class + n_classes * i; the fish
 * robot (default A) is the seed's turn through the --fish-variant list.
 */
#include "explain.h"
#include "hil.h"
#include "hil_data.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct hclass {
	const char *robot;     /* "manta" or "fish": configs/ROBOT.yaml */
	const char *name;      /* the term, "none" or "decoy" */
	const char *param;     /* what the harness sets */
	double ref;            /* its size at s = 1 */
	int kind;              /* 0 linear about 0 with a random sign, 1 positive only,
				  2 saturation ref exp(-s), 3 scale base (1 + ref s)^(+-1) */
	const char *alt;       /* a second parameter drawn half the time, or NULL */
	double alt_ref;
	int small_beta;        /* manta: excitation at small fin phase differences */
	double base, alt_base; /* kind 3: the plant's default value */
	int sgn;               /* kind 3: -1 always below base (0: random) */
} hclass;

static const hclass classes[] = {
	{"manta", "none", NULL, 0, 0, NULL, 0, 0, 0, 0, 0},
	{"manta", "added_mass", "added_mass.X_udot_kg", 0.5, 1, "added_mass.Z_wdot_kg", 1.0, 0, 0, 0, 0},
	{"manta", "buoyancy", "buoyancy.cb_x_m", 0.002, 0, "buoyancy.cb_y_m", 0.002, 0, 0, 0, 0},
	{"manta", "delay", "delay.delay_s", 0.003, 1, NULL, 0, 0, 0, 0, 0},
	{"manta", "torque_sat", "torque_sat.tau_max_Nm", 1.5, 2, NULL, 0, 0, 0, 0, 0},
	{"manta", "body_drag", "body_drag.scale", 0.3, 3, NULL, 0, 0, 1, 1, 0},
	{"manta", "sensor_bias", "sensor_bias.acc_x_mps2", 0.02, 0, "sensor_bias.acc_y_mps2", 0.02, 0, 0, 0, 0},
	{"manta", "film_slack", "film_slack.gain", 0.3, 1, NULL, 0, 1, 0, 0, 0},
	{"manta", "decoy", "disturbance.yaw_Nm", 0.003, 0, NULL, 0, 0, 0, 0, 0},
	{"fish", "none", NULL, 0, 0, NULL, 0, 0, 0, 0, 0},
	{"fish", "wake_memory", "wake_memory.tau_s", 0.3, 3, "wake_memory.entrain", 0.2, 0, 3.1988, 0.94539, -1},
	{"fish", "added_mass", "added_mass.scale", 0.3, 3, NULL, 0, 0, 1, 1, 0},
	{"fish", "gyro_bias", "gyro_bias.body_radps", 0.002, 0, NULL, 0, 0, 0, 0, 0},
	{"fish", "decoy", "disturbance.yaw_Nm", 0.0005, 0, NULL, 0, 0, 0, 0, 0},
};
#define N_CLASSES (sizeof classes / sizeof classes[0])

typedef struct opts {
	const char *hil, *configs, *work, *json, *only;
	int seeds, first, jobs, shuffle_every, verbose, keep, no_commands, can_log;
	double duration;
} opts;

typedef struct outcome {
	int seed, cls;
	char answer[64];        /* predicted class */
	char verdict[16];
	double truth, fitted;   /* the hidden parameter */
	int param_ok, correct, shuffled_same, shuffled;
	double snr, seconds;
	char param[64];
	char note[160];
} outcome;

static double urand(uint64_t *s)
{
	*s ^= *s << 13, *s ^= *s >> 7, *s ^= *s << 17;
	return (double)(*s >> 11) / 9007199254740992.0;
}

static int run(const char *cmd, char *out, size_t outn)
{
	FILE *p = popen(cmd, "r");
	if (!p)
		return -1;
	size_t n = 0;
	if (out) {
		size_t k;
		while (n + 1 < outn && (k = fread(out + n, 1, outn - 1 - n, p)) > 0)
			n += k;
		out[n] = 0;
	} else {
		char buf[4096];
		while (fread(buf, 1, sizeof buf, p) > 0)
			;
	}
	int st = pclose(p);
	return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The base config: the robot config with this case's sensor noise, its
 * colour, and the sensors' random biases off (a bias is an effect here). */
static const char *fish_variant = "A";   /* --fish-variant: one robot, or a list */

/* The fish robot of a case: --fish-variant's letters (A, B,C,D) in turn by seed. */
static char variant_of(int seed)
{
	char v[8];
	size_t n = 0;
	for (const char *c = fish_variant; *c && n < sizeof v; c++)
		if (*c >= 'A' && *c <= 'D')
			v[n++] = *c;
	return n ? v[(unsigned)seed % n] : 'A';
}

static int write_base(const char *robot, const char *src, const char *dst, double noise_k, double ar1,
		      double dur, char variant)
{
	FILE *in = fopen(src, "r"), *out = fopen(dst, "w");
	if (!in || !out) {
		if (in)
			fclose(in);
		if (out)
			fclose(out);
		return -1;
	}
	char line[1024], dir[4096];
	if (!realpath(src, dir))
		snprintf(dir, sizeof dir, "%s", src);
	char *slash = strrchr(dir, '/');
	if (slash)
		*slash = 0;
	while (fgets(line, sizeof line, in)) {
		char dbc[512];
		if (sscanf(line, "  dbc: %511s", dbc) == 1)
			fprintf(out, "  dbc: %s%s%s\n", dbc[0] == '/' ? "" : dir, dbc[0] == '/' ? "" : "/", dbc);
		else if (!strncmp(line, "  variant:", 10) && !strcmp(robot, "fish"))
			fprintf(out, "  variant: %c\n", variant);
		else if (!strncmp(line, "  params:", 9) && !strcmp(robot, "fish"))
			fprintf(out, "  params: {gyro_noise.sd_radps: %.5g, sensor.i_noise_a: %.5g, sensor.ar1: %.4f}\n",
				0.005 * noise_k, 0.01 * noise_k, ar1);
		else if (!strncmp(line, "  params:", 9))
			fprintf(out, "  params: {sensor.acc_bias_sd_mps2: 0, sensor.gyro_bias_sd_radps: 0, "
				     "sensor.acc_noise_mps2: %.5g, sensor.gyro_noise_radps: %.5g, "
				     "sensor.p_noise_pa: %.5g, sensor.att_noise_rad: %.5g, sensor.i_noise_a: %.5g, "
				     "sensor.ar1: %.4f}\n",
				0.02 * noise_k, 0.002 * noise_k, 20 * noise_k, 0.003 * noise_k, 0.01 * noise_k, ar1);
		else if (!strncmp(line, "  duration_s:", 13))
			fprintf(out, "  duration_s: %g\n", dur);
		else
			fputs(line, out);
	}
	fclose(in);
	return fclose(out);
}

static double value_of(const hclass *h, double s, double sign, double base)
{
	switch (h->kind) {
	case 1:
		return h->ref * s;
	case 2:
		return fmax(0.05, h->ref * exp(-s));
	case 3:
		return sign > 0 ? base * (1 + h->ref * s) : base / (1 + h->ref * s);
	default:
		return sign * h->ref * s;
	}
}

/* Inside the term's range (the plant's own table); *at_bound when clamped. */
static double clamp_value(const char *robot, const char *param, double v, int *at_bound)
{
	const hil_plant_ops *ops = hil_plant_find(robot);
	size_t n = 0;
	const plant_ext_desc *t = ops->extensions(&n);
	*at_bound = 0;
	for (size_t i = 0; i < n; i++)
		for (size_t k = 0; k < t[i].n_params; k++) {
			char nm[128];
			snprintf(nm, sizeof nm, "%s.%s", t[i].name, t[i].params[k].name);
			if (strcmp(nm, param))
				continue;
			if (v >= t[i].params[k].hi)
				v = t[i].params[k].hi, *at_bound = 1;
			if (v <= t[i].params[k].lo)
				v = t[i].params[k].lo, *at_bound = 1;
		}
	return v;
}

static int simulate(const opts *o, const char *base, const char *sched, int seed, const char *param,
		    double v, const char *dir)
{
	char cmd[4096], set[160] = "";
	if (param)
		snprintf(set, sizeof set, "--set %s=%.9g", param, v);
	snprintf(cmd, sizeof cmd,
		 "'%s' simulate '%s' --schedule '%s' --seed %d --duration %g %s %s --out '%s' 2>&1",
		 o->hil, base, sched, seed, o->duration, o->can_log ? "--form a" : "--state-rate 1000", set,
		 dir);
	char out[2048];
	int rc = run(cmd, out, sizeof out);
	if (rc)
		fprintf(stderr, "hidden_effect: %s\n%s", cmd, out);
	return rc;
}

static double g_restart = -1;   /* --restart: the engine's multiple shooting (< 0: the plant's) */

static int visibility(const char *base, const char *dir, const char *param, double v, double *snr,
		      char *chan)
{
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	hil_data d;
	hil_data_report *rep = calloc(1, sizeof *rep);
	hil_data_diag dg;
	char path[1024], err[320];
	int rc = -1;
	hil_data_init(&d);
	if (!c || !rep || hil_config_load(base, c, &cd))
		goto out;
	snprintf(path, sizeof path, "%s/data.csv", dir);
	struct stat st;
	if (stat(path, &st) == 0) {
		if (hil_data_read_csv(path, NULL, &d, rep, &dg))
			goto out_c;
	} else {   /* a CAN log (--can-log), with the tracking camera's file beside it */
		char trk[1024];
		snprintf(path, sizeof path, "%s/can.log", dir);
		snprintf(trk, sizeof trk, "%s/tracking.csv", dir);
		if (hil_data_read_can(path, c->dbc, stat(trk, &st) ? NULL : trk, NULL, &d, rep, &dg))
			goto out_c;
	}
	const char *names[1] = {param};
	hil_explain_opts eo;
	hil_explain_opts_default(&eo);
	eo.threads = 1;
	eo.restart_s = g_restart;
	rc = hil_explain_visibility(c, &d, &eo, 1, names, &v, snr, chan, 64, err, sizeof err);
	if (rc)
		fprintf(stderr, "hidden_effect: visibility: %s\n", err);
	hil_data_free(&d);
out_c:
	hil_config_free(c);
out:
	free(c), free(rep);
	return rc;
}

/* The JSON answer: verdict, the first effect's name and the value of param. */
static void parse_answer(const char *js, const char *param, char *verdict, char *first, double *val)
{
	verdict[0] = first[0] = 0;
	*val = NAN;
	const char *v = strstr(js, "\"verdict\": \"");
	if (v)
		sscanf(v + 12, "%15[a-z]", verdict);
	const char *e = strstr(js, "\"effects\": [");
	const char *cend = strstr(js, "\"candidates\":");
	if (!e || !cend)
		return;
	const char *n = strstr(e, "\"name\": \"");
	if (n && n < cend)
		sscanf(n + 9, "%63[^\"]", first);
	if (param) {
		char key[96];
		snprintf(key, sizeof key, "\"%s\": ", param);
		const char *p = strstr(e, key);
		if (p && p < cend)
			*val = strtod(p + strlen(key), NULL);
	}
}

/* dir/data.csv without the columns of base's input ports, into out/data.csv. */
static int strip_commands(const char *base, const char *dir, const char *out)
{
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	char path[1200], line[65536];
	int rc = -1;
	if (!c || hil_config_load(base, c, &cd)) {
		free(c);
		return -1;
	}
	mkdir(out, 0777);
	snprintf(path, sizeof path, "%s/data.csv", dir);
	FILE *in = fopen(path, "r");
	snprintf(path, sizeof path, "%s/data.csv", out);
	FILE *of = fopen(path, "w");
	unsigned char keep[1024];
	size_t ncol = 0;
	if (!in || !of)
		goto out;
	for (int row = 0; fgets(line, sizeof line, in); row++) {
		size_t col = 0, first = 1;
		char *save = NULL;
		line[strcspn(line, "\r\n")] = 0;
		for (char *tok = strtok_r(line, ",", &save); tok; tok = strtok_r(NULL, ",", &save), col++) {
			if (row == 0 && col < sizeof keep) {
				char name[128];
				sscanf(tok, "%127[^ []", name);
				keep[col] = hil_port_index(c->ops->in, c->ops->n_in, name) < 0;
				ncol = col + 1;
			}
			if (col < ncol && keep[col]) {
				fprintf(of, "%s%s", first ? "" : ",", tok);
				first = 0;
			}
		}
		fputc('\n', of);
	}
	rc = 0;
out:
	if (in)
		fclose(in);
	if (of && fclose(of))
		rc = -1;
	hil_config_free(c);
	free(c);
	return rc;
}

static void run_case(const opts *o, int seed, int ci, outcome *r)
{
	const hclass *h = &classes[ci];
	uint64_t g = 0x9e3779b97f4a7c15ULL ^ ((uint64_t)seed * 0x2545f4914f6cdd1dULL);
	for (int i = 0; i < 4; i++)
		urand(&g);
	memset(r, 0, sizeof *r);
	r->seed = seed, r->cls = ci;
	struct timespec t0, t1;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	char dir[1024], base[1100], sched[1100], data[1100];
	snprintf(dir, sizeof dir, "%s/case_%d", o->work, seed);
	mkdir(o->work, 0777);
	mkdir(dir, 0777);
	snprintf(base, sizeof base, "%s/base.yaml", dir);
	snprintf(sched, sizeof sched, "%s/excitation.sched", dir);
	snprintf(data, sizeof data, "%s/data", dir);
	/* the draws */
	double noise_k = 0.7 + 0.8 * urand(&g), ar1 = 0.9 * urand(&g);
	double target = 2 + 3 * urand(&g), sign = urand(&g) < 0.5 ? -1 : 1;
	double f = 0.7 + 0.5 * urand(&g);
	double beta = h->small_beta ? 5 + 10 * urand(&g) : 25 + 35 * urand(&g);
	double turn = 20 * urand(&g), psi_m = urand(&g) < 0.5 ? 0 : 10 + 15 * urand(&g);
	double psi_b = 360 * urand(&g);
	double amp = 400 + 500 * urand(&g), nu = 3 + 6 * urand(&g), on = 0.3 + 0.7 * urand(&g);
	double off = 0.3 + 0.7 * urand(&g), omega = 500 + 400 * urand(&g);
	const char *param = h->param;
	double base_v = h->base;
	if (h->alt && urand(&g) < 0.5)
		param = h->alt, base_v = h->alt_base;
	if (h->sgn)
		sign = h->sgn;
	char src[1100];
	snprintf(src, sizeof src, "%s/%s.yaml", o->configs, h->robot);
	char variant = variant_of(seed);
	if (write_base(h->robot, src, base, noise_k, ar1, o->duration, variant)) {
		snprintf(r->note, sizeof r->note, "cannot write the base config");
		return;
	}
	FILE *sf = fopen(sched, "w");
	if (!sf)
		return;
	if (!strcmp(h->robot, "fish")) {   /* a sine of the wheel, then bursts */
		fprintf(sf, "# drawn from seed %d\n0 mode=sine amp=%.0f nu=%.3f\n", seed, amp, nu);
		fprintf(sf, "%.2f mode=burst omega=%.0f t_on=%.2f t_off=%.2f\n", o->duration / 2, omega, on, off);
	} else {
		fprintf(sf, "# drawn from seed %d\n0 f=%.3f beta_l=%.1f beta_r=%.1f psi_m=%.1f psi_b=%.0f\n", seed,
			f, beta, beta, psi_m, psi_b);
		fprintf(sf, "%.2f beta_l=%.1f beta_r=%.1f\n", o->duration / 2, beta + turn, beta - turn);
	}
	fclose(sf);
	/* scale the effect to the target residual signal-to-noise ratio: a
	 * bracket on the size s, proportional steps until it closes */
	double s = h->kind == 2 ? 0.5 : 1, v = 0, snr = 0, best_s = s, best_err = INFINITY;
	double lo_s = 0, hi_s = INFINITY;
	char chan[64] = "";
	if (param) {
		for (int it = 0; it < 8; it++) {
			int at_bound = 0;
			v = clamp_value(h->robot, param, value_of(h, s, sign, base_v), &at_bound);
			if (simulate(o, base, sched, seed, param, v, data) || visibility(base, data, param, v, &snr, chan))
				break;
			double e = fabs(log(fmax(snr, 1e-9) / target));
			if (e < best_err)
				best_err = e, best_s = s;
			if (snr >= 2 && snr <= 5 && e < log(1.3))
				break;
			if (snr < target) {
				lo_s = s;
				if (at_bound)
					break;   /* as large as the term allows */
			} else {
				hi_s = s;
			}
			double next = h->kind == 2 ? (isfinite(hi_s) ? 0.5 * (lo_s + hi_s) : s + 1)
						   : (snr > 0 ? s * target / snr : 4 * s);
			if (isfinite(hi_s) && (next <= lo_s || next >= hi_s))
				next = 0.5 * (lo_s + hi_s);
			s = next;
		}
		if (!(snr >= 1.5 && snr <= 6) && best_s != s) {
			int at_bound;
			v = clamp_value(h->robot, param, value_of(h, best_s, sign, base_v), &at_bound);
			simulate(o, base, sched, seed, param, v, data);
			visibility(base, data, param, v, &snr, chan);
		}
	} else if (simulate(o, base, sched, seed, NULL, 0, data)) {
		snprintf(r->note, sizeof r->note, "simulate failed");
		return;
	}
	r->snr = snr, r->truth = v;
	snprintf(r->param, sizeof r->param, "%s", param ? param : "");
	/* the engine, in its own process, on the record and the base config only */
	char cmd[4096], extra[1200] = "";
	static char js[1 << 20];
	if (o->no_commands) {
		char nd[1100];
		snprintf(nd, sizeof nd, "%s/nocmd", dir);
		if (strip_commands(base, data, nd)) {
			snprintf(r->note, sizeof r->note, "cannot strip the commands");
			return;
		}
		snprintf(data, sizeof data, "%s", nd);
		snprintf(extra, sizeof extra, "--schedule '%s'", sched);
	}
	if (g_restart >= 0) {
		size_t l = strlen(extra);
		snprintf(extra + l, sizeof extra - l, " --restart %.17g", g_restart);
	}
	snprintf(cmd, sizeof cmd, "'%s' explain --config '%s' --data '%s' %s --json --quiet --threads 1 2>/dev/null",
		 o->hil, base, data, extra);
	int rc = run(cmd, js, sizeof js);
	char ap[1200];   /* the engine's whole answer, kept beside the case */
	snprintf(ap, sizeof ap, "%s/answer.json", dir);
	FILE *af = fopen(ap, "w");
	if (af) {
		fputs(js, af);
		fclose(af);
	}
	double fitted;
	parse_answer(js, param, r->verdict, r->answer, &fitted);
	if (rc || !r->verdict[0]) {
		snprintf(r->note, sizeof r->note, "hil explain exited %d", rc);
		snprintf(r->answer, sizeof r->answer, "error");
	} else if (!strcmp(r->verdict, "none") || !strcmp(r->verdict, "unexplained")) {
		snprintf(r->answer, sizeof r->answer, "%s", r->verdict);
	}
	const char *want = !strcmp(h->name, "decoy") ? "unexplained" : h->name;
	r->correct = !strcmp(r->answer, want) &&
		     (!param || !strcmp(h->name, "decoy") || !strcmp(r->verdict, "effect"));
	r->fitted = fitted;
	/* within 20 % of the effect's size: of the value, or of its distance from 1 for a scale */
	double size = h->kind == 3 ? fabs(v - base_v) : fabs(v);
	r->param_ok = r->correct && param && strcmp(h->name, "decoy") && isfinite(fitted) &&
		      fabs(fitted - v) <= 0.2 * size;
	if (o->shuffle_every > 0 && (seed % o->shuffle_every) == 0) {
		char cmd2[4200];
		static char js2[1 << 20];
		snprintf(cmd2, sizeof cmd2, "'%s' explain --config '%s' --data '%s' %s --json --quiet --threads 1 --shuffle %d 2>/dev/null",
			 o->hil, base, data, extra, seed + 7);
		char v2[16], a2[64];
		double f2;
		run(cmd2, js2, sizeof js2);
		parse_answer(js2, param, v2, a2, &f2);
		if (!strcmp(v2, "none") || !strcmp(v2, "unexplained"))
			snprintf(a2, sizeof a2, "%s", v2);
		r->shuffled = 1;
		r->shuffled_same = !strcmp(v2, r->verdict) && !strcmp(a2, r->answer);
	}
	clock_gettime(CLOCK_MONOTONIC, &t1);
	r->seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
	if (r->correct && (!r->shuffled || r->shuffled_same) && !o->keep) {
		char fp[1200];   /* a case that passed keeps its config and schedule, not its data */
		snprintf(fp, sizeof fp, "%s/data/data.csv", dir);
		unlink(fp);
		snprintf(fp, sizeof fp, "%s/nocmd/data.csv", dir);
		unlink(fp);
	}
	if (!strcmp(h->robot, "fish"))
		snprintf(r->note, sizeof r->note, "robot %c; snr %.2f in %s; noise x%.2f, ar1 %.2f; sine %.0f deg/s at %.1f rad/s",
			 variant,
			 snr, chan[0] ? chan : "-", noise_k, ar1, amp, nu);
	else
		snprintf(r->note, sizeof r->note, "snr %.2f in %s; noise x%.2f, ar1 %.2f; f %.2f Hz, beta %.0f deg",
			 snr, chan[0] ? chan : "-", noise_k, ar1, f, beta);
}

static int parse_opts(int argc, char **argv, opts *o)
{
	*o = (opts){.seeds = 10, .first = 1000, .jobs = 2, .duration = 8, .shuffle_every = 5};
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		if (!strcmp(a, "-v")) {
			o->verbose = 1;
			continue;
		}
		if (!strcmp(a, "--no-commands")) {
			o->no_commands = 1;
			continue;
		}
		if (!strcmp(a, "--can-log")) {   /* records as the bus carries them */
			o->can_log = 1;
			continue;
		}
		if (!strcmp(a, "--keep")) {   /* keep every case's data, not only the misses' */
			o->keep = 1;
			continue;
		}
		if (!v) {
			fprintf(stderr, "hidden_effect: %s needs a value\n", a);
			return -1;
		}
		i++;
		if (!strcmp(a, "--hil"))
			o->hil = v;
		else if (!strcmp(a, "--configs"))
			o->configs = v;
		else if (!strcmp(a, "--work"))
			o->work = v;
		else if (!strcmp(a, "--json"))
			o->json = v;
		else if (!strcmp(a, "--class"))
			o->only = v;
		else if (!strcmp(a, "--fish-variant"))
			fish_variant = v;
		else if (!strcmp(a, "--seeds"))
			o->seeds = atoi(v);
		else if (!strcmp(a, "--first"))
			o->first = atoi(v);
		else if (!strcmp(a, "--jobs"))
			o->jobs = atoi(v);
		else if (!strcmp(a, "--shuffle-every"))
			o->shuffle_every = atoi(v);
		else if (!strcmp(a, "--duration"))
			o->duration = atof(v);
		else if (!strcmp(a, "--restart"))
			g_restart = atof(v);
		else {
			fprintf(stderr, "hidden_effect: unknown option %s\n", a);
			return -1;
		}
	}
	if (!o->hil || !o->configs || !o->work || o->seeds < 1 || o->jobs < 1 || !(o->duration > 1)) {
		fprintf(stderr, "usage: hidden_effect --hil HIL --configs DIR --work DIR [--seeds N] "
				"[--first S] [--duration S] [--jobs J] [--json FILE] [--class ROBOT/NAME] "
				"[--shuffle-every K] [--fish-variant A|B|C|D] [--no-commands] [--can-log] [--restart S] [--keep] [-v]\n");
		return -1;
	}
	return 0;
}

static int class_index(const char *robot, const char *name)
{
	for (size_t i = 0; i < N_CLASSES; i++)
		if (!strcmp(classes[i].robot, robot) &&
		    (!strcmp(classes[i].name, name) || (!strcmp(classes[i].name, "decoy") && !strcmp(name, "unexplained"))))
			return (int)i;
	return -1;
}

int main(int argc, char **argv)
{
	opts o;
	if (parse_opts(argc, argv, &o))
		return 2;
	setvbuf(stdout, NULL, _IOLBF, 0);
	size_t n = 0;
	int seeds[4096], cls[4096];
	for (int i = 0; i < o.seeds; i++)
		for (size_t c = 0; c < N_CLASSES && n < 4096; c++) {
			char full[96];
			snprintf(full, sizeof full, "%s/%s", classes[c].robot, classes[c].name);
			if (o.only && strcmp(o.only, full) && strcmp(o.only, classes[c].robot))
				continue;
			seeds[n] = o.first + (int)c + (int)N_CLASSES * i, cls[n++] = (int)c;
		}
	/* the decoys first: their analysis runs every round (no term settles
	 * them), 3-5 x a named effect's, and one of them left for last kept a
	 * worker busy for half a minute after the other had finished */
	for (size_t a = 0, d = 0; a < n; a++)
		if (!strcmp(classes[cls[a]].name, "decoy")) {
			int sv = seeds[a], cv = cls[a];
			memmove(&seeds[d + 1], &seeds[d], (a - d) * sizeof *seeds);
			memmove(&cls[d + 1], &cls[d], (a - d) * sizeof *cls);
			seeds[d] = sv, cls[d++] = cv;
		}
	outcome *res = calloc(n, sizeof *res);
	if (!res)
		return 1;
	mkdir(o.work, 0777);
	struct timespec t0, t1;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	/* J worker processes that take the next case from a counter they share
	 * (cases differ in cost by 100x, and a fixed share per worker left one
	 * of two busy 100 s longer), results over a pipe */
	int fds[16][2];
	pid_t pid[16];
	int jobs = o.jobs > 16 ? 16 : o.jobs;
	size_t *next = mmap(NULL, sizeof *next, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
	if (next == MAP_FAILED)
		return 1;
	*next = 0;
	for (int j = 0; j < jobs; j++) {
		if (pipe(fds[j]))
			return 1;
		pid[j] = fork();
		if (pid[j] == 0) {
			close(fds[j][0]);
			for (;;) {
				size_t i = __atomic_fetch_add(next, 1, __ATOMIC_RELAXED);
				if (i >= n)
					break;
				outcome r;
				run_case(&o, seeds[i], cls[i], &r);
				if (write(fds[j][1], &r, sizeof r) != (ssize_t)sizeof r)
					_exit(1);
			}
			_exit(0);
		}
		close(fds[j][1]);
	}
	/* read every worker's results as they come (one line per case: progress) */
	size_t got = 0;
	int open_n = jobs;
	struct pollfd pf[16];
	for (int j = 0; j < jobs; j++)
		pf[j] = (struct pollfd){.fd = fds[j][0], .events = POLLIN};
	while (open_n > 0 && poll(pf, (nfds_t)jobs, -1) > 0) {
		for (int j = 0; j < jobs; j++) {
			if (pf[j].fd < 0 || !(pf[j].revents & (POLLIN | POLLHUP)))
				continue;
			outcome r;
			if (read(pf[j].fd, &r, sizeof r) != (ssize_t)sizeof r) {
				close(pf[j].fd);
				pf[j].fd = -1;
				open_n--;
				continue;
			}
			for (size_t i = 0; i < n; i++)
				if (seeds[i] == r.seed)
					res[i] = r;
			got++;
			printf("[%3zu/%zu] seed %5d  %-5s %-12s -> %-12s %s  %s%s%.4g (fitted %.4g)  %.1f s  %s%s\n",
			       got, n, r.seed, classes[r.cls].robot, classes[r.cls].name, r.answer,
			       r.correct ? "ok  " : "MISS", r.param, r.param[0] ? " = " : "", r.truth, r.fitted,
			       r.seconds, r.note,
			       r.shuffled ? (r.shuffled_same ? "; shuffled: same" : "; shuffled: DIFFERENT") : "");
		}
	}
	for (int j = 0; j < jobs; j++)
		waitpid(pid[j], NULL, 0);
	munmap(next, sizeof *next);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
	/* confusion matrix: rows the hidden class, columns the answer */
	int conf[N_CLASSES][N_CLASSES + 1];
	memset(conf, 0, sizeof conf);
	int total[N_CLASSES] = {0}, right[N_CLASSES] = {0}, pfit = 0, pok = 0, shuf = 0, shuf_same = 0;
	for (size_t i = 0; i < n; i++) {
		int a = class_index(classes[res[i].cls].robot, res[i].answer);
		conf[res[i].cls][a < 0 ? (int)N_CLASSES : a]++;
		total[res[i].cls]++;
		right[res[i].cls] += res[i].correct;
		if (res[i].correct && res[i].param[0] && strcmp(classes[res[i].cls].name, "decoy"))
			pfit++, pok += res[i].param_ok;
		shuf += res[i].shuffled, shuf_same += res[i].shuffled && res[i].shuffled_same;
	}
	int fail = 0;
	const char *robots[2] = {"manta", "fish"};
	for (int rb = 0; rb < 2; rb++) {
		int any = 0;
		for (size_t c = 0; c < N_CLASSES; c++)
			any |= !strcmp(classes[c].robot, robots[rb]) && total[c];
		if (!any)
			continue;
		printf("\n%s: confusion matrix (rows: hidden; columns: answer; 'unexpl' = unexplained)\n%-12s",
		       robots[rb], "");
		for (size_t c = 0; c < N_CLASSES; c++)
			if (!strcmp(classes[c].robot, robots[rb]))
				printf(" %6.6s", !strcmp(classes[c].name, "decoy") ? "unexpl" : classes[c].name);
		printf("  other\n");
		for (size_t c = 0; c < N_CLASSES; c++) {
			if (!total[c] || strcmp(classes[c].robot, robots[rb]))
				continue;
			printf("%-12s", classes[c].name);
			for (size_t k = 0; k < N_CLASSES; k++)
				if (!strcmp(classes[k].robot, robots[rb]))
					printf(" %6d", conf[c][k]);
			printf(" %6d", conf[c][N_CLASSES]);
			double acc = (double)right[c] / total[c];
			printf("   accuracy %5.1f %%\n", 100 * acc);
			if (acc < 0.9)
				fail = 1;
		}
	}
	int nn = 0, nright = 0;
	for (size_t c = 0; c < N_CLASSES; c++)
		if (!strcmp(classes[c].name, "none"))
			nn += total[c], nright += right[c];
	double fa = nn ? 1 - (double)nright / nn : 0;
	double pr = pfit ? (double)pok / pfit : 1;
	printf("false alarms on no-effect data: %.1f %% (limit 10 %%)\n", 100 * fa);
	printf("fitted parameter within 20 %%: %d of %d (%.1f %%, limit 90 %%)\n", pok, pfit, 100 * pr);
	printf("shuffled library order: %d of %d answers the same\n", shuf_same, shuf);
	printf("%zu cases in %.1f s wall (%d jobs, %.0f s records)\n", n, wall, jobs, o.duration);
	if (fa > 0.1 || pr < 0.9 || shuf_same != shuf || got != n)
		fail = 1;
	if (o.json) {
		FILE *f = fopen(o.json, "w");
		if (f) {
			fprintf(f, "{\"cases\": %zu, \"seconds\": %.1f, \"false_alarm\": %.4f, \"param_within_20pct\": %.4f,\n \"classes\": [",
				n, wall, fa, pr);
			for (size_t c = 0; c < N_CLASSES; c++) {
				fprintf(f, "%s\n  {\"class\": \"%s/%s\", \"n\": %d, \"accuracy\": %.4f, \"answers\": {",
					c ? "," : "", classes[c].robot, classes[c].name, total[c],
					total[c] ? (double)right[c] / total[c] : 0);
				int first = 1;
				for (size_t k = 0; k < N_CLASSES; k++)
					if (!strcmp(classes[k].robot, classes[c].robot)) {
						fprintf(f, "%s\"%s\": %d", first ? "" : ", ",
							!strcmp(classes[k].name, "decoy") ? "unexplained" : classes[k].name,
							conf[c][k]);
						first = 0;
					}
				fprintf(f, ", \"other\": %d", conf[c][N_CLASSES]);
				fputs("}}", f);
			}
			fputs("]}\n", f);
			fclose(f);
		}
	}
	printf("%s\n", fail ? "FAIL" : "PASS");
	free(res);
	return fail;
}
