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
#include "ctrl.h"
#include "hil.h"
#include "hil_cmd.h"

#include <errno.h>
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
	"                       term's range (other than its neutral) is refused\n"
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
	"  --state-rate HZ      rows of data.csv per second (default: record.state_rate_hz)\n"
	"  --tracking-rate HZ   rows of tracking.csv per second (default 25)\n"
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

/* --------------------------------------------------- the bus between them */

typedef struct sim sim;

/* The controller's half: ctrl_msgs that frames are decoded into. */
#define SIM_MAX_CMSG 16

struct sim {
	hil_config *c;
	const hil_plant_ops *ops;
	void *plant;
	double dt_s;
	int64_t tick;
	double *u, *u_next, *y;
	double vals[256];
	uint8_t tx_alive[HIL_MAX_MSGS], sync_alive;
	FILE *can;                 /* form (a) */
	uint64_t frames;
	ctrl_msg *crx[SIM_MAX_CMSG];   /* controller: feedback it listens to */
	size_t n_crx;
	double t_now_s;            /* controller time */
};

static void put_frame(sim *s, can_msg *f)
{
	char line[256];
	f->t_ns = s->tick * (int64_t)llround(s->dt_s * 1e9);
	s->frames++;
	if (s->can && can_log_format(f, s->c->iface, line, sizeof line) > 0)
		fprintf(s->can, "%s\n", line);
}

/* A feedback frame reaches the controller: decode it where it listens. */
static void to_controller(sim *s, const can_msg *f)
{
	uint8_t act[CTRL_MAX_SIGS];
	for (size_t i = 0; i < s->n_crx; i++) {
		ctrl_msg *b = s->crx[i];
		if (b->m->id != f->id || b->m->n_sigs > CTRL_MAX_SIGS)
			continue;
		if (can_msg_decode(b->m, f, b->phys, act) >= 0) {
			b->n_rx++;
			b->rx_s = s->t_now_s;
		}
	}
}

/* A command frame reaches the bridge side: decode and bind to the inputs
 * applied from the next tick. */
static void to_plant(sim *s, const can_msg *f)
{
	uint8_t act[256];
	for (size_t i = 0; i < s->c->n_rx; i++) {
		const hil_rx_msg *r = &s->c->rx[i];
		if (r->msg->id != f->id || r->msg->n_sigs > 256)
			continue;
		if (can_msg_decode(r->msg, f, s->vals, act) < 0)
			return;
		for (size_t k = 0; k < r->n; k++)
			if (act[r->b[k].sig] && isfinite(s->vals[r->b[k].sig]))
				s->u_next[r->b[k].port] = s->vals[r->b[k].sig] * r->b[k].scale + r->b[k].offset;
	}
}

/* ctrl_node_send's part in this process: alive, tick, encode, the bus. */
static int ctrl_send(sim *s, ctrl_msg *b, uint32_t tick)
{
	can_msg f;
	unsigned mod = 16;
	if (b->alive_idx >= 0) {
		const can_sigdef *sd = &b->m->sigs[b->alive_idx];
		if (sd->max > 0)
			mod = (unsigned)sd->max + 1;
		b->phys[b->alive_idx] = b->alive % mod;
	}
	if (b->tick_idx >= 0)
		b->phys[b->tick_idx] = tick;
	memset(&f, 0, sizeof f);
	if (can_msg_encode(b->m, b->phys, CAN_RANGE_CLAMP, &f, NULL) < 0)
		return -ERANGE;
	put_frame(s, &f);
	to_plant(s, &f);
	b->alive = (b->alive + 1) % mod;
	b->last_tx_s = s->t_now_s;
	return 0;
}

/* The feedback frames due at the current tick, and PlantSync. */
static void plant_frames(sim *s)
{
	hil_config *c = s->c;
	for (size_t i = 0; i < c->n_tx; i++) {
		const hil_tx_msg *t = &c->tx[i];
		if (t->msg->n_sigs > 256 || s->tick % t->period_ticks != t->phase_ticks)
			continue;
		for (size_t k = 0; k < t->msg->n_sigs; k++)
			s->vals[k] = 0;
		for (size_t k = 0; k < t->n_const; k++)
			s->vals[t->const_sig[k]] = t->const_val[k];
		for (size_t k = 0; k < t->n; k++)
			s->vals[t->b[k].sig] = (s->y[t->b[k].port] - t->b[k].offset) / t->b[k].scale;
		if (t->alive_sig >= 0)
			s->vals[t->alive_sig] = s->tx_alive[i]++ & 15;
		can_msg f;
		memset(&f, 0, sizeof f);
		if (can_msg_encode(t->msg, s->vals, CAN_RANGE_CLAMP, &f, NULL) < 0)
			continue;
		put_frame(s, &f);
		to_controller(s, &f);
	}
}

static void sync_frame(sim *s)
{
	hil_config *c = s->c;
	const can_msgdef *m = c->sync_msg;
	if (!m || m->n_sigs > 256)
		return;
	for (size_t k = 0; k < m->n_sigs; k++)
		s->vals[k] = 0;
	s->vals[c->sync_tick_sig] = (double)(s->tick & 0xffffffff);
	if (c->sync_period_sig >= 0)
		s->vals[c->sync_period_sig] = 1e6 / c->rate_hz * c->sync_period_ticks;
	if (c->sync_alive_sig >= 0)
		s->vals[c->sync_alive_sig] = s->sync_alive++ & 15;
	can_msg f;
	memset(&f, 0, sizeof f);
	if (can_msg_encode(m, s->vals, CAN_RANGE_CLAMP, &f, NULL) >= 0)
		put_frame(s, &f);
}

/* ------------------------------------------------------- the controllers */

/* The schedule keys of manta-ctrl and fish-ctrl, in their order (a
 * schedule line's values are indexed by it). */
enum { MK_F, MK_BETA_L, MK_BETA_R, MK_PSI_M, MK_PSI_B, MK_DEPTH, MK_TAIL, MK_N };
static const ctrl_key manta_keys[MK_N] = {
	[MK_F] = {"f", "Hz", 0, 5, NULL, 0, 0, "flapping frequency"},
	[MK_BETA_L] = {"beta_l", "deg", -180, 180, NULL, 0, 0, "left fin beta"},
	[MK_BETA_R] = {"beta_r", "deg", -180, 180, NULL, 0, 0, "right fin beta"},
	[MK_PSI_M] = {"psi_m", "deg", 0, 90, NULL, 0, 0, "horizontal DOF amplitude"},
	[MK_PSI_B] = {"psi_b", "deg", -360, 360, NULL, 0, 0, "horizontal DOF bias phase"},
	[MK_DEPTH] = {"depth", "m", 0, 16, NULL, 1, NAN, "depth hold"},
	[MK_TAIL] = {"tail", "deg", -90, 90, NULL, 0, 0, "tail servo angle"},
};
enum { MG_KP, MG_KI, MG_KD, MG_KFF, MG_VMAX, MG_DKP, MG_DKI, MG_DKD, MG_B0, MG_PSI_RAMP, MG_N };
static const ctrl_key manta_gkeys[MG_N] = {
	[MG_KP] = {"kp", "V/rad", 0, 1e4, NULL, 0, 0, ""},
	[MG_KI] = {"ki", "V/(rad s)", 0, 1e5, NULL, 0, 0, ""},
	[MG_KD] = {"kd", "V s/rad", 0, 1e3, NULL, 0, 0, ""},
	[MG_KFF] = {"kff", "V s/rad", 0, 100, NULL, 0, 0, ""},
	[MG_VMAX] = {"vmax", "V", 0, 1e3, NULL, 0, 0, ""},
	[MG_DKP] = {"depth_kp", "deg/m", 0, 1e5, NULL, 0, 0, ""},
	[MG_DKI] = {"depth_ki", "deg/(m s)", 0, 1e5, NULL, 0, 0, ""},
	[MG_DKD] = {"depth_kd", "deg s/m", 0, 1e5, NULL, 0, 0, ""},
	[MG_B0] = {"b0", "deg", 0, 180, NULL, 0, 0, ""},
	[MG_PSI_RAMP] = {"psi_ramp", "s", 0, 100, NULL, 0, 0, ""},
};
enum { FK_MODE, FK_OMEGA, FK_AMP, FK_NU, FK_T_ON, FK_T_OFF, FK_N };
static const char *const fish_modes[] = {"spin", "sine", "burst", "rest", NULL};
static const ctrl_key fish_keys[FK_N] = {
	[FK_MODE] = {"mode", "", 0, 3, fish_modes, 0, FLAW_REST, ""},
	[FK_OMEGA] = {"omega", "deg/s", -1800, 1800, NULL, 0, 825, ""},
	[FK_AMP] = {"amp", "deg/s", 0, 1800, NULL, 0, 825, ""},
	[FK_NU] = {"nu", "rad/s", 0, 200, NULL, 0, 6.283185307179586, ""},
	[FK_T_ON] = {"t_on", "s", 0, 1e5, NULL, 0, 3.5, ""},
	[FK_T_OFF] = {"t_off", "s", 0, 1e5, NULL, 0, 1.5, ""},
};
enum { FG_KP, FG_KI, FG_KFF, FG_VMAX, FG_N };
static const ctrl_key fish_gkeys[FG_N] = {
	[FG_KP] = {"kp", "V/(rad/s)", 0, 1e4, NULL, 0, 0, ""},
	[FG_KI] = {"ki", "V/rad", 0, 1e5, NULL, 0, 0, ""},
	[FG_KFF] = {"kff", "V s/rad", 0, 100, NULL, 0, 0, ""},
	[FG_VMAX] = {"vmax", "V", 0, 1e3, NULL, 0, 0, ""},
};

static const char *const motor_name[MLAW_N_MOTORS] = {"L1", "L2", "R1", "R2"};
static const char *const servo_name[MLAW_N_SERVOS] = {"P1", "P2", "B1", "B2", "T"};

typedef struct ctl {
	int fish;
	ctrl_sched sched;
	size_t hint;
	int have_prev;
	double t_prev_s, elapsed_s;
	ctrl_msg hb;
	double hb_run;
	double v_voltage, v_coast, v_position;
	/* manta */
	ctrl_msg enc[MLAW_N_MOTORS], cmd[MLAW_N_MOTORS], servo[MLAW_N_SERVOS], depth;
	ctrl_unwrap unwrap[MLAW_N_MOTORS];
	mlaw law;
	mlaw_fb fb;
	mlaw_sp sp;
	mlaw_out out;
	/* fish */
	ctrl_unwrap wunwrap;
	flaw_gains fg;
	ctrl_pid pid;
	double cpr;
} ctl;

static double gain(const ctl *k, size_t i, double def)
{
	return (k->sched.gains_set >> i) & 1 ? k->sched.gains[i] : def;
}

static int bind_manta(ctl *k, sim *s, char *err, size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	static const char *const servo_f[] = {"AngleCmd", "Mode"};
	static const char *const depth_f[] = {"Depth"};
	const can_dbc *dbc = s->c->dbc;
	char pre[8], name[32];
	int rc = 0;
	for (int j = 0; rc == 0 && j < MLAW_N_MOTORS; j++) {
		snprintf(pre, sizeof pre, "%s_", motor_name[j]);
		snprintf(name, sizeof name, "MotorCmd_%s", motor_name[j]);
		rc = ctrl_msg_bind(&k->cmd[j], dbc, name, pre, cmd_f, 2, err, errn);
		snprintf(name, sizeof name, "Encoder_%s", motor_name[j]);
		if (rc == 0)
			rc = ctrl_msg_bind(&k->enc[j], dbc, name, pre, enc_f, 2, err, errn);
		s->crx[s->n_crx++] = &k->enc[j];
	}
	for (int j = 0; rc == 0 && j < MLAW_N_SERVOS; j++) {
		snprintf(pre, sizeof pre, "%s_", servo_name[j]);
		snprintf(name, sizeof name, "ServoCmd_%s", servo_name[j]);
		rc = ctrl_msg_bind(&k->servo[j], dbc, name, pre, servo_f, 2, err, errn);
	}
	if (rc == 0)
		rc = ctrl_msg_bind(&k->depth, dbc, "Depth", "Depth_", depth_f, 1, err, errn);
	s->crx[s->n_crx++] = &k->depth;
	if (rc == 0)
		rc = ctrl_msg_enum(&k->cmd[0], 1, "VOLTAGE", &k->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&k->cmd[0], 1, "COAST", &k->v_coast, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&k->servo[0], 1, "POSITION", &k->v_position, err, errn);
	if (rc)
		return rc;
	mlaw_gains g;
	mlaw_gains_default(&g);
	g.kp_v_per_rad = gain(k, MG_KP, g.kp_v_per_rad);
	g.ki_v_per_rads = gain(k, MG_KI, g.ki_v_per_rads);
	g.kd_vs_per_rad = gain(k, MG_KD, g.kd_vs_per_rad);
	g.kff_vs_per_rad = gain(k, MG_KFF, g.kff_vs_per_rad);
	double lo, hi;
	ctrl_msg_range(&k->cmd[0], 0, &lo, &hi);
	g.v_max_v = fmin(gain(k, MG_VMAX, g.v_max_v), fmin(hi, -lo));
	g.depth_kp_deg_per_m = gain(k, MG_DKP, g.depth_kp_deg_per_m);
	g.depth_ki_deg_per_ms = gain(k, MG_DKI, g.depth_ki_deg_per_ms);
	g.depth_kd_degs_per_m = gain(k, MG_DKD, g.depth_kd_degs_per_m);
	g.b0_deg = gain(k, MG_B0, g.b0_deg);
	g.psi_ramp_s = gain(k, MG_PSI_RAMP, g.psi_ramp_s);
	mlaw_init(&k->law, &g);
	k->fb.cpr = k->cpr = 4680; /* configs/manta.dbc: 13-line Hall x4, 90:1 gearbox */
	k->out.servo_rad[MLAW_B1] = k->out.servo_rad[MLAW_B2] = g.b0_deg * CTRL_DEG;
	return 0;
}

static int bind_fish(ctl *k, sim *s, char *err, size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	const can_dbc *dbc = s->c->dbc;
	int rc = ctrl_msg_bind(&k->cmd[0], dbc, "MotorCmd_Wheel", "Wheel_", cmd_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_msg_bind(&k->enc[0], dbc, "Encoder_Wheel", "Wheel_", enc_f, 2, err, errn);
	s->crx[s->n_crx++] = &k->enc[0];
	if (rc == 0)
		rc = ctrl_msg_enum(&k->cmd[0], 1, "VOLTAGE", &k->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&k->cmd[0], 1, "COAST", &k->v_coast, err, errn);
	if (rc)
		return rc;
	flaw_gains d;
	flaw_gains_default(&d);
	double lo, hi;
	ctrl_msg_range(&k->cmd[0], 0, &lo, &hi);
	k->fg = (flaw_gains){gain(k, FG_KP, d.kp_v_per_radps), gain(k, FG_KI, d.ki_v_per_rad),
			     gain(k, FG_KFF, d.kff_vs_per_rad),
			     fmin(gain(k, FG_VMAX, d.v_max_v), fmin(hi, -lo))};
	ctrl_pid_init(&k->pid, k->fg.kp_v_per_radps, k->fg.ki_v_per_rad, 0, -k->fg.v_max_v,
		      k->fg.v_max_v);
	k->cpr = 4096;
	return 0;
}

static void manta_step(ctl *k, sim *s, const ctrl_cycle *cy)
{
	double v[MK_N];
	for (int i = 0; i < MK_N; i++)
		v[i] = cy->sp ? cy->sp->v[i] : manta_keys[i].def;
	k->sp = (mlaw_sp){.f_hz = v[MK_F],
			  .beta_rad = {v[MK_BETA_L] * CTRL_DEG, v[MK_BETA_R] * CTRL_DEG},
			  .psi_m_rad = v[MK_PSI_M] * CTRL_DEG, .psi_b_rad = v[MK_PSI_B] * CTRL_DEG,
			  .depth_m = v[MK_DEPTH], .tail_rad = v[MK_TAIL] * CTRL_DEG};
	k->fb.have_enc = 1;
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		if (!k->enc[j].n_rx) {
			k->fb.have_enc = 0;
			continue;
		}
		k->fb.counts[j] = ctrl_unwrap_step(&k->unwrap[j], (int32_t)ctrl_msg_get(&k->enc[j], 0));
	}
	k->fb.have_depth = k->depth.n_rx > 0;
	k->fb.depth_m = k->fb.have_depth ? ctrl_msg_get(&k->depth, 0) : NAN;
	mlaw_step(&k->law, &k->sp, &k->fb, cy->dt_s, &k->out);
	for (int j = 0; j < MLAW_N_SERVOS; j++) {
		if (!ctrl_msg_due(&k->servo[j], s->t_now_s, 5e-3))
			continue;
		ctrl_msg_set(&k->servo[j], 0, k->out.servo_rad[j] / CTRL_DEG);
		ctrl_msg_set(&k->servo[j], 1, k->v_position);
		ctrl_send(s, &k->servo[j], cy->tick);
	}
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		int on = k->out.motors_on;
		ctrl_msg_set(&k->cmd[j], 0, on ? k->out.v[j] : 0.0);
		ctrl_msg_set(&k->cmd[j], 1, on ? k->v_voltage : k->v_coast);
		ctrl_send(s, &k->cmd[j], cy->tick);
	}
}

static void fish_step(ctl *k, sim *s, const ctrl_cycle *cy)
{
	double v[FK_N];
	for (int i = 0; i < FK_N; i++)
		v[i] = cy->sp ? cy->sp->v[i] : fish_keys[i].def;
	flaw_sp sp = {.mode = (flaw_mode)(int)v[FK_MODE], .omega_radps = v[FK_OMEGA] * CTRL_DEG,
		      .amp_radps = v[FK_AMP] * CTRL_DEG, .nu_radps = v[FK_NU],
		      .t_on_s = v[FK_T_ON], .t_off_s = v[FK_T_OFF], .t0_s = cy->sp_t0_s};
	double w_ref = flaw_ref(&sp, cy->t_s), w_meas = 0, u = 0;
	int on = k->enc[0].n_rx > 0;
	if (on) {
		ctrl_unwrap_step(&k->wunwrap, (int32_t)ctrl_msg_get(&k->enc[0], 0));
		w_meas = ctrl_msg_get(&k->enc[0], 1);
		u = ctrl_pid_step(&k->pid, w_ref - w_meas, 0, k->fg.kff_vs_per_rad * w_ref, cy->dt_s);
	} else {
		ctrl_pid_reset(&k->pid);
	}
	ctrl_msg_set(&k->cmd[0], 0, u);
	ctrl_msg_set(&k->cmd[0], 1, on ? k->v_voltage : k->v_coast);
	ctrl_send(s, &k->cmd[0], cy->tick);
}

/* One controller cycle on PlantSync(tick), as ctrl_node's lockstep. */
static void ctl_cycle(ctl *k, sim *s)
{
	double t = (double)s->tick * s->dt_s;
	ctrl_cycle cy = {.t_s = t, .tick = (uint32_t)s->tick, .state = CTRL_ST_RUN};
	cy.dt_s = k->have_prev ? t - k->t_prev_s : 0;
	k->elapsed_s += cy.dt_s;
	k->have_prev = 1, k->t_prev_s = t;
	cy.sp = ctrl_sched_at(&k->sched, t, &k->hint);
	cy.sp_t0_s = cy.sp ? cy.sp->t_s : 0;
	s->t_now_s = t;
	if (k->hb.m && ctrl_msg_due(&k->hb, t, 5e-3)) {
		ctrl_msg_set(&k->hb, 0, k->hb_run);
		ctrl_msg_set(&k->hb, 1, 0);
		ctrl_msg_set(&k->hb, 2, fmin(4294967.295, k->elapsed_s));
		ctrl_send(s, &k->hb, cy.tick);
	}
	if (k->fish)
		fish_step(k, s, &cy);
	else
		manta_step(k, s, &cy);
}

static int ctl_setup(ctl *k, sim *s, const char *sched_path)
{
	static const char *const hb_f[] = {"State", "Faults", "Uptime"};
	char err[256];
	can_diag d;
	memset(&d, 0, sizeof d);
	k->fish = strcmp(s->c->plant, "fish") == 0;
	if (k->fish)
		ctrl_sched_init(&k->sched, fish_keys, FK_N, fish_gkeys, FG_N);
	else
		ctrl_sched_init(&k->sched, manta_keys, MK_N, manta_gkeys, MG_N);
	if (ctrl_sched_load(&k->sched, sched_path, &d)) {
		fprintf(stderr, "hil simulate: ");
		if (d.line == 0)
			fprintf(stderr, "%s: %s\n", d.file[0] ? d.file : sched_path, d.msg);
		else
			can_diag_print(&d, stderr);
		return HIL_EXIT_BADINPUT;
	}
	int rc = ctrl_msg_bind(&k->hb, s->c->dbc, "CtrlHeartbeat", "Ctrl_", hb_f, 3, err, sizeof err);
	if (rc == 0)
		rc = ctrl_msg_enum(&k->hb, 0, "RUN", &k->hb_run, err, sizeof err);
	if (rc)
		k->hb.m = NULL; /* a catalog without a heartbeat: none sent */
	k->hb.last_tx_s = -INFINITY;
	rc = k->fish ? bind_fish(k, s, err, sizeof err) : bind_manta(k, s, err, sizeof err);
	if (rc) {
		fprintf(stderr, "hil simulate: %s: %s\n", s->c->dbc_path, err);
		return HIL_EXIT_BADINPUT;
	}
	for (int j = 0; j < MLAW_N_SERVOS; j++)
		k->servo[j].last_tx_s = -INFINITY;
	k->cmd[0].last_tx_s = -INFINITY;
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

static void csv_row(FILE *f, const sim *s)
{
	fprintf(f, "%.9f", (double)s->tick * s->dt_s);
	for (size_t i = 0; i < s->ops->n_out; i++)
		fprintf(f, ",%.17g", s->y[i]);
	for (size_t i = 0; i < s->ops->n_in; i++)
		fprintf(f, ",%.17g", s->u_next[i]);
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

static void json_str(FILE *f, const char *s)
{
	fputc('"', f);
	for (; *s; s++) {
		if (*s == '"' || *s == '\\')
			fprintf(f, "\\%c", *s);
		else if ((unsigned char)*s < 0x20)
			fprintf(f, "\\u%04x", *s);
		else
			fputc(*s, f);
	}
	fputc('"', f);
}

static int write_truth(const char *dir, const sim_opts *o, const hil_config *c,
		       const char *sched, double dur, uint64_t frames)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/truth.json", dir);
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	fprintf(f, "{\n  \"config\": ");
	json_str(f, c->path);
	fprintf(f, ",\n  \"robot\": ");
	json_str(f, c->robot);
	fprintf(f, ",\n  \"plant\": ");
	json_str(f, c->plant);
	fprintf(f, ",\n  \"variant\": ");
	json_str(f, c->variant);
	fprintf(f, ",\n  \"seed\": %" PRIu64 ",\n  \"rate_hz\": %.17g,\n  \"duration_s\": %.17g,\n",
		c->seed, c->rate_hz, dur);
	fprintf(f, "  \"schedule\": ");
	json_str(f, sched);
	fprintf(f, ",\n  \"form\": \"%c\",\n  \"frames\": %" PRIu64 ",\n  \"params\": {", o->form, frames);
	for (size_t i = 0; i < c->n_params; i++) {
		fprintf(f, "%s\n    ", i ? "," : "");
		json_str(f, c->param_name[i]);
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

static void default_schedule(const hil_config *c, char *buf, size_t n)
{
	const char *slash = strrchr(c->path, '/');
	int dl = slash ? (int)(slash - c->path) : 1;
	const char *dir = slash ? c->path : ".";
	snprintf(buf, n, "%.*s/../controllers/schedules/%s", dl, dir,
		 strcmp(c->plant, "fish") == 0 ? "fish_swim.sched" : "manta_forward.sched");
}

static int run(const sim_opts *o, hil_config *c)
{
	sim s;
	ctl *k = calloc(1, sizeof *k);
	char sched[4096], err[256];
	const char *names[HIL_MAX_PARAMS];
	FILE *data = NULL, *track = NULL;
	int rc = HIL_EXIT_RUNTIME;
	memset(&s, 0, sizeof s);
	s.c = c, s.ops = c->ops, s.dt_s = 1.0 / c->rate_hz;
	s.u = calloc(c->ops->n_in + 1, sizeof *s.u);
	s.u_next = calloc(c->ops->n_in + 1, sizeof *s.u);
	s.y = calloc(c->ops->n_out + 1, sizeof *s.y);
	if (!k || !s.u || !s.u_next || !s.y)
		goto out;
	if (o->schedule)
		snprintf(sched, sizeof sched, "%s", o->schedule);
	else
		default_schedule(c, sched, sizeof sched);
	if ((rc = ctl_setup(k, &s, sched)))
		goto out;
	rc = HIL_EXIT_RUNTIME;
	for (size_t i = 0; i < c->n_params; i++)
		names[i] = c->param_name[i];
	if (c->ops->create(&s.plant, c->variant[0] ? c->variant : NULL, c->seed, c->n_params, names,
			   c->param_value, err, sizeof err)) {
		fprintf(stderr, "hil simulate: %s: %s\n", c->path, err);
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	if (mkdirs(o->out)) {
		fprintf(stderr, "hil simulate: %s: %s\n", o->out, strerror(errno));
		goto out;
	}
	if (o->form == 'b' && !(data = open_out(o->out, "data.csv")))
		goto out;
	if (o->form == 'a' && (!(s.can = open_out(o->out, "can.log")) ||
			       !(track = open_out(o->out, "tracking.csv"))))
		goto out;
	double dur = o->duration_s > 0 ? o->duration_s : c->duration_s;
	int64_t n_ticks = (int64_t)llround(dur * c->rate_hz);
	double srate = o->state_rate_hz > 0 ? o->state_rate_hz : c->state_rate_hz;
	int64_t every = llround(c->rate_hz / srate), tevery = llround(c->rate_hz / o->tracking_rate_hz);
	every = every < 1 ? 1 : every, tevery = tevery < 1 ? 1 : tevery;
	int sync_every = c->sync_period_ticks > 0 ? c->sync_period_ticks : 1;
	track_ports tp = find_track(c->ops);
	c->ops->inputs0(s.plant, s.u);
	memcpy(s.u_next, s.u, c->ops->n_in * sizeof *s.u);
	c->ops->outputs(s.plant, s.y);
	if (data)
		csv_header(data, c->ops);
	if (track)
		fprintf(track, "t [s],x [m],y [m],heading [rad]\n");
	int64_t next_progress = (int64_t)llround(10 * c->rate_hz);
	for (s.tick = 0;; s.tick++) {
		/* the tick's frames, then the controller on a sync, then the rows */
		plant_frames(&s);
		if (s.tick % sync_every == 0) {
			sync_frame(&s);
			ctl_cycle(k, &s);
		}
		if (data && s.tick % every == 0)
			csv_row(data, &s);
		if (track && s.tick % tevery == 0)
			fprintf(track, "%.9f,%.17g,%.17g,%.17g\n", (double)s.tick * s.dt_s,
				tp.x >= 0 ? s.y[tp.x] : NAN, tp.y >= 0 ? s.y[tp.y] : NAN,
				tp.h >= 0 ? s.y[tp.h] : NAN);
		if (s.tick >= n_ticks)
			break;
		memcpy(s.u, s.u_next, c->ops->n_in * sizeof *s.u);
		if (c->ops->step(s.plant, s.u, s.dt_s)) {
			fprintf(stderr, "hil simulate: the plant failed at t=%.3f s\n",
				(double)s.tick * s.dt_s);
			goto out;
		}
		c->ops->outputs(s.plant, s.y);
		if (s.tick + 1 >= next_progress) {
			fprintf(stderr, "hil simulate: %.0f of %.0f s\n", (double)(s.tick + 1) * s.dt_s, dur);
			next_progress += (int64_t)llround(10 * c->rate_hz);
		}
	}
	if (write_truth(o->out, o, c, sched, dur, s.frames)) {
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
	if (s.can && fclose(s.can) && rc == 0)
		rc = HIL_EXIT_RUNTIME;
	if (s.plant)
		c->ops->destroy(s.plant);
	if (k)
		ctrl_sched_free(&k->sched);
	free(k);
	free(s.u), free(s.u_next), free(s.y);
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
	if (rc == 0)
		rc = run(o, c);
	hil_config_free(c);
out:
	free(o);
	free(c);
	return rc;
}
