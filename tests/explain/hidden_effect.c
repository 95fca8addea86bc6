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
 * --classes new runs a second table (more[]; all: both) of what one main
 * parameter at a modest SNR does not try:
 *   - two terms at once (delay+buoyancy, ...), each sized alone to the
 *     target SNR: right when the verdict is "effect" and both terms are
 *     among the effects, in either order, each fitted within 20 %;
 *   - a term's other parameters (the film's width beside its gain, the
 *     buoyancy's cb_z and excess, the added mass of other axes, the gyro's
 *     and the depth gauge's bias, the wake's entrainment): right when the
 *     term is named, the varied parameter within 20 %;
 *   - values 60-95 % of the way from the plant's value to an end of the
 *     range in the plant's own table, not sized (a centre of buoyancy that
 *     turns the manta over): the term named, within 20 %;
 *   - sensor faults no term models, made in the generated data.csv (a
 *     scale error, a channel late by some ticks, a coarse quantization),
 *     sized to the target SNR from the record: right when "unexplained";
 *   - records that start mid-run (1-3 s of the run simulated and cut off,
 *     the stamps kept): none, a buoyancy, an accelerometer bias (manta),
 *     none and an added mass (fish), sized on the record as it is cut.
 * Their seeds are first + 100000 + class + 28 * i (the mid-run ones
 * first + 200000 + class + 5 * i), so that the old table's classes draw
 * exactly what they drew before; the sensor faults are left out under
 * --can-log (they change a data.csv), the mid-run records under --can-log
 * and --no-commands (a controller's schedule cannot join a record
 * mid-run).  --class
 * ROBOT/NAME runs a class of either table; --except ROBOT/NAME,... leaves
 * classes out (the ones the engine is known to miss, named in the meson
 * test that runs the rest).
 *
 * usage: hidden_effect --hil HIL --configs DIR --work DIR [--seeds N]
 *                      [--first S] [--duration S] [--jobs J] [--json FILE]
 *                      [--class ROBOT[/NAME]] [--shuffle-every K] [--fish-variant V[,V...]]
 *                      [--no-commands] [--can-log] [--restart S] [--keep]
 *                      [--classes old|new|all] [--except ROBOT/CLASS,...] [-v]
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
	int sgn;               /* kind 3: -1 always below base (0: random); HC_EDGE: the end */
} hclass;

/* A class of --classes new: a row as above, and how it hides its effect. */
typedef struct hmore {
	hclass h;
	const char *label;     /* the class's name (h.name is the term it hides) */
	int mode;              /* HC_ONE, HC_PAIR, HC_EDGE or HC_SENSOR */
	const char *pick[6];   /* the parameter drawn among these instead of param */
	const char *name2, *param2;  /* HC_PAIR: a second term, sized alone as param is */
	double ref2;
	int kind2;
	const char *fixed;     /* set to a value drawn in [fixed_lo, fixed_hi] beside the sized
				  param, and the parameter that must be fitted within 20 % */
	double fixed_lo, fixed_hi;
	int post;              /* HC_SENSOR: SENSOR_SCALE, SENSOR_SHIFT or SENSOR_STEP */
	const char *chan[6];   /* HC_SENSOR: the record's channel changed, one of these */
	int midrun;            /* the record starts mid-run: 1-3 s of the run simulated
				  and cut off before it (a bench log started mid-mission) */
} hmore;

/* How a class of the second table hides its effect: one parameter sized
 * to the target SNR as the old classes are; two terms at once, each sized
 * alone to it; a value 60-95 % of the way from the plant's default to an
 * end of the term's range, not sized (what a robot far off its model
 * looks like); or a sensor fault no term models, made by changing one
 * channel of the generated data.csv, which the engine must call
 * unexplained. */
enum { HC_ONE = 0, HC_PAIR, HC_EDGE, HC_SENSOR };
enum { SENSOR_SCALE = 1, SENSOR_SHIFT, SENSOR_STEP };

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

/* What one main parameter at a modest SNR does not try, in a table of
 * its own: a row added here must not move a seed of
 * the table above (seed = first + class + N_CLASSES * i), so these draw
 * theirs from first + MORE_SEED + class + N_MORE * i, past any seed the
 * old table reaches (at most 4096 cases).  --classes old (the default)
 * runs the old table only, exactly as before. */
static const hmore more[] = {
	/* two terms at once, on different channels or physics */
	{.h = {.robot = "manta", .name = "delay", .param = "delay.delay_s", .ref = 0.003, .kind = 1},
	 .label = "delay+buoyancy", .mode = HC_PAIR,
	 .name2 = "buoyancy", .param2 = "buoyancy.cb_x_m", .ref2 = 0.002, .kind2 = 0},
	{.h = {.robot = "manta", .name = "torque_sat", .param = "torque_sat.tau_max_Nm", .ref = 1.5, .kind = 2},
	 .label = "torque_sat+sensor_bias", .mode = HC_PAIR,
	 .name2 = "sensor_bias", .param2 = "sensor_bias.acc_y_mps2", .ref2 = 0.02, .kind2 = 0},
	{.h = {.robot = "fish", .name = "added_mass", .param = "added_mass.scale", .ref = 0.3, .kind = 3},
	 .label = "added_mass+gyro_bias", .mode = HC_PAIR,
	 .name2 = "gyro_bias", .param2 = "gyro_bias.body_radps", .ref2 = 0.002, .kind2 = 0},
	{.h = {.robot = "fish", .name = "wake_memory", .param = "wake_memory.tau_s", .ref = 0.3, .kind = 3, .sgn = -1},
	 .label = "wake_memory+gyro_bias", .mode = HC_PAIR,
	 .name2 = "gyro_bias", .param2 = "gyro_bias.body_radps", .ref2 = 0.002, .kind2 = 0},
	/* a term's other parameters: the loose film's width (the gain sized
	 * beside it, at the usual phase differences, where the width decides
	 * how much of the film is slack), the buoyancy's vertical arm and its
	 * excess, the added mass of the other axes, the gyro's and the depth
	 * gauge's bias, the wake's entrained fraction */
	{.h = {.robot = "manta", .name = "film_slack", .param = "film_slack.gain", .ref = 0.3, .kind = 1},
	 .label = "film_slack.beta", .fixed = "film_slack.beta_rad", .fixed_lo = 0.5, .fixed_hi = 0.9},
	{.h = {.robot = "manta", .name = "buoyancy", .param = "buoyancy.cb_z_m", .ref = 0.002, .kind = 0},
	 .label = "buoyancy.cb_z"},
	{.h = {.robot = "manta", .name = "buoyancy", .param = "buoyancy.excess", .ref = 0.002, .kind = 0},
	 .label = "buoyancy.excess"},
	{.h = {.robot = "manta", .name = "added_mass", .param = "added_mass.Y_vdot_kg", .ref = 1.0, .kind = 1},
	 .label = "added_mass.Y"},
	{.h = {.robot = "manta", .name = "added_mass", .ref = 0.01, .kind = 1}, .label = "added_mass.KMN",
	 .pick = {"added_mass.K_pdot_kgm2", "added_mass.M_qdot_kgm2", "added_mass.N_rdot_kgm2"}},
	{.h = {.robot = "manta", .name = "sensor_bias", .ref = 0.002, .kind = 0}, .label = "sensor_bias.gyro",
	 .pick = {"sensor_bias.gyro_x_radps", "sensor_bias.gyro_y_radps", "sensor_bias.gyro_z_radps"}},
	{.h = {.robot = "manta", .name = "sensor_bias", .param = "sensor_bias.depth_m", .ref = 0.005, .kind = 0},
	 .label = "sensor_bias.depth"},
	{.h = {.robot = "fish", .name = "wake_memory", .param = "wake_memory.entrain", .ref = 0.2, .kind = 3, .sgn = -1},
	 .label = "wake_memory.entrain"},
	/* the ends of the ranges, not sized: a centre of buoyancy far enough
	 * below the centre of mass (+z) to turn the manta over, the other
	 * offsets and the excess at either end, a delay over 0.1 s, a drag
	 * three times the model's or a third of it, ...  (kind 3: judged by
	 * the distance from the plant's value) */
	{.h = {.robot = "manta", .name = "buoyancy", .param = "buoyancy.cb_z_m", .kind = 0, .sgn = 1},
	 .label = "buoyancy.cb_z@edge", .mode = HC_EDGE},
	{.h = {.robot = "manta", .name = "buoyancy", .kind = 0}, .label = "buoyancy@edge", .mode = HC_EDGE,
	 .pick = {"buoyancy.cb_x_m", "buoyancy.cb_y_m", "buoyancy.excess"}},
	{.h = {.robot = "manta", .name = "delay", .param = "delay.delay_s", .kind = 1},
	 .label = "delay@edge", .mode = HC_EDGE},
	{.h = {.robot = "manta", .name = "body_drag", .param = "body_drag.scale", .kind = 3},
	 .label = "body_drag@edge", .mode = HC_EDGE},
	{.h = {.robot = "manta", .name = "added_mass", .kind = 1}, .label = "added_mass@edge", .mode = HC_EDGE,
	 .pick = {"added_mass.X_udot_kg", "added_mass.Y_vdot_kg", "added_mass.Z_wdot_kg", "added_mass.K_pdot_kgm2",
		  "added_mass.M_qdot_kgm2", "added_mass.N_rdot_kgm2"}},
	{.h = {.robot = "manta", .name = "sensor_bias", .kind = 0}, .label = "sensor_bias@edge", .mode = HC_EDGE,
	 .pick = {"sensor_bias.acc_x_mps2", "sensor_bias.acc_y_mps2", "sensor_bias.gyro_z_radps", "sensor_bias.depth_m"}},
	{.h = {.robot = "manta", .name = "film_slack", .param = "film_slack.gain", .kind = 1, .small_beta = 1},
	 .label = "film_slack@edge", .mode = HC_EDGE},
	{.h = {.robot = "fish", .name = "added_mass", .param = "added_mass.scale", .kind = 3},
	 .label = "added_mass@edge", .mode = HC_EDGE},
	{.h = {.robot = "fish", .name = "gyro_bias", .param = "gyro_bias.body_radps", .kind = 0},
	 .label = "gyro_bias@edge", .mode = HC_EDGE},
	{.h = {.robot = "fish", .name = "wake_memory", .kind = 3}, .label = "wake_memory@edge", .mode = HC_EDGE,
	 .pick = {"wake_memory.tau_s", "wake_memory.entrain"}},
	/* sensor faults outside the library (h.name "decoy": right when
	 * unexplained): a scale error, a channel late by some ticks, a channel
	 * quantized coarsely */
	{.h = {.robot = "manta", .name = "decoy"}, .label = "scale_error", .mode = HC_SENSOR, .post = SENSOR_SCALE,
	 .chan = {"imu_w.x", "imu_w.y", "imu_w.z", "imu_f.x", "imu_f.y"}},
	{.h = {.robot = "manta", .name = "decoy"}, .label = "time_shift", .mode = HC_SENSOR, .post = SENSOR_SHIFT,
	 .chan = {"imu_w.x", "imu_w.y", "imu_w.z", "motor_i.L1", "motor_i.R2"}},
	{.h = {.robot = "manta", .name = "decoy"}, .label = "quantized", .mode = HC_SENSOR, .post = SENSOR_STEP,
	 .chan = {"depth", "att.roll", "att.pitch", "imu_w.y", "motor_i.L2"}},
	{.h = {.robot = "fish", .name = "decoy"}, .label = "scale_error", .mode = HC_SENSOR, .post = SENSOR_SCALE,
	 .chan = {"gyro.body", "motor_i.Wheel"}},
	{.h = {.robot = "fish", .name = "decoy"}, .label = "time_shift", .mode = HC_SENSOR, .post = SENSOR_SHIFT,
	 .chan = {"gyro.body", "motor_i.Wheel"}},
	{.h = {.robot = "fish", .name = "decoy"}, .label = "quantized", .mode = HC_SENSOR, .post = SENSOR_STEP,
	 .chan = {"gyro.body", "motor_i.Wheel"}},
	/* records that start mid-run, the robot already swimming: the engine
	 * must take the state it starts from off the record (no effect: none,
	 * not terms that make up for a wrong start), and find an effect there
	 * too; a sensor bias beside it, which moves the readings it starts
	 * from.  Their seeds a block of their own (MID_SEED), so that the rows
	 * above draw what they drew. */
	{.h = {.robot = "manta", .name = "none"}, .label = "none@midrun", .midrun = 1},
	{.h = {.robot = "manta", .name = "buoyancy", .param = "buoyancy.cb_x_m", .ref = 0.002, .kind = 0,
	       .alt = "buoyancy.cb_y_m", .alt_ref = 0.002},
	 .label = "buoyancy@midrun", .midrun = 1},
	{.h = {.robot = "manta", .name = "sensor_bias", .param = "sensor_bias.acc_x_mps2", .ref = 0.02, .kind = 0,
	       .alt = "sensor_bias.acc_y_mps2", .alt_ref = 0.02},
	 .label = "sensor_bias@midrun", .midrun = 1},
	{.h = {.robot = "fish", .name = "none"}, .label = "none@midrun", .midrun = 1},
	{.h = {.robot = "fish", .name = "added_mass", .param = "added_mass.scale", .ref = 0.3, .kind = 3, .base = 1},
	 .label = "added_mass@midrun", .midrun = 1},
};
#define N_MORE (sizeof more / sizeof more[0])
#define N_MORE_OLD 28    /* more[]'s rows before the mid-run ones: their seeds' stride */
#define MID_SEED 200000
#define N_ALL (N_CLASSES + N_MORE)
#define MORE_SEED 100000

/* Class ci of both tables: the old ones first, then more[] (an old one's
 * hmore is all 0: one parameter, HC_ONE). */
static const hclass *class_at(int ci)
{
	return ci < (int)N_CLASSES ? &classes[ci] : &more[ci - (int)N_CLASSES].h;
}

static const hmore *more_of(int ci)
{
	static const hmore old;
	return ci < (int)N_CLASSES ? &old : &more[ci - (int)N_CLASSES];
}

static const char *class_name(int ci)
{
	return more_of(ci)->label ? more_of(ci)->label : class_at(ci)->name;
}

/* Is name one of list's comma-separated entries? */
static int listed(const char *list, const char *name)
{
	size_t n = strlen(name);
	for (const char *p = list; p && *p;) {
		const char *e = strchr(p, ',');
		size_t k = e ? (size_t)(e - p) : strlen(p);
		if (k == n && !strncmp(p, name, n))
			return 1;
		p = e ? e + 1 : NULL;
	}
	return 0;
}

/* A class right when the engine calls its record unexplained: the decoy,
 * and a sensor fault no term models */
static int wants_unexplained(const hclass *h)
{
	return !strcmp(h->name, "decoy");
}

typedef struct opts {
	const char *hil, *configs, *work, *json, *only;
	const char *except;     /* --except: ROBOT/CLASS names, comma-separated, not run */
	int seeds, first, jobs, shuffle_every, verbose, keep, no_commands, can_log;
	int tables;             /* --classes: 1 old, 2 new, 3 all */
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
	char note[400];         /* 160 were enough for the old classes' */
	char param2[64];        /* a pair's second term: its parameter (else empty) */
	double truth2, fitted2;
	int param2_ok;
} outcome;

/* The parameters one simulation sets (--set NAME=VALUE each). */
typedef struct hset {
	size_t n;
	const char *name[4];
	double v[4];
} hset;

static void hset_add(hset *st, const char *name, double v)
{
	if (st->n < 4)
		st->name[st->n] = name, st->v[st->n++] = v;
}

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

/* The range of TERM.PARAM in the plant's own table; 0, or -1 if it has none. */
static int param_range(const char *robot, const char *param, double *lo, double *hi)
{
	const hil_plant_ops *ops = hil_plant_find(robot);
	size_t n = 0;
	const plant_ext_desc *t = ops->extensions(&n);
	for (size_t i = 0; i < n; i++)
		for (size_t k = 0; k < t[i].n_params; k++) {
			char nm[128];
			snprintf(nm, sizeof nm, "%s.%s", t[i].name, t[i].params[k].name);
			if (!strcmp(nm, param)) {
				*lo = t[i].params[k].lo, *hi = t[i].params[k].hi;
				return 0;
			}
		}
	return -1;
}

/* TERM.PARAM's value in the plant as the base config makes it (the fish's
 * wake lasts 3.2 s and its added mass is at scale 1 there, not at their
 * neutral 0), asked of the plant rather than written here. */
static double plant_value(const char *robot, char variant, const char *param)
{
	const hil_plant_ops *ops = hil_plant_find(robot);
	char vs[2] = {variant, 0}, err[256];
	void *pl = NULL;
	double v = 0;
	if (!ops || !ops->get_param ||
	    ops->create(&pl, strcmp(robot, "fish") ? NULL : vs, 1, 0, NULL, NULL, err, sizeof err))
		return 0;
	if (ops->get_param(pl, param, &v))
		v = 0;
	ops->destroy(pl);
	return v;
}

/* A value frac of the way from the plant's value base to an end of the
 * range: the end sign says, or the other where that one lies within a
 * quarter of the other's distance of the base (a delay or an added mass
 * has nothing below 0; the fish's wake entrains 0.95 of the fluid, and
 * 0.99 was no edge: an SNR of 0.1, answered "none"). */
static double edge_value(const char *robot, const char *param, double base, double sign, double frac)
{
	double lo = base, hi = base;
	param_range(robot, param, &lo, &hi);
	double end = sign > 0 ? hi : lo, other = sign > 0 ? lo : hi;
	if (fabs(end - base) < 0.25 * fabs(other - base))
		end = other;
	return base + frac * (end - base);
}

static double g_cut_s;   /* the case's record starts this far into the run (0: at its start) */

static int cut_start(const char *dir, double t0);

static int simulate(const opts *o, const char *base, const char *sched, int seed, const hset *st,
		    const char *dir)
{
	char cmd[4096], set[640] = "";
	for (size_t i = 0, l = 0; i < st->n && l < sizeof set; i++, l = strlen(set))
		snprintf(set + l, sizeof set - l, "%s--set %s=%.9g", i ? " " : "", st->name[i], st->v[i]);
	snprintf(cmd, sizeof cmd,
		 "'%s' simulate '%s' --schedule '%s' --seed %d --duration %g %s %s --out '%s' 2>&1",
		 o->hil, base, sched, seed, o->duration + g_cut_s, o->can_log ? "--form a" : "--state-rate 1000",
		 set, dir);
	char out[2048];
	int rc = run(cmd, out, sizeof out);
	if (rc)
		fprintf(stderr, "hidden_effect: %s\n%s", cmd, out);
	if (!rc && g_cut_s > 0 && cut_start(dir, g_cut_s)) {
		fprintf(stderr, "hidden_effect: cannot cut %s/data.csv at %g s\n", dir, g_cut_s);
		rc = -1;
	}
	return rc;
}

/* dir/data.csv from t0 on: its header and the rows stamped t0 or later,
 * each as it was (the stamps are not moved: a log started mid-run). */
static int cut_start(const char *dir, double t0)
{
	char path[1100], tmp[1200], *ln = NULL;
	size_t cap = 0;
	snprintf(path, sizeof path, "%s/data.csv", dir);
	snprintf(tmp, sizeof tmp, "%s/data.csv.tmp", dir);
	FILE *in = fopen(path, "r"), *out = in ? fopen(tmp, "w") : NULL;
	int rc = -1;
	long kept = 0;
	if (!out)
		goto done;
	if (getline(&ln, &cap, in) < 0)
		goto done;
	fputs(ln, out);
	while (getline(&ln, &cap, in) >= 0)
		if (strtod(ln, NULL) >= t0 - 1e-9)
			fputs(ln, out), kept++;
	rc = ferror(in) || kept < 2 ? -1 : 0;
done:
	free(ln);
	if (out && fclose(out))
		rc = -1;
	if (in)
		fclose(in);
	if (!rc && rename(tmp, path))
		rc = -1;
	return rc;
}

static double g_restart = -1;   /* --restart: the engine's multiple shooting (< 0: the plant's) */

static int visibility(const char *base, const char *dir, const hset *set, double *snr, char *chan)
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
	hil_explain_opts eo;
	hil_explain_opts_default(&eo);
	eo.threads = 1;
	eo.restart_s = g_restart;
	rc = hil_explain_visibility(c, &d, &eo, set->n, set->name, set->v, snr, chan, 64, err, sizeof err);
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

/* The answer's accepted terms: whether term is among them, and every
 * name in the answer's order joined by '+' (a pair named "delay+buoyancy").
 * Only an object's first key is an effect's name: what an effect lists
 * inside it is not another effect. */
static int effect_named(const char *js, const char *term, char *all, size_t alln)
{
	const char *e = strstr(js, "\"effects\": [");
	const char *cend = strstr(js, "\"candidates\":");
	int found = 0;
	if (all && alln)
		all[0] = 0;
	if (!e || !cend)
		return 0;
	for (const char *n = strstr(e, "{\"name\": \""); n && n < cend; n = strstr(n + 10, "{\"name\": \"")) {
		char nm[64] = "";
		sscanf(n + 10, "%63[^\"]", nm);
		found |= !strcmp(nm, term);
		if (all && alln) {
			size_t l = strlen(all);
			snprintf(all + l, alln - l, "%s%s", l ? "+" : "", nm);
		}
	}
	return found;
}

/* The value of parameter key among the answer's effects (NAN if none). */
static double effect_value(const char *js, const char *key)
{
	char v[16], first[64];
	double x;
	parse_answer(js, key, v, first, &x);
	return x;
}

/* Cell col of a CSV line: its start, and its length in *len. */
static const char *csv_cell(const char *line, size_t col, size_t *len)
{
	for (size_t k = 0; k < col && line; k++) {
		line = strchr(line, ',');
		if (line)
			line++;
	}
	if (!line) {
		*len = 0;
		return "";
	}
	*len = strcspn(line, ",");
	return line;
}

/* A sensor fault no term of the plant models, made in the record itself:
 * one channel of dir/data.csv scaled (SENSOR_SCALE), late by whole rows
 * (SENSOR_SHIFT; at --state-rate 1000 a row is a tick) or quantized to a
 * coarse step (SENSOR_STEP).  Each is sized to the target SNR as the
 * terms are, the RMS change of the channel over its declared noise, but
 * from the record: no model reads a fault outside the plant.  It is
 * measured on the rows the engine weighs (thinned to its analysis rate):
 * on all rows, the motor current's inrush in the first milliseconds, held
 * back 3 ticks, read as an SNR of 4.3 where the rows weighed give 1.1
 * (the engine found the channel at 1.42 x its noise).  A shift's
 * change also holds the noise's own difference between the samples, 2
 * sd^2 (1 - ar1^k) in the mean square, which is taken off.  Every other
 * cell keeps its text and a changed one is written as hil simulate writes
 * it (%.17g; a shifted cell is the earlier cell's text), so the file
 * differs in that column only.  The channel is drawn (u) among x->chan
 * where the size needed is a sensor's (a scale within 20 %, a shift of
 * at most 10 ticks); where none is, the one that comes nearest.  name gets
 * "CHANNEL.scale", ".shift_ticks" or ".step", *size the factor, the shift
 * or the step.  0, or -1. */
static int sensor_fault(const hmore *x, const char *base, const char *dir, double target, double sign,
			double ar1, double u, char *name, size_t namen, double *size, double *snr, char *chan,
			double *sd_out)
{
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag cd;
	void *pl = NULL;
	char path[1200], tmp[1300], err[256];
	char *buf = NULL, **line = NULL;
	double *y = NULL;
	size_t *wt = NULL;
	int rc = -1;
	FILE *f = NULL;
	if (!c || hil_config_load(base, c, &cd)) {
		free(c);
		return -1;
	}
	const hil_plant_ops *ops = c->ops;
	const char *pn[HIL_MAX_PARAMS];
	for (size_t i = 0; i < c->n_params; i++)
		pn[i] = c->param_name[i];
	if (ops->create(&pl, c->variant[0] ? c->variant : NULL, c->seed, c->n_params, pn, c->param_value, err,
			sizeof err))
		goto out;
	snprintf(path, sizeof path, "%s/data.csv", dir);
	f = fopen(path, "r");
	long len = -1;
	if (!f || fseek(f, 0, SEEK_END) || (len = ftell(f)) < 0 || fseek(f, 0, SEEK_SET))
		goto out;
	buf = malloc((size_t)len + 1);
	if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len)
		goto out;
	buf[len] = 0;
	fclose(f);
	f = NULL;
	size_t nl = 0;
	for (char *p = buf; *p; p++)
		nl += *p == '\n';
	line = malloc((nl + 1) * sizeof *line);
	if (!line)
		goto out;
	size_t n_line = 0;
	for (char *p = buf, *q; *p; p = q + 1) {   /* the lines, their '\n' cut */
		q = strchr(p, '\n');
		line[n_line++] = p;
		if (!q)
			break;
		*q = 0;
	}
	size_t rows = n_line > 1 ? n_line - 1 : 0;
	y = malloc((rows + 1) * sizeof *y);
	wt = malloc((rows + 1) * sizeof *wt);
	if (rows < 40 || !y || !wt)
		goto out;
	/* the rows the engine weighs: the first, then each one its analysis
	 * interval after the last (explain_observe.c) */
	hil_explain_opts eo;
	hil_explain_opts_default(&eo);
	double min_dt = eo.analysis_hz > 0 ? 1.0 / eo.analysis_hz : 0, last = -INFINITY;
	size_t nw = 0;
	for (size_t j = 0; j < rows; j++) {
		size_t lt;
		double t = strtod(csv_cell(line[j + 1], 0, &lt), NULL);
		if (t >= last + min_dt - 1e-9)
			wt[nw++] = j, last = t;
	}
	/* ticks per row, from the first two stamps */
	size_t l0, l1;
	double dt_row = strtod(csv_cell(line[2], 0, &l1), NULL) - strtod(csv_cell(line[1], 0, &l0), NULL);
	long tpr = lround(dt_row * c->rate_hz);
	if (tpr < 1)
		tpr = 1;
	/* each channel: the size it needs, the SNR that gives, whether a sensor would be that far off */
	struct {
		size_t col;
		double size, snr, err, sd;
		int ok;
		const char *name;
	} cand[6];
	size_t nc = 0;
	for (size_t i = 0; i < 6 && x->chan[i]; i++) {
		int port = hil_port_index(ops->out, ops->n_out, x->chan[i]);
		double sd = port >= 0 && ops->noise_sd ? ops->noise_sd(pl, (size_t)port, 1.0 / c->rate_hz) : 0;
		size_t col = 0, cl;
		const char *hd = line[0];
		for (size_t k = 0;; k++) {   /* the column: NAME [UNIT] */
			const char *cc = csv_cell(hd, k, &cl);
			size_t nlen = strlen(x->chan[i]);
			if (!cl)
				break;
			if (cl > nlen && !strncmp(cc, x->chan[i], nlen) && cc[nlen] == ' ') {
				col = k;
				break;
			}
		}
		if (!col || !(sd > 0))
			continue;   /* not in this robot's record, or not weighed */
		for (size_t j = 0; j < rows; j++)
			y[j] = strtod(csv_cell(line[j + 1], col, &cl), NULL);
		double sz = 0, sn = 0;
		int ok = 1;
		if (x->post == SENSOR_SCALE) {
			double ms = 0;
			for (size_t w = 0; w < nw; w++)
				ms += y[wt[w]] * y[wt[w]];
			double e = ms > 0 ? target * sd / sqrt(ms / (double)nw) : INFINITY;
			ok = e <= 0.2;
			e = fmin(e, 0.2);
			sz = 1 + sign * e, sn = e * sqrt(ms / (double)nw) / sd;
		} else if (x->post == SENSOR_SHIFT) {
			double best = INFINITY;
			for (size_t k = 1; k <= 30 && k < rows; k++) {
				double ms = 0;
				for (size_t w = 0; w < nw; w++) {
					size_t j = wt[w], src = j >= k ? j - k : 0;   /* the first row held */
					ms += (y[src] - y[j]) * (y[src] - y[j]);
				}
				ms = ms / (double)nw - 2 * sd * sd * (1 - pow(ar1, (double)k * (double)tpr));
				double s_k = sqrt(fmax(ms, 0)) / sd, e = fabs(log(fmax(s_k, 1e-9) / target));
				if (e < best)
					best = e, sz = (double)k * (double)tpr, sn = s_k;
			}
			ok = sz <= 10 && best < log(1.5);
		} else {
			double q = target * sqrt(12.0) * sd;
			for (int it = 0; it < 3; it++) {   /* the rounding of noisy readings is nearly uniform */
				double ms = 0;
				for (size_t w = 0; w < nw; w++) {
					double dq = q * round(y[wt[w]] / q) - y[wt[w]];
					ms += dq * dq;
				}
				sn = sqrt(ms / (double)nw) / sd;
				sz = q;
				if (it < 2 && sn > 0)
					q *= target / sn;
			}
		}
		cand[nc].col = col, cand[nc].size = sz, cand[nc].snr = sn, cand[nc].ok = ok, cand[nc].sd = sd;
		cand[nc].err = fabs(log(fmax(sn, 1e-9) / target)), cand[nc++].name = x->chan[i];
	}
	if (!nc)
		goto out;
	size_t n_ok = 0, pick = 0;
	for (size_t i = 0; i < nc; i++)
		n_ok += cand[i].ok;
	if (n_ok) {
		size_t want = (size_t)(u * (double)n_ok);
		for (size_t i = 0, k = 0; i < nc; i++)
			if (cand[i].ok && k++ == want)
				pick = i;
	} else {
		for (size_t i = 1; i < nc; i++)
			if (cand[i].err < cand[pick].err)
				pick = i;
	}
	size_t col = cand[pick].col, cl;
	double sz = cand[pick].size;
	long k_rows = lround(sz / (double)tpr);
	snprintf(tmp, sizeof tmp, "%s/data.csv.tmp", dir);
	f = fopen(tmp, "w");
	if (!f)
		goto out;
	fprintf(f, "%s\n", line[0]);
	for (size_t j = 0; j < rows; j++) {
		const char *ln = line[j + 1], *cc = csv_cell(ln, col, &cl);
		fwrite(ln, 1, (size_t)(cc - ln), f);
		if (x->post == SENSOR_SHIFT) {   /* the reading of k rows before (the first row's before that) */
			size_t src = j >= (size_t)k_rows ? j - (size_t)k_rows : 0, sl;
			const char *sc = csv_cell(line[src + 1], col, &sl);
			fwrite(sc, 1, sl, f);
		} else {
			double v = strtod(cc, NULL);
			fprintf(f, "%.17g", x->post == SENSOR_SCALE ? v * sz : sz * round(v / sz));
		}
		fprintf(f, "%s\n", cc + cl);
	}
	if (fclose(f)) {
		f = NULL;
		goto out;
	}
	f = NULL;
	if (rename(tmp, path))
		goto out;
	snprintf(name, namen, "%s.%s", cand[pick].name,
		 x->post == SENSOR_SCALE ? "scale" : x->post == SENSOR_SHIFT ? "shift_ticks" : "step");
	snprintf(chan, 64, "%s", cand[pick].name);
	*size = sz, *snr = cand[pick].snr, *sd_out = cand[pick].sd;
	rc = 0;
out:
	if (f)
		fclose(f);
	if (pl)
		ops->destroy(pl);
	free(y), free(wt), free(line), free(buf);
	hil_config_free(c);
	free(c);
	return rc;
}

/* Scale the effect to the target residual signal-to-noise ratio: a
 * bracket on the size s, proportional steps until it closes.  fx holds the
 * parameters set beside it at values of their own.  The value returned is
 * the one whose record is in data, *snr_out its SNR, chan its channel. */
static double size_effect(const opts *o, const hclass *h, const char *param, double sign, double base_v,
			  double target, const hset *fx, const char *base, const char *sched, int seed,
			  const char *data, double *snr_out, char *chan)
{
	double s = h->kind == 2 ? 0.5 : 1, v = 0, snr = 0, best_s = s, best_err = INFINITY;
	double lo_s = 0, hi_s = INFINITY;
	hset st;
	for (int it = 0; it < 8; it++) {
		int at_bound = 0;
		v = clamp_value(h->robot, param, value_of(h, s, sign, base_v), &at_bound);
		st = *fx;
		hset_add(&st, param, v);
		if (simulate(o, base, sched, seed, &st, data) || visibility(base, data, &st, &snr, chan))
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
		st = *fx;
		hset_add(&st, param, v);
		simulate(o, base, sched, seed, &st, data);
		visibility(base, data, &st, &snr, chan);
	}
	*snr_out = snr;
	return v;
}

static void run_case(const opts *o, int seed, int ci, outcome *r)
{
	const hclass *h = class_at(ci);
	const hmore *x = more_of(ci);
	uint64_t g = 0x9e3779b97f4a7c15ULL ^ ((uint64_t)seed * 0x2545f4914f6cdd1dULL);
	for (int i = 0; i < 4; i++)
		urand(&g);
	memset(r, 0, sizeof *r);
	r->seed = seed, r->cls = ci;
	g_cut_s = 0;   /* a worker runs case after case */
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
	/* the second table's own draws, after all of the old ones (which they
	 * must not move): the parameter among pick, a pair's second sign, how
	 * far towards a range's end, the fixed companion, the sensor's channel */
	double sign2 = 1, frac = 0, fixed_v = 0, u_chan = 0, base2 = 0;
	if (x->label) {
		size_t np = 0;
		while (np < 6 && x->pick[np])
			np++;
		if (np)
			param = x->pick[(size_t)(urand(&g) * (double)np) % np];
		sign2 = urand(&g) < 0.5 ? -1 : 1;
		frac = 0.6 + 0.35 * urand(&g);
		fixed_v = x->fixed_lo + (x->fixed_hi - x->fixed_lo) * urand(&g);
		u_chan = urand(&g);
		if (x->midrun)
			g_cut_s = 0.001 * round(1000 * (1 + 2 * urand(&g)));   /* whole ticks */
		if (param && (h->kind == 3 || x->mode == HC_EDGE))
			base_v = plant_value(h->robot, variant, param);
		if (x->param2 && x->kind2 == 3)
			base2 = plant_value(h->robot, variant, x->param2);
	}
	if (write_base(h->robot, src, base, noise_k, ar1, o->duration, variant)) {
		snprintf(r->note, sizeof r->note, "cannot write the base config");
		return;
	}
	FILE *sf = fopen(sched, "w");
	if (!sf)
		return;
	if (!strcmp(h->robot, "fish")) {   /* a sine of the wheel, then bursts */
		fprintf(sf, "# drawn from seed %d\n0 mode=sine amp=%.0f nu=%.3f\n", seed, amp, nu);
		fprintf(sf, "%.2f mode=burst omega=%.0f t_on=%.2f t_off=%.2f\n", g_cut_s + o->duration / 2, omega,
			on, off);
	} else {
		fprintf(sf, "# drawn from seed %d\n0 f=%.3f beta_l=%.1f beta_r=%.1f psi_m=%.1f psi_b=%.0f\n", seed,
			f, beta, beta, psi_m, psi_b);
		fprintf(sf, "%.2f beta_l=%.1f beta_r=%.1f\n", g_cut_s + o->duration / 2, beta + turn, beta - turn);
	}
	fclose(sf);
	/* scale the effect to the target residual signal-to-noise ratio */
	double v = 0, snr = 0, val2 = 0, snr1 = 0, snr2 = 0, sd_chan = 1;
	char chan[64] = "", chan1[64] = "", chan2[64] = "", sparam[64] = "";
	hset fx = {0}, none = {0}, st = {0};
	if (x->fixed)
		hset_add(&fx, x->fixed, fixed_v);
	if (x->mode == HC_EDGE) {   /* not scaled: as far off as the draw says */
		v = edge_value(h->robot, param, base_v, sign, frac);
		hset_add(&st, param, v);
		if (simulate(o, base, sched, seed, &st, data)) {
			snprintf(r->note, sizeof r->note, "simulate failed");
			return;
		}
		visibility(base, data, &st, &snr, chan);
	} else if (param) {
		v = size_effect(o, h, param, sign, base_v, target, &fx, base, sched, seed, data, &snr, chan);
		if (x->mode == HC_PAIR) {   /* the second term sized alone too, then both at once */
			hclass h2 = *h;
			h2.param = x->param2, h2.ref = x->ref2, h2.kind = x->kind2;
			snr1 = snr;
			snprintf(chan1, sizeof chan1, "%s", chan);
			val2 = size_effect(o, &h2, x->param2, sign2, base2, target, &none, base, sched, seed, data,
					 &snr2, chan2);
			st = fx;
			hset_add(&st, param, v);
			hset_add(&st, x->param2, val2);
			if (simulate(o, base, sched, seed, &st, data)) {
				snprintf(r->note, sizeof r->note, "simulate failed");
				return;
			}
			visibility(base, data, &st, &snr, chan);
		}
	} else if (simulate(o, base, sched, seed, &none, data)) {
		snprintf(r->note, sizeof r->note, "simulate failed");
		return;
	} else if (x->mode == HC_SENSOR &&
		   sensor_fault(x, base, data, target, sign, ar1, u_chan, sparam, sizeof sparam, &v, &snr, chan,
				&sd_chan)) {
		snprintf(r->note, sizeof r->note, "cannot change the record's channel");
		return;
	}
	r->snr = snr, r->truth = v;
	snprintf(r->param, sizeof r->param, "%s", param ? param : sparam);
	if (x->fixed)   /* the parameter judged is the one drawn, not the one sized */
		snprintf(r->param, sizeof r->param, "%s", x->fixed), r->truth = fixed_v;
	if (x->mode == HC_PAIR)
		snprintf(r->param2, sizeof r->param2, "%s", x->param2), r->truth2 = val2;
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
	const char *judged = x->fixed ? x->fixed : param;
	parse_answer(js, judged, r->verdict, r->answer, &fitted);
	if (x->mode == HC_PAIR && !strcmp(r->verdict, "effect"))
		effect_named(js, "", r->answer, sizeof r->answer);
	if (rc || !r->verdict[0]) {
		snprintf(r->note, sizeof r->note, "hil explain exited %d", rc);
		snprintf(r->answer, sizeof r->answer, "error");
	} else if (!strcmp(r->verdict, "none") || !strcmp(r->verdict, "unexplained")) {
		snprintf(r->answer, sizeof r->answer, "%s", r->verdict);
	}
	const char *want = !strcmp(h->name, "decoy") ? "unexplained" : h->name;
	r->correct = !strcmp(r->answer, want) &&
		     (!param || !strcmp(h->name, "decoy") || !strcmp(r->verdict, "effect"));
	if (x->mode == HC_PAIR)   /* both terms among the effects, in either order */
		r->correct = !strcmp(r->verdict, "effect") && effect_named(js, h->name, NULL, 0) &&
			     effect_named(js, x->name2, NULL, 0);
	r->fitted = fitted;
	/* within 20 % of the effect's size: of the value, or of its distance from 1 for a scale */
	double size = h->kind == 3 && !x->fixed ? fabs(r->truth - base_v) : fabs(r->truth);
	r->param_ok = r->correct && param && strcmp(h->name, "decoy") && isfinite(fitted) &&
		      fabs(fitted - r->truth) <= 0.2 * size;
	if (x->mode == HC_PAIR) {
		double size2 = x->kind2 == 3 ? fabs(val2 - base2) : fabs(val2);
		r->fitted2 = effect_value(js, x->param2);
		r->param2_ok = r->correct && isfinite(r->fitted2) && fabs(r->fitted2 - val2) <= 0.2 * size2;
	}
	if (o->shuffle_every > 0 && (seed % o->shuffle_every) == 0) {
		char cmd2[4200];
		static char js2[1 << 20];
		snprintf(cmd2, sizeof cmd2, "'%s' explain --config '%s' --data '%s' %s --json --quiet --threads 1 --shuffle %d 2>/dev/null",
			 o->hil, base, data, extra, seed + 7);
		char v2[16], a2[64];
		double f2;
		run(cmd2, js2, sizeof js2);
		parse_answer(js2, judged, v2, a2, &f2);
		if (x->mode == HC_PAIR && !strcmp(v2, "effect"))
			effect_named(js2, "", a2, sizeof a2);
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
	/* what a class of the second table hid besides, before the usual note */
	char pre[200] = "";
	if (x->mode == HC_PAIR)
		snprintf(pre, sizeof pre, "and %s = %.4g (fitted %.4g); alone snr %.2f in %s, %.2f in %s; ",
			 x->param2, val2, r->fitted2, snr1, chan1, snr2, chan2);
	else if (x->fixed)
		snprintf(pre, sizeof pre, "with %s = %.4g (fitted %.4g); ", param, v, effect_value(js, param));
	else if (x->mode == HC_EDGE)
		snprintf(pre, sizeof pre, "%.0f %% of the way from %.4g to the range's end; ", 100 * frac, base_v);
	else if (x->mode == HC_SENSOR && x->post == SENSOR_STEP)
		snprintf(pre, sizeof pre, "a step of %.1f noise SDs; ", v / sd_chan);
	else if (x->midrun)
		snprintf(pre, sizeof pre, "the record from %.3f s; ", g_cut_s);
	if (!strcmp(h->robot, "fish"))
		snprintf(r->note, sizeof r->note, "%srobot %c; snr %.2f in %s; noise x%.2f, ar1 %.2f; sine %.0f deg/s at %.1f rad/s",
			 pre, variant,
			 snr, chan[0] ? chan : "-", noise_k, ar1, amp, nu);
	else
		snprintf(r->note, sizeof r->note, "%ssnr %.2f in %s; noise x%.2f, ar1 %.2f; f %.2f Hz, beta %.0f deg",
			 pre, snr, chan[0] ? chan : "-", noise_k, ar1, f, beta);
}

static int parse_opts(int argc, char **argv, opts *o)
{
	*o = (opts){.seeds = 10, .first = 1000, .jobs = 2, .duration = 8, .shuffle_every = 5, .tables = 1};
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
		else if (!strcmp(a, "--except"))
			o->except = v;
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
		else if (!strcmp(a, "--classes")) {
			o->tables = !strcmp(v, "old") ? 1 : !strcmp(v, "new") ? 2 : !strcmp(v, "all") ? 3 : 0;
			if (!o->tables) {
				fprintf(stderr, "hidden_effect: --classes takes old, new or all, not %s\n", v);
				return -1;
			}
		} else {
			fprintf(stderr, "hidden_effect: unknown option %s\n", a);
			return -1;
		}
	}
	if (!o->hil || !o->configs || !o->work || o->seeds < 1 || o->jobs < 1 || !(o->duration > 1)) {
		fprintf(stderr, "usage: hidden_effect --hil HIL --configs DIR --work DIR [--seeds N] "
				"[--first S] [--duration S] [--jobs J] [--json FILE] [--class ROBOT/NAME] "
				"[--shuffle-every K] [--fish-variant A|B|C|D] [--no-commands] [--can-log] [--restart S] [--keep] "
				"[--classes old|new|all] [--except ROBOT/CLASS,...] [-v]\n");
		return -1;
	}
	return 0;
}

/* The old class an answer names: the confusion matrix's columns. */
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
	int seeds[4096], cls[4096], skipped = 0, skipped_mid = 0;
	for (int i = 0; i < o.seeds; i++)
		for (size_t c = 0; c < N_ALL && n < 4096; c++) {
			const hclass *h = class_at((int)c);
			char full[96];
			snprintf(full, sizeof full, "%s/%s", h->robot, class_name((int)c));
			/* a class --class names runs whichever table it is in */
			int named = o.only && !strcmp(o.only, full);
			if (!named && (!(o.tables & (c < N_CLASSES ? 1 : 2)) || (o.only && strcmp(o.only, h->robot))))
				continue;
			if (listed(o.except, full))
				continue;
			if (more_of((int)c)->mode == HC_SENSOR && o.can_log) {   /* its fault is made in a data.csv */
				skipped++;
				continue;
			}
			/* a record cut from a data.csv; a controller's schedule
			 * replayed from its own start could not join it mid-run */
			if (more_of((int)c)->midrun && (o.can_log || o.no_commands)) {
				skipped_mid++;
				continue;
			}
			int m = (int)(c - N_CLASSES);
			seeds[n] = c < N_CLASSES  ? o.first + (int)c + (int)N_CLASSES * i
				   : m < N_MORE_OLD ? o.first + MORE_SEED + m + N_MORE_OLD * i
						    : o.first + MID_SEED + (m - N_MORE_OLD) + ((int)N_MORE - N_MORE_OLD) * i;
			cls[n++] = (int)c;
		}
	if (skipped)
		fprintf(stderr, "hidden_effect: %d cases of sensor faults left out: they change a data.csv, "
				"and --can-log records a can.log\n", skipped);
	if (skipped_mid)
		fprintf(stderr, "hidden_effect: %d cases of records started mid-run left out: they are cut from "
				"a data.csv with its commands (not with --can-log or --no-commands)\n", skipped_mid);
	/* the decoys first: their analysis runs every round (no term settles
	 * them), 3-5 x a named effect's, and one of them left for last kept a
	 * worker busy for half a minute after the other had finished */
	for (size_t a = 0, d = 0; a < n; a++)
		if (wants_unexplained(class_at(cls[a]))) {
			int sv = seeds[a], cv = cls[a];
			memmove(&seeds[d + 1], &seeds[d], (a - d) * sizeof *seeds);
			memmove(&cls[d + 1], &cls[d], (a - d) * sizeof *cls);
			seeds[d] = sv, cls[d++] = cv;
		}
	outcome *res = calloc(n, sizeof *res);
	if (!res)
		return 1;
	if (mkdir(o.work, 0777) && errno != EEXIST) {   /* not a MISS per case: the run cannot start */
		fprintf(stderr, "hidden_effect: --work %s: %s\n", o.work, strerror(errno));
		return 2;
	}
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
			       got, n, r.seed, class_at(r.cls)->robot, class_name(r.cls), r.answer,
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
	/* confusion matrix: rows the hidden class, columns the answer (the old
	 * classes' terms: a pair's answer of two terms is "other") */
	int conf[N_ALL][N_CLASSES + 1];
	memset(conf, 0, sizeof conf);
	int total[N_ALL] = {0}, right[N_ALL] = {0}, pfit = 0, pok = 0, shuf = 0, shuf_same = 0;
	for (size_t i = 0; i < n; i++) {
		const hclass *h = class_at(res[i].cls);
		int a = class_index(h->robot, res[i].answer);
		conf[res[i].cls][a < 0 ? (int)N_CLASSES : a]++;
		total[res[i].cls]++;
		right[res[i].cls] += res[i].correct;
		if (res[i].correct && res[i].param[0] && !wants_unexplained(h))
			pfit++, pok += res[i].param_ok;
		if (res[i].correct && res[i].param2[0])
			pfit++, pok += res[i].param2_ok;
		shuf += res[i].shuffled, shuf_same += res[i].shuffled && res[i].shuffled_same;
	}
	int fail = 0, width = 12;   /* the rows' names: the old classes' fit in 12 */
	for (size_t c = 0; c < N_ALL; c++)
		if (total[c] && (int)strlen(class_name((int)c)) > width)
			width = (int)strlen(class_name((int)c));
	const char *robots[2] = {"manta", "fish"};
	for (int rb = 0; rb < 2; rb++) {
		int any = 0;
		for (size_t c = 0; c < N_ALL; c++)
			any |= !strcmp(class_at((int)c)->robot, robots[rb]) && total[c];
		if (!any)
			continue;
		printf("\n%s: confusion matrix (rows: hidden; columns: answer; 'unexpl' = unexplained)\n%-*s",
		       robots[rb], width, "");
		for (size_t c = 0; c < N_CLASSES; c++)
			if (!strcmp(classes[c].robot, robots[rb]))
				printf(" %6.6s", !strcmp(classes[c].name, "decoy") ? "unexpl" : classes[c].name);
		printf("  other\n");
		for (size_t c = 0; c < N_ALL; c++) {
			const hclass *h = class_at((int)c);
			if (!total[c] || strcmp(h->robot, robots[rb]))
				continue;
			printf("%-*s", width, class_name((int)c));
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
			for (size_t c = 0, any = 0; c < N_ALL; c++) {   /* the tables run, and a class named */
				const hclass *h = class_at((int)c);
				if (!(o.tables & (c < N_CLASSES ? 1 : 2)) && !total[c])
					continue;
				fprintf(f, "%s\n  {\"class\": \"%s/%s\", \"n\": %d, \"accuracy\": %.4f, \"answers\": {",
					any++ ? "," : "", h->robot, class_name((int)c), total[c],
					total[c] ? (double)right[c] / total[c] : 0);
				int first = 1;
				for (size_t k = 0; k < N_CLASSES; k++)
					if (!strcmp(classes[k].robot, h->robot)) {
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
