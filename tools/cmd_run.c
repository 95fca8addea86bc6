/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_run.c - `hil run CONFIG`: the bridge from the command line. */
#include "hil.h"
#include "hil_cmd.h"
#include "hil_dds.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char run_help[] =
	"usage: hil run CONFIG [--mode realtime|lockstep|replay] [--duration S]\n"
	"               [--iface IF] [--variant V] [--fidelity F] [--out DIR] [--replay DIR]\n"
	"               [--progress] [--check]\n"
	"               [--dds [--domain N] [--partition P] [--dds-rate HZ]\n"
	"                      [--dds-stamps sim|wall] [--dds-frames ned|rep103]]\n"
	"       hil run --ports PLANT | --params PLANT\n"
	"\n"
	"Runs the plant of the robot config CONFIG (e.g. configs/manta.yaml) against\n"
	"a CAN bus: command frames from the controller drive the plant's inputs,\n"
	"its outputs go back as feedback frames on their DBC cycle times, and a\n"
	"PlantSync frame carries the plant tick on its cycle.\n"
	"\n"
	"modes:\n"
	"  realtime  ticks on the wall clock (absolute clock_nanosleep; SCHED_FIFO,\n"
	"            mlockall and a CPU when permitted, a warning when not)\n"
	"  lockstep  after each PlantSync(N) the plant waits for the commands that\n"
	"            echo N in their Tick signal: same result at any speed\n"
	"  replay    inputs from a recording (--replay DIR): the frames it applied,\n"
	"            at the ticks it applied them; reproduces state.csv bit for bit\n"
	"\n"
	"options:\n"
	"  --duration S  simulated seconds (default: the config's)\n"
	"  --iface IF    CAN interface instead of the config's\n"
	"  --variant V   the robot of the family instead of the config's (fish: A..D)\n"
	"  --fidelity F  the fish's hydrodynamics instead of the config's: reduced, or\n"
	"                panel (the panel method's circulatory loads, plant/fish/MODEL.md)\n"
	"  --out DIR     the recording (default out/run): can.log (candump -L),\n"
	"                applied.csv, state.csv, events.csv, manifest.json\n"
	"  --progress    a live line on stderr\n"
	"  --check       load and check the config, print its bindings, and stop\n"
	"  --dds         publish the state over DDS: rt/ROBOT/{imu,pose,twist,\n"
	"                joint_states,state,loop_stats,can_stats,events,manifest}\n"
	"                (see hil/dds/README.md; watch with `hil monitor`)\n"
	"  --domain N    DDS domain id (default 0); --partition P  a DDS partition\n"
	"  --dds-rate HZ state, pose and twist rate (default 100).  The topics' rates:\n"
	"                state, pose, twist 100 Hz (--dds-rate), imu 200 Hz,\n"
	"                joint_states 100 Hz, loop_stats and can_stats 10 Hz; events\n"
	"                as they happen and the manifest once (both transient-local:\n"
	"                a late subscriber gets the last 256 events and the manifest)\n"
	"  --dds-stamps sim|wall  the stamps: simulated time (t = tick / rate from the\n"
	"                run's start), with the simulated time on rt/clock for ROS 2\n"
	"                nodes with use_sim_time; or the host's clock and no rt/clock.\n"
	"                Default: sim in lockstep and replay, wall in realtime\n"
	"  --dds-frames ned|rep103  the ROS topics (imu, pose, twist) in the plant's\n"
	"                NED world and FRD body (default: frames world_ned,\n"
	"                ROBOT/base_link_frd) or REP 103's ENU and FLU (world,\n"
	"                ROBOT/base_link); the accelerometer reads the specific force\n"
	"                (level at rest: z = -9.81 m/s^2 in FRD, +9.81 in FLU);\n"
	"                joint_states' effort is the joint torque in N m\n"
	"  --ports PLANT list a plant's input and output ports with units\n"
	"  --params PLANT list a plant's extension terms and their parameters\n";

/* the rest of --help (C17's 4095 characters a literal) */
static const char run_help_more[] =
	"\n"
	"Rejected frames are counted by reason (unknown id, wrong length, out of\n"
	"range, NaN, not a command, error frame); a command frame missing past its\n"
	"window or with a frozen alive counter is stale and meets the configured\n"
	"response (hold, zero, coast), with an event in events.csv.  A plant step\n"
	"that fails (the model left its valid range, e.g. a diverging panel\n"
	"fidelity) leaves the plant at its last valid state; the loop goes on, the\n"
	"failed ticks are counted (manifest.json plant_errors), the first is a\n"
	"plant_error event, and the exit status is 1.  A frame the socket refuses\n"
	"(link down) is counted (tx_errors) and left out of can.log; frames queued\n"
	"on a full bus that never got out are counted (tx_unsent, socket.tx_dropped).\n"
	"A recording that could not be written whole (disk full) is named on stderr\n"
	"and in manifest.json, exit status 1.  A replayed recording that does not\n"
	"read as one (a malformed line, ticks going backwards) stops the replay\n"
	"with the file and line, exit status 2; --out must not be the directory\n"
	"being replayed.\n"
	"\n"
	"A realtime run whose ticks missed their deadline more often than\n"
	"loop.miss_budget (default 0.05, a share of the ticks) is not a valid\n"
	"real-time run: the plant fell behind the clock the board runs on.  The\n"
	"summary says so first, in a box, stderr warns, and manifest.json has\n"
	"realtime_valid: false with why; the exit status stays 0 (the recording is\n"
	"whole), and a fault scenario's verdict counts it as not valid.  On a bench,\n"
	"give the loop a CPU of its own (loop.cpu) and the board a priority below\n"
	"the loop's SCHED_FIFO 80; tools/demo runs the board at 70 and candump and\n"
	"the monitor at nice 19.\n";

typedef struct dds_args {
	int on, domain;
	const char *partition;
	double rate_hz;
	int stamps;    /* -1: by the mode (simulated time unless realtime), 0 wall, 1 simulated */
	int rep103;
} dds_args;

static int dds_open(const dds_args *a, const hil_config *c, hil_run_opts *o, hil_dds **d)
{
	char man[1024];
	hil_mode mode = o->mode_set ? o->mode : c->mode;
	static double eff[HIL_DDS_MAX_PORTS];
	hil_dds_efforts(c, eff);
	hil_dds_opts dopt = {.robot = c->robot, .domain = a->domain, .partition = a->partition,
			     .out = c->ops->out, .n_out = c->ops->n_out, .state_hz = a->rate_hz,
			     .sim_time = a->stamps < 0 ? mode != HIL_REALTIME : a->stamps,
			     .rate_hz = c->rate_hz, .rep103 = a->rep103, .effort_per_unit = eff};
	if (hil_dds_start(d, &dopt) < 0)
		return -1;
	snprintf(man, sizeof man,
		 "{\"robot\":\"%s\",\"plant\":\"%s\",\"variant\":\"%s\",\"config\":\"%s\",\"mode\":\"%s\","
		 "\"rate_hz\":%g,\"seed\":%llu}",
		 c->robot, c->plant, c->variant, c->path, hil_mode_name(o->mode_set ? o->mode : c->mode), c->rate_hz,
		 (unsigned long long)c->seed);
	hil_dds_publish_manifest(*d, man);
	o->sink = hil_dds_sink(*d);
	return 0;
}

static void dds_close(hil_dds *d, int quiet)
{
	hil_dds_report r;
	if (!d)
		return;
	hil_dds_stop(d, &r);
	if (!quiet)
		fprintf(stderr, "dds: %llu snapshots, %llu dropped in the ring, %llu state samples written, "
			"%llu write errors\n", (unsigned long long)r.pushed, (unsigned long long)r.dropped,
			(unsigned long long)r.published[HIL_DDS_STATE], (unsigned long long)r.write_errors);
}

static int list_ports(const char *name)
{
	const hil_plant_ops *ops = hil_plant_find(name);
	if (!ops) {
		fprintf(stderr, "hil run: no plant '%s' (manta, fish)\n", name);
		return HIL_EXIT_BADINPUT;
	}
	printf("plant %s\ninputs:\n", ops->name);
	for (size_t i = 0; i < ops->n_in; i++)
		printf("  %-18s [%s]\n", ops->in[i].name, ops->in[i].unit);
	printf("outputs:\n");
	for (size_t i = 0; i < ops->n_out; i++)
		printf("  %-18s [%s]\n", ops->out[i].name, ops->out[i].unit);
	printf("the bridge's own figures (counts since the start), for feedback frames too:\n");
	for (size_t i = 0; i < HIL_BP_N; i++)
		printf("  %s\n", hil_bridge_ports[i].name);
	return HIL_EXIT_OK;
}

static int list_params(const char *name)
{
	const hil_plant_ops *ops = hil_plant_find(name);
	if (!ops) {
		fprintf(stderr, "hil run: no plant '%s' (manta, fish)\n", name);
		return HIL_EXIT_BADINPUT;
	}
	size_t n;
	const plant_ext_desc *e = ops->extensions(&n);
	printf("plant %s: extension terms (plant.params TERM.PARAM: VALUE; neutral turns a term off)\n",
	       ops->name);
	for (size_t i = 0; i < n; i++) {
		printf("  %s: %s\n", e[i].name, e[i].doc);
		for (size_t k = 0; k < e[i].n_params; k++) {
			const plant_ext_param *q = &e[i].params[k];
			const char *how = q->smooth == PLANT_EXT_SMOOTH  ? ""
					  : q->smooth == PLANT_EXT_DELAY ? " (a delay: a grid, then quarter ticks)"
									 : " (non-smooth)";
			printf("    %s.%-14s [%s] neutral %g, range %g..%g%s\n", e[i].name, q->name, q->unit,
			       q->neutral, q->lo, q->hi, how);
		}
	}
	return HIL_EXIT_OK;
}

static void print_bindings(const hil_config *c)
{
	printf("config %s: robot %s, plant %s%s%s, bus %s, catalog %s\n", c->path, c->robot, c->plant,
	       c->variant[0] ? " " : "", c->variant, c->iface, c->dbc_path);
	printf("loop: %s at %g Hz, seed %llu, %g s; sync %s every %d ticks\n", hil_mode_name(c->mode),
	       c->rate_hz, (unsigned long long)c->seed, c->duration_s, c->sync_msg->name,
	       c->sync_period_ticks);
	for (size_t i = 0; i < c->n_rx; i++)
		for (size_t k = 0; k < c->rx[i].n; k++) {
			const hil_bind *b = &c->rx[i].b[k];
			printf("  command  %s.%s -> %s (x%g)\n", c->rx[i].msg->name,
			       c->rx[i].msg->sigs[b->sig].name, c->ops->in[b->port].name, b->scale);
		}
	for (size_t i = 0; i < c->n_tx; i++)
		for (size_t k = 0; k < c->tx[i].n; k++) {
			const hil_bind *b = &c->tx[i].b[k];
			printf("  feedback %s.%s <- %s every %d ticks, phase %d\n", c->tx[i].msg->name,
			       c->tx[i].msg->sigs[b->sig].name, hil_out_port_name(c->ops, b->port),
			       c->tx[i].period_ticks, c->tx[i].phase_ticks);
		}
}

static void summary(const hil_config *c, const hil_stats *st, const char *out)
{
	printf("hil run: %llu ticks (%.2f s simulated) in %s mode\n", (unsigned long long)st->ticks,
	       (double)st->ticks / c->rate_hz, hil_mode_name(c->mode));
	char why[400];
	if (!hil_realtime_valid(c, st, why, sizeof why)) {
		printf("  ********************************************************************\n"
		       "  NOT A VALID REAL-TIME RUN: %s.\n"
		       "  Give the loop a CPU of its own (loop.cpu, docs: the README's bench\n"
		       "  section) or run in lockstep; manifest.json says realtime_valid: false.\n"
		       "  ********************************************************************\n", why);
		fprintf(stderr, "hil run: warning: not a valid real-time run: %s\n", why);
	}
	printf("  frames: rx %llu (applied %llu), tx %llu\n", (unsigned long long)st->rx_frames,
	       (unsigned long long)st->rx_applied, (unsigned long long)st->tx_frames);
	if (st->rx_after_end)
		printf("  %llu frames came after the last tick: recorded (after_end), not applied\n",
		       (unsigned long long)st->rx_after_end);
	if (st->rx_overflow)
		printf("  DROPPED %llu received frames: the loop stalled and its pending list (%d) filled\n",
		       (unsigned long long)st->rx_overflow, HIL_PEND_MAX);
	if (st->tx_clamped || st->tx_encode_errors)
		printf("  feedback: %llu signals sent at their range's limit (events.csv: clamped), "
		       "%llu frames not sent (a NaN output)\n", (unsigned long long)st->tx_clamped,
		       (unsigned long long)st->tx_encode_errors);
	if (st->tx_errors)
		printf("  NOT SENT: %llu frames the socket refused (%s); can.log holds only what was sent\n",
		       (unsigned long long)st->tx_errors, strerror(st->tx_error_code));
	if (st->tx_unsent || st->sock.tx_dropped)
		printf("  NOT SENT: %llu frames left in the full send queue at the end, %llu dropped from "
		       "it while full (can.log lists them as sent)\n", (unsigned long long)st->tx_unsent,
		       (unsigned long long)st->sock.tx_dropped);
	const can_sock_stats *ss = &st->sock;
	if (ss->rx_dropped || ss->tx_enobufs || ss->tx_dropped || ss->link_down || ss->rx_errors)
		printf("  socket: %llu received frames dropped by the kernel, %llu error frames, %llu sends "
		       "met a full queue (%llu queued, %llu dropped), link down %llu times\n",
		       (unsigned long long)ss->rx_dropped, (unsigned long long)ss->rx_errors,
		       (unsigned long long)ss->tx_enobufs, (unsigned long long)ss->tx_queued,
		       (unsigned long long)ss->tx_dropped, (unsigned long long)ss->link_down);
	if (st->plant_errors)
		printf("  PLANT STEP FAILED on %llu ticks, the first at tick %lld (%s): the plant held\n"
		       "  its last valid state from there; the run's state after it is not the model's\n",
		       (unsigned long long)st->plant_errors, (long long)st->plant_error_tick,
		       strerror(st->plant_error_code));
	printf("  rejects:");
	for (int r = 0; r < HIL_REJ_N; r++)
		printf(" %s %llu", hil_reject_name((hil_reject)r), (unsigned long long)st->rejects[r]);
	printf("\n  stale events %llu, lockstep time-outs %llu, overruns %llu (%llu ticks of wall time "
	       "skipped)\n", (unsigned long long)st->stale_events, (unsigned long long)st->lockstep_timeouts,
	       (unsigned long long)st->overruns, (unsigned long long)st->skipped_ticks);
	if (st->wake.n)
		printf("  wake-up latency p50 %.1f us, p99 %.1f us, max %.1f us\n",
		       hil_histo_pct(&st->wake, 0.5) / 1e3, hil_histo_pct(&st->wake, 0.99) / 1e3,
		       st->wake.max_ns / 1e3);
	printf("  compute per tick p50 %.1f us, p99 %.1f us; ", hil_histo_pct(&st->compute, 0.5) / 1e3,
	       hil_histo_pct(&st->compute, 0.99) / 1e3);
	if (st->response.n)
		printf("controller response p50 %.1f us\n", hil_histo_pct(&st->response, 0.5) / 1e3);
	else
		printf("no controller answered a sync\n");
	printf("  recording: %s/{can.log,applied.csv,state.csv,events.csv,manifest.json}\n", out);
}

static int parse_mode(const char *s, hil_mode *m)
{
	if (!strcmp(s, "realtime"))
		*m = HIL_REALTIME;
	else if (!strcmp(s, "lockstep"))
		*m = HIL_LOCKSTEP;
	else if (!strcmp(s, "replay"))
		*m = HIL_REPLAY;
	else
		return -EINVAL;
	return 0;
}

int cmd_run(int argc, char **argv)
{
	hil_run_opts o = {.out_dir = "out/run"};
	const char *cfg = NULL, *variant = NULL, *fidelity = NULL;
	int check = 0;
	dds_args dds = {.domain = -1, .stamps = -1};
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			fputs(run_help, stdout);
			fputs(run_help_more, stdout);
			return HIL_EXIT_OK;
		} else if (!strcmp(a, "--ports") && v) {
			return list_ports(v);
		} else if (!strcmp(a, "--params") && v) {
			return list_params(v);
		} else if (!strcmp(a, "--mode") && v) {
			if (parse_mode(v, &o.mode)) {
				fprintf(stderr, "%s: --mode: realtime, lockstep or replay, not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			o.mode_set = 1;
			i++;
		} else if (!strcmp(a, "--duration") && v) {
			if (hil_cmd_num(v, 1e-3, 1e6, &o.duration_s)) {
				fprintf(stderr, "%s: --duration: seconds in [0.001, 1e6], not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			i++;
		} else if (!strcmp(a, "--iface") && v) {
			o.iface = v;
			i++;
		} else if (!strcmp(a, "--variant") && v) {
			variant = v;
			i++;
		} else if (!strcmp(a, "--fidelity") && v) {
			if (strcmp(v, "reduced") && strcmp(v, "panel")) {
				fprintf(stderr, "%s: --fidelity: reduced or panel, not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			fidelity = v;
			i++;
		} else if (!strcmp(a, "--out") && v) {
			o.out_dir = v;
			i++;
		} else if (!strcmp(a, "--replay") && v) {
			o.replay_dir = v;
			o.mode = HIL_REPLAY;
			o.mode_set = 1;
			i++;
		} else if (!strcmp(a, "--progress")) {
			o.progress = 1;
		} else if (!strcmp(a, "--check")) {
			check = 1;
		} else if (!strcmp(a, "--dds")) {
			dds.on = 1;
		} else if (!strcmp(a, "--domain") && v) {
			double dv;
			if (hil_cmd_num(v, 0, 232, &dv) || dv != (int)dv) {
				fprintf(stderr, "%s: --domain: a DDS domain id, 0-232, not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			dds.domain = (int)dv;
			i++;
		} else if (!strcmp(a, "--partition") && v) {
			dds.partition = v;
			i++;
		} else if (!strcmp(a, "--dds-stamps") && v) {
			if (strcmp(v, "sim") && strcmp(v, "wall")) {
				fprintf(stderr, "%s: --dds-stamps: sim or wall, not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			dds.stamps = !strcmp(v, "sim");
			i++;
		} else if (!strcmp(a, "--dds-frames") && v) {
			if (strcmp(v, "ned") && strcmp(v, "rep103")) {
				fprintf(stderr, "%s: --dds-frames: ned or rep103, not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			dds.rep103 = !strcmp(v, "rep103");
			i++;
		} else if (!strcmp(a, "--dds-rate") && v) {
			if (hil_cmd_num(v, 0.1, 20000, &dds.rate_hz)) {
				fprintf(stderr, "%s: --dds-rate: Hz in [0.1, 20000], not '%s'\n", argv[0], v);
				return HIL_EXIT_BADINPUT;
			}
			i++;
		} else if (a[0] != '-' && !cfg) {
			cfg = a;
		} else {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], a, run_help);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!cfg) {
		fprintf(stderr, "%s: which robot config?\n\n%s", argv[0], run_help);
		return HIL_EXIT_BADINPUT;
	}
	static hil_config c;
	hil_cdiag d;
	if (hil_config_load(cfg, &c, &d)) {
		if (d.line > 0)
			fprintf(stderr, "%s:%d:%d: error: %s\n", d.file, d.line, d.col, d.msg);
		else
			fprintf(stderr, "%s: error: %s\n", d.file, d.msg);
		return HIL_EXIT_BADINPUT;
	}
	if (variant || fidelity) {
		/* the config's variant carries its fidelity as "B/panel" */
		char robot[sizeof c.variant], *sl;
		snprintf(robot, sizeof robot, "%s", variant ? variant : c.variant);
		if ((sl = strchr(robot, '/')))
			*sl = 0;
		int panel = fidelity ? !strcmp(fidelity, "panel") : strstr(c.variant, "/panel") != NULL;
		if (panel && strcmp(c.plant, "fish")) {
			fprintf(stderr, "%s: --fidelity panel: the %s has one fidelity\n", argv[0], c.plant);
			hil_config_free(&c);
			return HIL_EXIT_BADINPUT;
		}
		if (strlen(robot) > 7) {
			fprintf(stderr, "%s: --variant '%s': too long\n", argv[0], robot);
			hil_config_free(&c);
			return HIL_EXIT_BADINPUT;
		}
		snprintf(c.variant, sizeof c.variant, "%s%s", robot[0] ? robot : panel ? "D" : "",
			 panel ? "/panel" : "");
	}
	if (check) {
		print_bindings(&c);
		hil_config_free(&c);
		return HIL_EXIT_OK;
	}
	char parent[512];
	snprintf(parent, sizeof parent, "%s", o.out_dir);
	for (char *p = parent + 1; *p; p++)
		if (*p == '/') {
			*p = 0;
			mkdir(parent, 0777);
			*p = '/';
		}
	static hil_stats st;
	hil_dds *dd = NULL;
	if (dds.on && dds_open(&dds, &c, &o, &dd) < 0) {
		hil_config_free(&c);
		return HIL_EXIT_RUNTIME;
	}
	int rc = hil_run(&c, &o, &st);
	dds_close(dd, o.quiet);
	if (!rc || rc == -EIO || rc == -EBADMSG) /* the run ran: what it did, then why it failed */
		summary(&c, &st, o.out_dir);
	hil_config_free(&c);
	if (rc == -EBADMSG) /* a replayed recording that is not one */
		return HIL_EXIT_BADINPUT;
	return rc || st.plant_errors ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
