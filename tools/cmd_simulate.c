/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_simulate.c - `hil simulate`: synthetic data with a known answer.  The
 * robot config's plant runs in closed loop with the robot's reference
 * controller law in this process, tick by tick at the config's rate and as
 * fast as it can, and the run is written in one of the two documented forms
 * of measured data (hil/data/hil_data.h) with the parameters in truth.json.
 *
 * One tick k -> k+1, as the bridge in lockstep: the commands sent at tick k
 * are applied, the plant steps, the feedback frames due at tick k+1 go out
 * (each on its DBC cycle and phase, through the config's bindings and the
 * DBC codec), PlantSync when due, and on each sync the controller runs at
 * t = (k+1) dt on the feedback frames it has received, answering with its
 * command frames.  Both sides see only the decoded frames, so form (a) is
 * what the bus would carry.
 */
#include "closed_loop.h"
#include "hil.h"
#include "hil_cmd.h"

#include <errno.h>
#include <limits.h>
#include <unistd.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char usage[] =
	"usage: hil simulate CONFIG [--set TERM.PARAM=VALUE]... [--seed N] [--duration S]\n"
	"                           [--schedule FILE] [--form a|b] [--state-rate HZ]\n"
	"                           [--tracking-rate HZ] --out DIR\n";

static const char help_text[] =
	"\n"
	"Synthetic measured data with a known answer.  Runs the plant of the robot\n"
	"config CONFIG in closed loop with the robot's reference controller law\n"
	"(the manta's crank phase loops, P1/P2, depth hold and tail; the fish's wheel\n"
	"speed PI), in this process, at the config's loop.rate_hz, as fast as the\n"
	"machine allows, with the plant's configured sensor noise drawn from its\n"
	"seeded generators.  Both sides exchange the frames of the config's catalog\n"
	"through its bindings, as the bridge does in lockstep.\n"
	"\n"
	"  --set TERM.PARAM=VALUE  set an extension parameter (as plant.params in the\n"
	"                       config; `hil run --params PLANT` lists them); repeatable,\n"
	"                       overrides the config's value; a value outside the\n"
	"                       term's range (other than its neutral) is refused, and\n"
	"                       so is a term that cannot act in this config (the record\n"
	"                       the same bit for bit even at its range's end: exit 2,\n"
	"                       no truth.json); a value past what the run reaches is\n"
	"                       said\n"
	"  --seed N             the plant's seed (default: the config's loop.seed)\n"
	"  --duration S         simulated seconds (default: the config's loop.duration_s)\n"
	"  --schedule FILE      the controller's setpoints (controllers/README.md);\n"
	"                       default controllers/schedules/manta_forward.sched or\n"
	"                       fish_swim.sched beside the config's folder\n"
	"  --form a|b           a: can.log (candump -L: the controller's command frames,\n"
	"                          the plant's feedback frames on their cycle times and\n"
	"                          PlantSync, stamped in simulated time from 0) and\n"
	"                          tracking.csv (t [s],x [m],y [m],heading [rad]: the\n"
	"                          true position and heading, as an overhead camera);\n"
	"                       b: data.csv (default): t [s], the plant's output ports,\n"
	"                          then its input ports: the command in force, i.e. the\n"
	"                          last one sent at or before t (applied from the next\n"
	"                          tick); a header of NAME [UNIT]\n"
	"  --state-rate HZ      rows of data.csv per second, a whole number of loop ticks\n"
	"                       apart (default: record.state_rate_hz, raised to the\n"
	"                       fastest command message's rate so that every command\n"
	"                       is in the file; a slower rate is warned about:\n"
	"                       hil explain cannot replay commands that are not there)\n"
	"  --tracking-rate HZ   rows of tracking.csv per second, a whole number of loop\n"
	"                       ticks apart (default 25)\n"
	"  --out DIR            where the files go (created); truth.json there holds the\n"
	"                       config, robot, plant, seed, rate, duration, schedule, form\n"
	"                       and every parameter set\n"
	"\n"
	"Exit status: 0 done, 1 runtime failure, 2 bad input (the message names the\n"
	"option or the file, line and field).\n"
	"\n"
	"Example:\n"
	"  hil simulate configs/manta.yaml --set delay.delay_s=0.02 --seed 7 \\\n"
	"      --duration 10 --form a --out out/sim\n"
	"  hil dbc decode configs/manta.dbc out/sim/can.log | head\n";

#define SIM_MAX_SET HIL_MAX_PARAMS

typedef struct sim_opts {
	const char *config, *schedule, *out;
	char form;
	int seed_set;
	uint64_t seed;
	double duration_s, state_rate_hz, tracking_rate_hz;
	size_t n_set;
	char set_name[SIM_MAX_SET][64];
	double set_value[SIM_MAX_SET];
} sim_opts;

static int bad(const char *opt, const char *val, const char *want)
{
	fprintf(stderr, "hil simulate: %s: '%s': %s\n%s", opt, val, want, usage);
	return HIL_EXIT_BADINPUT;
}

static int parse_set(sim_opts *o, const char *arg)
{
	const char *eq = strchr(arg, '=');
	if (!eq || eq == arg || (size_t)(eq - arg) >= sizeof o->set_name[0] || !strchr(arg, '.'))
		return bad("--set", arg, "expected TERM.PARAM=VALUE");
	if (o->n_set == SIM_MAX_SET)
		return bad("--set", arg, "too many --set");
	double v;
	if (hil_cmd_num(eq + 1, -INFINITY, INFINITY, &v))
		return bad("--set", arg, "the value is not a finite number");
	snprintf(o->set_name[o->n_set], sizeof o->set_name[0], "%.*s", (int)(eq - arg), arg);
	o->set_value[o->n_set++] = v;
	return 0;
}

static int parse_opts(int argc, char **argv, sim_opts *o)
{
	static const struct option lo[] = {
		{"set", required_argument, 0, 'S'},      {"seed", required_argument, 0, 's'},
		{"duration", required_argument, 0, 'd'}, {"schedule", required_argument, 0, 'c'},
		{"form", required_argument, 0, 'f'},     {"out", required_argument, 0, 'o'},
		{"state-rate", required_argument, 0, 'r'}, {"tracking-rate", required_argument, 0, 't'},
		{"help", no_argument, 0, 'h'},           {0, 0, 0, 0},
	};
	int ch, rc;
	double v;
	memset(o, 0, sizeof *o);
	o->form = 'b';
	o->tracking_rate_hz = 25;
	optind = 1;
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'S':
			if ((rc = parse_set(o, optarg)))
				return rc;
			break;
		case 's': {
			char *end;
			errno = 0;
			unsigned long long s = strtoull(optarg, &end, 0);
			if (!*optarg || *end || errno || optarg[0] == '-')
				return bad("--seed", optarg, "expected an unsigned integer");
			o->seed = s, o->seed_set = 1;
			break;
		}
		case 'd':
			if (hil_cmd_num(optarg, 1e-6, 1e6, &o->duration_s))
				return bad("--duration", optarg, "expected seconds in (0, 1e6]");
			break;
		case 'c': o->schedule = optarg; break;
		case 'f':
			if (strcmp(optarg, "a") && strcmp(optarg, "b"))
				return bad("--form", optarg, "expected a or b");
			o->form = optarg[0];
			break;
		case 'o': o->out = optarg; break;
		case 'r':
			if (hil_cmd_num(optarg, 1e-3, 1e6, &v))
				return bad("--state-rate", optarg, "expected a rate [Hz] > 0");
			o->state_rate_hz = v;
			break;
		case 't':
			if (hil_cmd_num(optarg, 1e-3, 1e6, &v))
				return bad("--tracking-rate", optarg, "expected a rate [Hz] > 0");
			o->tracking_rate_hz = v;
			break;
		case 'h':
			printf("%s%s", usage, help_text);
			return -1;
		default:
			return bad("option", argv[optind - 1], "unknown option or missing value");
		}
	}
	if (optind != argc - 1)
		return bad("CONFIG", optind + 1 < argc ? argv[optind + 1] : "", "expected one config file");
	o->config = argv[optind];
	if (!o->out)
		return bad("--out", "", "an output directory is required");
	return 0;
}

/* ----------------------------------------------------------------- files */

static void csv_header(FILE *f, const hil_plant_ops *ops)
{
	fprintf(f, "t [s]");
	for (size_t i = 0; i < ops->n_out; i++)
		fprintf(f, ",%s [%s]", ops->out[i].name, ops->out[i].unit);
	for (size_t i = 0; i < ops->n_in; i++)
		fprintf(f, ",%s [%s]", ops->in[i].name, ops->in[i].unit);
	fprintf(f, "\n");
}

static void csv_row(FILE *f, const hil_plant_ops *ops, double t, const double *y, const double *u)
{
	fprintf(f, "%.9f", t);
	for (size_t i = 0; i < ops->n_out; i++)
		fprintf(f, ",%.17g", y[i]);
	for (size_t i = 0; i < ops->n_in; i++)
		fprintf(f, ",%.17g", u[i]);
	fprintf(f, "\n");
}

typedef struct track_ports { int x, y, h; } track_ports;

static track_ports find_track(const hil_plant_ops *ops)
{
	track_ports p;
	p.x = hil_port_index(ops->out, ops->n_out, "pos.n");
	if (p.x < 0)
		p.x = hil_port_index(ops->out, ops->n_out, "pos.x");
	p.y = hil_port_index(ops->out, ops->n_out, "pos.e");
	if (p.y < 0)
		p.y = hil_port_index(ops->out, ops->n_out, "pos.y");
	p.h = hil_port_index(ops->out, ops->n_out, "att.yaw");
	if (p.h < 0)
		p.h = hil_port_index(ops->out, ops->n_out, "heading");
	return p;
}


static int write_truth(const char *dir, const sim_opts *o, const hil_config *c,
		       const char *sched, double dur, const hil_cl *k, int64_t every, int cmd_lost)
{
	uint64_t frames = hil_cl_frames(k), clamped, not_encoded;
	hil_cl_feedback_losses(k, &clamped, &not_encoded);
	char path[4096];
	snprintf(path, sizeof path, "%s/truth.json", dir);
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	fprintf(f, "{\n  \"config\": ");
	hil_json_str(f, c->path);
	fprintf(f, ",\n  \"robot\": ");
	hil_json_str(f, c->robot);
	fprintf(f, ",\n  \"plant\": ");
	hil_json_str(f, c->plant);
	fprintf(f, ",\n  \"variant\": ");
	hil_json_str(f, c->variant);
	fprintf(f, ",\n  \"seed\": %" PRIu64 ",\n  \"rate_hz\": %.17g,\n  \"duration_s\": %.17g,\n",
		c->seed, c->rate_hz, dur);
	fprintf(f, "  \"schedule\": ");
	hil_json_str(f, sched);
	fprintf(f, ",\n  \"form\": \"%c\",\n  \"frames\": %" PRIu64 ",\n", o->form, frames);
	if (o->form == 'b')   /* commands_lost: the rows hold only some of the commands */
		fprintf(f, "  \"data_rate_hz\": %.17g,\n  \"commands_lost\": %s,\n", c->rate_hz / (double)every,
			cmd_lost ? "true" : "false");
	fprintf(f, "  \"feedback_clamped\": %" PRIu64 ",\n  \"feedback_not_encoded\": %" PRIu64
		   ",\n  \"params\": {", clamped, not_encoded);
	for (size_t i = 0; i < c->n_params; i++) {
		fprintf(f, "%s\n    ", i ? "," : "");
		hil_json_str(f, c->param_name[i]);
		fprintf(f, ": %.17g", c->param_value[i]);
	}
	fprintf(f, "%s}\n}\n", c->n_params ? "\n  " : "");
	return fclose(f) ? -errno : 0;
}

/* --------------------------------------------------------------- the run */

/* The extension table's entry of TERM.PARAM, or NULL. */
static const plant_ext_param *ext_param(const hil_plant_ops *ops, const char *name)
{
	size_t n = 0;
	const plant_ext_desc *e = ops->extensions ? ops->extensions(&n) : NULL;
	const char *dot = strchr(name, '.');
	for (size_t i = 0; dot && i < n; i++) {
		if (strlen(e[i].name) != (size_t)(dot - name) || strncmp(e[i].name, name, (size_t)(dot - name)))
			continue;
		for (size_t k = 0; k < e[i].n_params; k++)
			if (strcmp(e[i].params[k].name, dot + 1) == 0)
				return &e[i].params[k];
	}
	return NULL;
}

static int apply_sets(hil_config *c, const sim_opts *o)
{
	for (size_t i = 0; i < o->n_set; i++) {
		const plant_ext_param *ep = ext_param(c->ops, o->set_name[i]);
		double v = o->set_value[i];
		if (c->ops->check_param(o->set_name[i], v)) {
			fprintf(stderr, "hil simulate: --set %s=%g: not a parameter of plant %s "
				"(hil run --params %s)\n", o->set_name[i], v, c->plant, c->plant);
			return HIL_EXIT_BADINPUT;
		}
		if (ep && (v < ep->lo || v > ep->hi) && v != ep->neutral) {
			fprintf(stderr, "hil simulate: --set %s=%g: outside its range [%g, %g] %s "
				"(neutral %g)\n", o->set_name[i], v, ep->lo, ep->hi, ep->unit, ep->neutral);
			return HIL_EXIT_BADINPUT;
		}
		size_t k = 0;
		while (k < c->n_params && strcmp(c->param_name[k], o->set_name[i]))
			k++;
		if (k == HIL_MAX_PARAMS) {
			fprintf(stderr, "hil simulate: --set %s: too many parameters\n", o->set_name[i]);
			return HIL_EXIT_BADINPUT;
		}
		snprintf(c->param_name[k], sizeof c->param_name[k], "%s", o->set_name[i]);
		c->param_value[k] = o->set_value[i];
		if (k == c->n_params)
			c->n_params++;
	}
	return 0;
}

/* A row rate that is no whole number of loop ticks: said, exit status 2. */
static int refuse_rate(const char *opt, double rate, double loop_hz, double ticks)
{
	fprintf(stderr, "hil simulate: %s %g: the loop runs at %g Hz (loop.rate_hz), so a row every %.4g "
			"ticks is not possible: give a rate it divides into whole ticks\n", opt, rate, loop_hz, ticks);
	return HIL_EXIT_BADINPUT;
}

/* The command message that comes most often (the shortest GenMsgCycleTime
 * among the config's commands that drive a plant input), or NULL. */
static const can_msgdef *fastest_command(const hil_config *c)
{
	const can_msgdef *best = NULL;
	for (size_t i = 0; i < c->n_rx; i++) {
		const can_msgdef *m = c->rx[i].msg;
		if (c->rx[i].n && m->cycle_ms > 0 && (!best || m->cycle_ms < best->cycle_ms))
			best = m;
	}
	return best;
}

/* data.csv's row interval in ticks.  Its command columns hold the command
 * in force at each row, so a row interval longer than the fastest command
 * message's cycle loses commands: a replay of the file (hil explain) then
 * holds each kept command for the whole interval, which no model fits to
 * the sensor noise.  Without --state-rate the interval is the config's
 * record.state_rate_hz, shortened to that cycle (and said so); with it, the
 * rate must give a whole number of ticks, and one that loses commands is
 * warned about.  *lost: 1 when the rows hold only some of the commands. */
static int g_dry;   /* the comparison run: its notes were said by the real one */

static int data_every(const sim_opts *o, const hil_config *c, int64_t *every, int *lost)
{
	double ticks;
	int whole = hil_whole_ticks(c->rate_hz, o->state_rate_hz > 0 ? o->state_rate_hz : c->state_rate_hz, &ticks);
	*lost = 0;
	if (o->form == 'b' && o->state_rate_hz > 0 && !whole)
		return refuse_rate("--state-rate", o->state_rate_hz, c->rate_hz, ticks);
	*every = llround(ticks) < 1 ? 1 : llround(ticks);
	const can_msgdef *m = o->form == 'b' ? fastest_command(c) : NULL;
	if (!m)
		return 0;
	int64_t cyc = llround(m->cycle_ms * 1e-3 * c->rate_hz);
	if (cyc < 1)
		cyc = 1;
	if (*every <= cyc)
		return 0;
	if (o->state_rate_hz > 0) {
		*lost = 1;
		if (!g_dry)
		fprintf(stderr, "hil simulate: warning: --state-rate %g: %s comes every %d ms and a row every "
				"%g ms holds only some of them; a replay of data.csv (hil explain) holds each "
				"kept command for the whole row, which no model fits to the noise (--state-rate "
				"%g or more keeps every one, or --form a)\n", o->state_rate_hz, m->name,
			m->cycle_ms, 1e3 * (double)*every / c->rate_hz, 1e3 / m->cycle_ms);
		return 0;
	}
	if (!g_dry)
	fprintf(stderr, "hil simulate: data.csv at %g Hz, not record.state_rate_hz's %g: %s comes every %d ms, "
			"and every command is kept\n", c->rate_hz / (double)cyc, c->state_rate_hz, m->name,
		m->cycle_ms);
	*every = cyc;
	return 0;
}

static FILE *open_out(const char *dir, const char *name)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	FILE *f = fopen(path, "w");
	if (!f)
		fprintf(stderr, "hil simulate: %s: %s\n", path, strerror(errno));
	return f;
}

static int mkdirs(const char *dir)
{
	char p[4096];
	snprintf(p, sizeof p, "%s", dir);
	for (char *q = p + 1; *q; q++) {
		if (*q != '/')
			continue;
		*q = 0;
		if (mkdir(p, 0777) && errno != EEXIST)
			return -errno;
		*q = '/';
	}
	if (mkdir(p, 0777) && errno != EEXIST)
		return -errno;
	return 0;
}

/* The run: its files, or (dry) only a digest of the plant's outputs at every
 * tick, to compare with another run. */
static int run_digest(const sim_opts *o, hil_config *c, int dry, uint64_t *digest)
{
	uint64_t h = 1469598103934665603ull;
	const hil_plant_ops *ops = c->ops;
	hil_cl *k = NULL;
	void *plant = NULL;
	char sched[4096], err[512];
	const char *names[HIL_MAX_PARAMS];
	FILE *data = NULL, *track = NULL, *can = NULL;
	double dt = 1.0 / c->rate_hz;
	int rc = HIL_EXIT_RUNTIME;
	double *u = calloc(ops->n_in + 1, sizeof *u), *u_next = calloc(ops->n_in + 1, sizeof *u);
	double *y = calloc(ops->n_out + 1, sizeof *y);
	if (!u || !u_next || !y)
		goto out;
	if (o->schedule)
		snprintf(sched, sizeof sched, "%s", o->schedule);
	else
		hil_cl_default_schedule(c, sched, sizeof sched);
	if ((rc = hil_cl_open(&k, c, sched, err, sizeof err))) {
		fprintf(stderr, "hil simulate: %s\n", err);
		goto out;
	}
	rc = HIL_EXIT_RUNTIME;
	for (size_t i = 0; i < c->n_params; i++)
		names[i] = c->param_name[i];
	if (ops->create(&plant, c->variant[0] ? c->variant : NULL, c->seed, c->n_params, names,
			c->param_value, err, sizeof err)) {
		fprintf(stderr, "hil simulate: %s: %s\n", c->path, err);
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	int64_t every;
	int cmd_lost;
	double tt;
	if (!hil_whole_ticks(c->rate_hz, o->tracking_rate_hz, &tt) && o->form == 'a') {
		rc = refuse_rate("--tracking-rate", o->tracking_rate_hz, c->rate_hz, tt);
		goto out;
	}
	int64_t tevery = llround(tt) < 1 ? 1 : llround(tt);
	if ((rc = data_every(o, c, &every, &cmd_lost)))
		goto out;
	rc = HIL_EXIT_RUNTIME;
	if (!dry && mkdirs(o->out)) {
		fprintf(stderr, "hil simulate: %s: %s\n", o->out, strerror(errno));
		goto out;
	}
	if (!dry && o->form == 'b' && !(data = open_out(o->out, "data.csv")))
		goto out;
	if (!dry && o->form == 'a' && (!(can = open_out(o->out, "can.log")) ||
				       !(track = open_out(o->out, "tracking.csv"))))
		goto out;
	hil_cl_log(k, can);
	double dur = o->duration_s > 0 ? o->duration_s : c->duration_s;
	int64_t n_ticks = (int64_t)llround(dur * c->rate_hz);
	track_ports tp = find_track(ops);
	ops->inputs0(plant, u);
	memcpy(u_next, u, ops->n_in * sizeof *u);
	ops->outputs(plant, y);
	if (data)
		csv_header(data, ops);
	if (track)
		fprintf(track, "t [s],x [m],y [m],heading [rad]\n");
	int64_t next_progress = (int64_t)llround(10 * c->rate_hz);
	for (int64_t tick = 0;; tick++) {
		/* the tick's frames and the controller on a sync, then the rows */
		hil_cl_tick(k, tick, y, u_next);
		double t = (double)tick * dt;
		if (data && tick % every == 0)
			csv_row(data, ops, t, y, u_next);
		if (track && tick % tevery == 0)
			fprintf(track, "%.9f,%.17g,%.17g,%.17g\n", t, tp.x >= 0 ? y[tp.x] : NAN,
				tp.y >= 0 ? y[tp.y] : NAN, tp.h >= 0 ? y[tp.h] : NAN);
		if (tick >= n_ticks)
			break;
		memcpy(u, u_next, ops->n_in * sizeof *u);
		if (ops->step(plant, u, dt)) {
			fprintf(stderr, "hil simulate: the plant failed at t=%.3f s\n", t);
			goto out;
		}
		ops->outputs(plant, y);
		const unsigned char *b = (const unsigned char *)y;
		for (size_t i = 0; i < ops->n_out * sizeof *y; i++)
			h = (h ^ b[i]) * 1099511628211ull;
		if (!dry && tick + 1 >= next_progress) {
			fprintf(stderr, "hil simulate: %.0f of %.0f s\n", (double)(tick + 1) * dt, dur);
			next_progress += (int64_t)llround(10 * c->rate_hz);
		}
	}
	*digest = h;
	if (dry) {
		rc = 0;
		goto out;
	}
	uint64_t clamped, not_encoded;
	hil_cl_feedback_losses(k, &clamped, &not_encoded);
	if (clamped || not_encoded)
		fprintf(stderr, "hil simulate: warning: %" PRIu64 " feedback signals went out at their "
			"range's limit, %" PRIu64 " feedback frames not at all (a NaN output): the "
			"controller saw less than the plant did (truth.json)\n", clamped, not_encoded);
	if (write_truth(o->out, o, c, sched, dur, k, every, cmd_lost)) {
		fprintf(stderr, "hil simulate: %s/truth.json: %s\n", o->out, strerror(errno));
		goto out;
	}
	rc = 0;
	fprintf(stderr, "hil simulate: %s, %.3f s at %g Hz, seed %" PRIu64 ", form %c -> %s\n",
		c->robot, dur, c->rate_hz, c->seed, o->form, o->out);
out:
	if (data && fclose(data) && rc == 0)
		rc = HIL_EXIT_RUNTIME;
	if (track && fclose(track) && rc == 0)
		rc = HIL_EXIT_RUNTIME;
	if (can && fclose(can) && rc == 0)
		rc = HIL_EXIT_RUNTIME;
	if (plant)
		ops->destroy(plant);
	hil_cl_close(k);
	free(u), free(u_next), free(y);
	return rc;
}

int cmd_simulate(int argc, char **argv)
{
	sim_opts *o = calloc(1, sizeof *o);
	hil_config *c = calloc(1, sizeof *c);
	hil_cdiag d;
	int rc = HIL_EXIT_RUNTIME;
	if (!o || !c)
		goto out;
	rc = parse_opts(argc, argv, o);
	if (rc) {
		rc = rc < 0 ? 0 : rc;
		goto out;
	}
	memset(&d, 0, sizeof d);
	if (hil_config_load(o->config, c, &d)) {
		fprintf(stderr, "hil simulate: %s:%d:%d: error: %s\n", d.file, d.line, d.col, d.msg);
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	if (o->seed_set)
		c->seed = o->seed;
	rc = apply_sets(c, o);
	uint64_t with = 0, without = 1;
	if (rc == 0)
		rc = run_digest(o, c, 0, &with);
	if (rc == 0 && o->n_set) {
		/* a known answer that is no answer: the same record without the
		 * settings.  Refused when the terms cannot act in this config at
		 * all (each at its range's end farthest from neutral changes
		 * nothing either: the fish's wheel speed error under a voltage
		 * drive); said when only this value is past what the run reaches */
		int same = 0, any_acts = 0;
		for (int pass = 0; pass <= (int)o->n_set && rc == 0; pass++) {
			hil_config *c0 = calloc(1, sizeof *c0);
			if (!c0 || hil_config_load(o->config, c0, &d)) {
				free(c0);
				break;
			}
			if (o->seed_set)
				c0->seed = o->seed;
			if (pass > 0) {   /* set pass-1 alone, at its far end */
				sim_opts one = *o;
				const plant_ext_param *ep = ext_param(c0->ops, o->set_name[pass - 1]);
				one.n_set = 1;
				snprintf(one.set_name[0], sizeof one.set_name[0], "%s", o->set_name[pass - 1]);
				one.set_value[0] = !ep ? o->set_value[pass - 1]
					: fabs(ep->hi - ep->neutral) >= fabs(ep->lo - ep->neutral) ? ep->hi : ep->lo;
				if (apply_sets(c0, &one)) {
					hil_config_free(c0);
					free(c0);
					continue;
				}
			}
			g_dry = 1;
			int drc = run_digest(o, c0, 1, &without);
			g_dry = 0;
			hil_config_free(c0);
			free(c0);
			if (drc)
				break;
			if (pass == 0) {
				same = with == without;
				if (!same)
					break;
				without = 1;
				continue;
			}
			any_acts |= without != with;
			if (any_acts)
				break;
		}
		if (same) {
			fprintf(stderr, "hil simulate: --set");
			for (size_t i = 0; i < o->n_set; i++)
				fprintf(stderr, " %s=%g", o->set_name[i], o->set_value[i]);
			if (any_acts) {
				fprintf(stderr, ": warning: the record is the same, bit for bit, as without: the value is past "
						"anything this run reaches (the record is its answer: no effect)\n");
			} else {
				char tp[PATH_MAX];
				snprintf(tp, sizeof tp, "%s/truth.json", o->out);
				unlink(tp);   /* no known answer */
				fprintf(stderr, ": %s cannot act in %s as it is configured (%s): the record is the same, bit "
						"for bit, as without, even at the end of %s range; a known answer it is not "
						"(%s/truth.json removed)\n",
					o->n_set == 1 ? "this term" : "these terms", o->config,
					c->ops && !strcmp(c->ops->name, "fish") ? "e.g. a speed error of a wheel driven by voltage"
										 : "e.g. a width of a loss whose gain is 0",
					o->n_set == 1 ? "its" : "their", o->out);
				rc = HIL_EXIT_BADINPUT;
			}
		}
	}
	hil_config_free(c);
out:
	free(o);
	free(c);
	return rc;
}
