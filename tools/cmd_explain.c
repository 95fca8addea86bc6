/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_explain.c - `hil explain`: what the simulation gets wrong on measured
 * data, the cause among the plant's extension terms, fitted, with the
 * held-out gain; a terminal summary, --json, a Markdown report with SVG
 * plots and an extended robot config the bridge runs as is.  The face: it
 * parses the options, reads the config and the record (a bench log's
 * stamps put on the ticks), closes the loop with the robot's reference
 * controller, runs the engine (hil/explain/explain.h), calls the writers
 * (hil/explain/explain_report.h) and draws the report's plots (svg.h).
 */
#include "closed_loop.h"
#include "explain.h"
#include "explain_report.h"
#include "hil.h"
#include "hil_cmd.h"
#include "hil_replay.h"
#include "svg.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char usage[] =
	"usage: hil explain --config CONFIG --data PATH [--tracking FILE] [--json]\n"
	"                   [--report DIR] [--out-config FILE] [--duration S]\n"
	"                   [--screen S]\n"
	"                   [--rate HZ] [--blocks N] [--alpha A] [--limit X]\n"
	"                   [--threads N] [--shuffle SEED] [--no-initial-state]\n"
	"                   [--schedule FILE] [--open-loop] [--restart S] [--no-pairs]\n"
	"                   [--max-terms N]\n"
	"                   [--quiet]\n";

static const char help_text[] =
	"\n"
	"Shows where the robot config's plant disagrees with measured data, which of\n"
	"the plant's extension terms (`hil run --params PLANT`) explains it, fits it\n"
	"and measures the gain on data the fit never saw.\n"
	"\n"
	"The recorded commands drive the plant open loop, tick by tick at the config's\n"
	"rate, from the record's first command and its measured initial state (where\n"
	"commands are missing, the robot's reference controller closes the loop:\n"
	"--schedule).  Each measured output the plant declares a noise level for is\n"
	"compared with the expected reading, in units of that noise.  Every term is\n"
	"scored against the residual (a Gauss-Newton score for smooth parameters, a\n"
	"grid for a delay or a saturation), the best are fitted (GSL Levenberg-\n"
	"Marquardt) and cross-validated on blocks of the record they were not fitted\n"
	"on; a term is accepted only when its held-out gain is significant against\n"
	"the block sign-flip null, and refused when it takes another channel past\n"
	"its noise (it trades one for another) or a fitted value past its plausible\n"
	"range; either is said, and the JSON lists each channel before and after.\n"
	"A parameter that did nothing where its term was scored is fitted with it\n"
	"once the term has moved; accepted terms are revisited as the model grows;\n"
	"a residual far above the noise scans each range coarsely first.  Accepted\n"
	"terms join the model and the search repeats; where it ends unexplained it\n"
	"is run again with each round's best paired and fitted jointly (two effects\n"
	"on one channel), and kept if that explains the record.  A residual that\n"
	"stays above the noise is reported unexplained, never forced onto the\n"
	"nearest term; the candidate that came closest (the largest gain not\n"
	"accepted) is named beside it.  Command channels sampled less often than\n"
	"their message comes (a data.csv slower than the commands) are warned\n"
	"about: the replay cannot hold commands the data do not have.\n"
	"\n";

static const char help_opts[] =
	"  --config CONFIG     the robot config (the base model and its bindings)\n"
	"  --data PATH         form (b): a CSV of channels (NAME [UNIT] header);\n"
	"                      form (a): a candump -L log decoded through the config's\n"
	"                      DBC; or a folder holding data.csv, or can.log (with\n"
	"                      tracking.csv when present), as `hil simulate` writes\n"
	"                      or `hil run` records; a log stamped by a host's clock\n"
	"                      (a bench) has its frames put on the ticks its PlantSync\n"
	"                      frames give, each command at the step after it came;\n"
	"                      in the bridge's own record, at the tick its applied.csv\n"
	"                      gives (frames it did not apply left out)\n"
	"  --tracking FILE     the tracking CSV of a form (a) log\n"
	"  --json              print the result as one JSON object on stdout: verdict\n"
	"                      (effect | none | unexplained), reason, effects (name,\n"
	"                      params by name with sd, rms_before, rms_after, gain_pct,\n"
	"                      p_value), candidates, channels, stamps (how a log's\n"
	"                      frames were put on the ticks: placed csv | on_ticks |\n"
	"                      syncs | grid | rounded, syncs, dropped, merged,\n"
	"                      max_shift_s, cmds_from_applied, cmds_moved_by_applied,\n"
	"                      not_applied); the summary goes to stderr\n"
	"  --report DIR        write DIR/report.md with SVG plots (measured, base and\n"
	"                      extended model of the channels that moved most, and\n"
	"                      their residuals) and DIR/extended.yaml\n"
	"  --out-config FILE   write the extended robot config here (the base config\n"
	"                      with the fitted terms under plant.params)\n"
	"  --duration S        analyse only the first S seconds\n"
	"  --screen S          a record longer than 2 S is screened first: the whole\n"
	"                      analysis on its first S seconds, then each term that\n"
	"                      accepted fitted again from there on the whole record\n"
	"                      and tested on all its blocks before anything is scored\n"
	"                      there; where the confirmed terms leave a channel off\n"
	"                      its noise the whole record is searched as without it\n"
	"                      (default 5; 0: always the whole record at once)\n"
	"  --rate HZ           thin the measured samples to at most HZ (default 100)\n"
	"  --blocks N          cross-validation blocks, even, 4..20 (default 16)\n"
	"  --alpha A           significance of a held-out gain (default 0.01)\n"
	"  --limit X           a channel whose residual RMS stays above X times its\n"
	"                      noise is unexplained (default: a limit per channel,\n"
	"                      1 + max(0.15, 5 standard errors of its RMS ratio))\n"
	"  --threads N         simulation threads (default 2)\n"
	"  --shuffle SEED      visit the extension table in a shuffled order (the\n"
	"                      answer must not change)\n"
	"  --no-initial-state  start the plant where it starts by itself, not where\n"
	"                      the record's first samples say it is\n"
	"  --restart S         multiple shooting: set the replay again to the record's\n"
	"                      noiseless readings (hinge angles, heading; the wheel\n"
	"                      only where the body's rate is read too) every S\n"
	"                      seconds; 0 never.  A quantized one (a CAN signal's\n"
	"                      0.01 deg) is a bound: the model is moved only when it\n"
	"                      has left the reading's step.  Default: the\n"
	"                      plant's horizon (0.01 s for a fish with a free tail,\n"
	"                      whose stops make a long replay chaotic; else never).\n"
	"                      Samples within 2 ms of a model's stop impact (a\n"
	"                      hinge arriving at its stop: the rates jump within a\n"
	"                      tick) are left out of every comparison, and counted\n";

/* the rest of the help (one literal would pass the 4095 characters C17
 * compilers must take) */
static const char help_opts2[] =
	"  --max-terms N       accept at most N terms of the library (default 3); 0:\n"
	"                      the base model's diagnosis alone (each channel's\n"
	"                      residual against its noise, the initial state), no\n"
	"                      search: quick, and the verdict none or unexplained\n"
	"  --no-pairs          no second search with pairs (by default, a record the\n"
	"                      search term by term leaves unexplained is searched\n"
	"                      again: where no term alone is significant or the best\n"
	"                      leaves a channel off its noise, the round's best are\n"
	"                      paired and each pair fitted as one candidate)\n"
	"  --schedule FILE     the setpoints the robot's controller ran (default\n"
	"                      controllers/schedules/manta_forward.sched or\n"
	"                      fish_swim.sched beside the config's folder): where the\n"
	"                      record holds no command for a port the config binds to\n"
	"                      a command frame (never recorded, before its first\n"
	"                      sample, or in a gap longer than 5 x its median\n"
	"                      interval), the reference controller law closes the loop\n"
	"                      on the model's own feedback frames, on the record's\n"
	"                      clock (schedule time = record time), and fills it\n"
	"  --open-loop         never close the loop: a port never recorded keeps its\n"
	"                      resting value and a gap holds the last command\n"
	"  --quiet             no progress lines\n"
	"\n"
	"Exit status: 0 analysed (whatever the verdict), 1 runtime failure, 2 bad\n"
	"input (the message names the file, line and field).\n"
	"\n"
	"Example:\n"
	"  hil simulate configs/manta.yaml --set delay.delay_s=0.02 --duration 10 --out sim\n"
	"  hil explain --config configs/manta.yaml --data sim --report sim/explain\n";

typedef struct ex_opts {
	const char *config, *data, *tracking, *report, *out_config, *schedule;
	int json, quiet, open_loop;
	hil_explain_opts e;
} ex_opts;

static int bad(const char *opt, const char *val, const char *want)
{
	fprintf(stderr, "hil explain: %s: '%s': %s\n%s", opt, val, want, usage);
	return HIL_EXIT_BADINPUT;
}

static int parse(int argc, char **argv, ex_opts *o)
{
	hil_explain_opts_default(&o->e);
	o->e.progress = stderr;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		double x;
		if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			printf("%s%s%s%s", usage, help_text, help_opts, help_opts2);
			return -1;
		} else if (!strcmp(a, "--json")) {
			o->json = 1;
			continue;
		} else if (!strcmp(a, "--quiet")) {
			o->quiet = 1;
			continue;
		} else if (!strcmp(a, "--no-initial-state")) {
			o->e.initial_state = 0;
			continue;
		} else if (!strcmp(a, "--open-loop")) {
			o->open_loop = 1;
			continue;
		} else if (!strcmp(a, "--no-pairs")) {
			o->e.no_pairs = 1;
			continue;
		}
		if (!v)
			return bad(a, "", a[0] == '-' && a[1] == '-' ? "needs a value (or is unknown)" : "unexpected argument");
		i++;
		if (!strcmp(a, "--config"))
			o->config = v;
		else if (!strcmp(a, "--data"))
			o->data = v;
		else if (!strcmp(a, "--tracking"))
			o->tracking = v;
		else if (!strcmp(a, "--report"))
			o->report = v;
		else if (!strcmp(a, "--out-config"))
			o->out_config = v;
		else if (!strcmp(a, "--schedule"))
			o->schedule = v;
		else if (!strcmp(a, "--max-terms")) {
			_Static_assert(HIL_EXPLAIN_MAX_EFFECTS == 4, "the message below names the bound");
			if (hil_cmd_num(v, 0, HIL_EXPLAIN_MAX_EFFECTS, &x) || x != floor(x))
				return bad(a, v, "expected a whole number from 0 to 4");
			o->e.max_effects = (int)x;
		}
		else if (!strcmp(a, "--duration")) {
			if (hil_cmd_num(v, 1e-3, 1e6, &o->e.duration_s))
				return bad(a, v, "expected seconds > 0");
		} else if (!strcmp(a, "--screen")) {
			if (hil_cmd_num(v, 0, 1e6, &o->e.screen_s))
				return bad(a, v, "expected seconds >= 0 (0: off)");
		} else if (!strcmp(a, "--rate")) {
			if (hil_cmd_num(v, 1, 1e6, &o->e.analysis_hz))
				return bad(a, v, "expected a rate in Hz >= 1");
		} else if (!strcmp(a, "--blocks")) {
			if (hil_cmd_num(v, 4, 20, &x) || x != floor(x) || (int)x % 2)
				return bad(a, v, "expected an even whole number from 4 to 20");
			o->e.n_blocks = (int)x;
		} else if (!strcmp(a, "--alpha")) {
			if (hil_cmd_num(v, 1e-6, 0.5, &o->e.alpha))
				return bad(a, v, "expected a probability in (0, 0.5]");
		} else if (!strcmp(a, "--limit")) {
			if (hil_cmd_num(v, 1, 100, &o->e.unexplained))
				return bad(a, v, "expected a ratio >= 1");
		} else if (!strcmp(a, "--threads")) {
			if (hil_cmd_num(v, 1, 8, &x) || x != floor(x))
				return bad(a, v, "expected 1 to 8");
			o->e.threads = (int)x;
		} else if (!strcmp(a, "--restart")) {
			if (hil_cmd_num(v, 0, 1e6, &o->e.restart_s))
				return bad(a, v, "expected seconds >= 0");
		} else if (!strcmp(a, "--shuffle")) {
			if (hil_cmd_num(v, 1, 2147483647.0, &x) || x != floor(x))
				return bad(a, v, "expected a whole number >= 1");
			o->e.order_seed = (int)x;
		} else
			return bad(a, v, "unknown option (see --help)");
	}
	if (!o->config || !o->data) {
		fprintf(stderr, "hil explain: --config and --data are required\n%s", usage);
		return HIL_EXIT_BADINPUT;
	}
	if (o->open_loop && o->schedule) {
		fprintf(stderr, "hil explain: --schedule and --open-loop exclude each other\n%s", usage);
		return HIL_EXIT_BADINPUT;
	}
	if (o->quiet)
		o->e.progress = NULL;
	return 0;
}

/* ------------------------------------------- the closed-loop controller */

static void *cl_create(void *arg)
{
	return hil_cl_clone(arg);
}

static void cl_tick(void *inst, int64_t tick, const double *y, double *u)
{
	hil_cl_tick(inst, tick, y, u);
}

static void cl_destroy(void *inst)
{
	hil_cl_close(inst);
}

static int is_dir(const char *p)
{
	struct stat st;
	return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

static int exists(const char *p)
{
	struct stat st;
	return stat(p, &st) == 0;
}

static int ends_with(const char *s, const char *suf)
{
	size_t a = strlen(s), b = strlen(suf);
	return a >= b && !strcmp(s + a - b, suf);
}

static int load_data(const ex_opts *o, const hil_config *c, hil_data *d, hil_data_report *rep, int *is_csv,
		     hil_explain_stamps *sn)
{
	*sn = (hil_explain_stamps){.how = "csv"};
	char path[PATH_MAX], trk[PATH_MAX];
	const char *tracking = o->tracking;
	hil_data_diag dg;
	memset(&dg, 0, sizeof dg);
	int form_a;
	if (is_dir(o->data)) {
		snprintf(path, sizeof path, "%s/data.csv", o->data);
		form_a = !exists(path);
		if (form_a) {
			snprintf(path, sizeof path, "%s/can.log", o->data);
			snprintf(trk, sizeof trk, "%s/tracking.csv", o->data);
			if (!tracking && exists(trk))
				tracking = trk;
		}
		if (!exists(path)) {
			fprintf(stderr, "hil explain: --data %s: no data.csv or can.log in the folder\n", o->data);
			return HIL_EXIT_BADINPUT;
		}
	} else {
		snprintf(path, sizeof path, "%s", o->data);
		form_a = !ends_with(path, ".csv");
	}
	hil_data_init(d);
	hil_data_report_init(rep);
	*is_csv = !form_a;
	int rc = form_a ? hil_data_read_can(path, c->dbc, tracking, NULL, d, rep, &dg)
			: hil_data_read_csv(path, NULL, d, rep, &dg);
	if (rc) {
		fprintf(stderr, "hil explain: ");
		hil_data_diag_print(&dg, stderr);
		return HIL_EXIT_BADINPUT;
	}
	if (form_a) {   /* a bench log's host stamps onto the ticks */
		hil_sync_info sy;
		hil_applied ap = {0};
		char apath[PATH_MAX];
		if (is_dir(o->data)) {   /* the bridge's own record: its applied ticks */
			snprintf(apath, sizeof apath, "%s/applied.csv", o->data);
			int ar = exists(apath) ? hil_applied_read(apath, &ap, &dg) : 0;
			if (ar == -ENOMEM)
				return HIL_EXIT_RUNTIME;
			if (ar) {
				fprintf(stderr, "hil explain: ");
				hil_data_diag_print(&dg, stderr);
				return HIL_EXIT_BADINPUT;
			}
		}
		int sr = hil_replay_sync_ticks_applied(c, d, &ap, &sy);
		hil_applied_free(&ap);
		if (sr)
			return HIL_EXIT_RUNTIME;
		sn->how = "on_ticks";
		if (sy.applied) {
			*sn = (hil_explain_stamps){"syncs", sy.n_sync, sy.n_dropped, sy.n_merged, sy.max_shift_s,
					   sy.n_cmd_exact, sy.n_cmd_moved, sy.n_not_applied};
			fprintf(stderr, "hil explain: the frames' stamps are off the %g Hz ticks (a host clock); "
					"each frame is put on the tick its %zu %s frames give (moved by up to "
					"%.2f ms), ",
				c->rate_hz, sy.n_sync, c->sync_msg->name, 1e3 * sy.max_shift_s);
			if (sy.n_cmd_exact || sy.n_not_applied)
				fprintf(stderr, "each command at the tick the bridge applied it (applied.csv: "
						"%zu commands, %zu of them where their stamps alone would have "
						"put them elsewhere; %zu frames it did not apply left out; %zu "
						"merged",
					sy.n_cmd_exact, sy.n_cmd_moved, sy.n_not_applied, sy.n_merged);
			else
				fprintf(stderr, "each command at the tick of the last frame sent before it "
						"(%zu merged", sy.n_merged);
			if (sy.n_dropped)
				fprintf(stderr, "; %zu sent frames had no tick of their schedule left before the "
						"next sync and are left out", sy.n_dropped);
			fprintf(stderr, ")\n");
			return 0;
		}
		hil_snap_info si;
		if (hil_replay_snap_stamps(c, d, &si))
			return HIL_EXIT_RUNTIME;
		if (si.snapped)
			sn->how = "grid", sn->n_merged = si.n_merged;
		else if (si.ambiguous)
			sn->how = "rounded";
		if (si.snapped)
			fprintf(stderr, "hil explain: the frames' stamps are off the %g Hz ticks (a host clock: "
					"latencies over %.2f ms of a tick); each frame the bridge sent and each "
					"command is taken at the tick after its stamp (%zu merged)\n",
				c->rate_hz, 1e3 * si.spread_s, si.n_merged);
		else if (si.ambiguous)
			fprintf(stderr, "hil explain: warning: the frames' stamps are off the %g Hz ticks and "
					"their latencies spread over %.2f ms of a %.2f ms tick: no tick grid to "
					"put them on, so each is taken at the tick it rounds to\n",
				c->rate_hz, 1e3 * si.spread_s, 1e3 / c->rate_hz);
	}
	return 0;
}

/* ------------------------------------------------------------ plots */

/* The plots report.md links (hil_explain_write_report): for each channel
 * hil_explain_plot_channels gives, the measured reading with the base and
 * the extended model (fit_Q.svg) and their residuals (resid_Q.svg). */
static void write_plots(const char *dir, const hil_explain_result *r)
{
	size_t order[HIL_EXPLAIN_PLOTS];
	size_t np = hil_explain_plot_channels(r, order, HIL_EXPLAIN_PLOTS);
	for (size_t q = 0; q < np; q++) {
		const hil_explain_chan *h = &r->ch[order[q]];
		int n = (int)h->n;
		const double *t = r->t_s + h->off;
		double *rb = malloc((size_t)n * sizeof *rb), *rf = malloc((size_t)n * sizeof *rf);
		if (!rb || !rf) {
			free(rb), free(rf);
			break;
		}
		for (int i = 0; i < n; i++) {
			rb[i] = r->meas[h->off + (size_t)i] - r->base[h->off + (size_t)i];
			rf[i] = r->meas[h->off + (size_t)i] - r->final[h->off + (size_t)i];
		}
		char file[160], ylabel[96], title[160];
		snprintf(ylabel, sizeof ylabel, "%s [%s]", h->port, h->unit);
		snprintf(file, sizeof file, "%s/fit_%zu.svg", dir, q);
		snprintf(title, sizeof title, "%s: measured, base and extended model", h->port);
		svg_series s[3] = {{"measured", t, r->meas + h->off, n, 0, 1},
				   {"base model", t, r->base + h->off, n, 1, 0},
				   {"extended model", t, r->final + h->off, n, 0, 0}};
		svg_plot pl = {title, "t [s]", ylabel, 0, 0};
		svg_write(file, &pl, s, 3);
		snprintf(file, sizeof file, "%s/resid_%zu.svg", dir, q);
		snprintf(title, sizeof title, "%s: residual (measured - model)", h->port);
		svg_series sr[2] = {{"base model", t, rb, n, 0, 0}, {"extended model", t, rf, n, 0, 0}};
		svg_plot pr = {title, "t [s]", ylabel, 0, 0};
		svg_write(file, &pr, sr, 2);
		free(rb), free(rf);
	}
}

int cmd_explain(int argc, char **argv)
{
	ex_opts o = {0};
	int rc = parse(argc, argv, &o);
	if (rc)
		return rc < 0 ? 0 : rc;
	hil_config *c = calloc(1, sizeof *c);
	hil_data d;
	hil_data_report *rep = calloc(1, sizeof *rep);
	hil_explain_result r;
	hil_cdiag cd;
	memset(&cd, 0, sizeof cd);
	memset(&r, 0, sizeof r);
	hil_data_init(&d);
	rc = HIL_EXIT_RUNTIME;
	if (!c || !rep)
		goto out;
	if (hil_config_load(o.config, c, &cd)) {
		fprintf(stderr, "hil explain: %s:%d:%d: error: %s\n", cd.file, cd.line, cd.col, cd.msg);
		rc = HIL_EXIT_BADINPUT;
		goto out_c;
	}
	int is_csv = 0;
	hil_explain_stamps sn = {.how = "csv"};
	if ((rc = load_data(&o, c, &d, rep, &is_csv, &sn)))
		goto out_d;   /* a reader that failed part-way leaves channels to free */
	for (int k = 0; k < HIL_DATA_EV_N; k++)
		if (rep->count[k] && !o.quiet)
			fprintf(stderr, "hil explain: data: %zu %s (handled: see hil/data/README.md)\n", rep->count[k],
				hil_data_ev_name((hil_data_ev_kind)k));
	hil_explain_sparse sp[HIL_EXPLAIN_MAX_SPARSE];
	size_t n_sp = is_csv ? hil_explain_sparse_commands(c, &d, sp) : 0;   /* said in the summary */
	char err[320];
	hil_cl *proto = NULL;
	char sched_err[320] = "";
	hil_explain_ctrl ctl = {.create = cl_create, .tick = cl_tick, .destroy = cl_destroy};
	if (!o.open_loop) {
		char sched[4096];
		if (o.schedule)
			snprintf(sched, sizeof sched, "%s", o.schedule);
		else
			hil_cl_default_schedule(c, sched, sizeof sched);
		/* an explicit schedule must load; the default only matters where
		 * commands are missing, and its absence is said then */
		if (hil_cl_open(&proto, c, sched, err, sizeof err)) {
			if (o.schedule) {
				fprintf(stderr, "hil explain: --schedule: %s\n", err);
				rc = HIL_EXIT_BADINPUT;
				goto out_d;
			}
			snprintf(sched_err, sizeof sched_err, "%s", err);
			proto = NULL;
		} else {
			ctl.arg = proto;
			const char *base = strrchr(sched, '/');
			snprintf(ctl.name, sizeof ctl.name, "the %.32s reference controller on %.190s", c->plant,
				 base ? base + 1 : sched);
			o.e.ctrl = &ctl;
		}
	}
	/* a record with the bridge's syncs is the bridge's own: where it found a
	 * command stale, its stale response drove the plant */
	o.e.bridge_stale = !strcmp(sn.how, "syncs");
	rc = hil_explain_run(c, &d, &o.e, &r, err, sizeof err);
	hil_cl_close(proto);
	if (rc) {
		fprintf(stderr, "hil explain: %s: %s\n", o.data, err);
		if (sched_err[0])
			fprintf(stderr, "hil explain: and no controller could close the loop: %s\n", sched_err);
		rc = HIL_EXIT_BADINPUT;
		goto out_d;
	}
	hil_explain_print_summary(o.json ? stderr : stdout, c, &r, sp, n_sp, o.e.alpha);
	if (o.json)
		hil_explain_print_json(stdout, &r, rep, sp, n_sp, &sn);
	rc = 0;
	if (o.report) {
		int e = hil_explain_write_report(o.report, c, o.data, &r, o.e.alpha, sp, n_sp);
		if (e) {
			fprintf(stderr, "hil explain: --report %s: %s\n", o.report, strerror(-e));
			rc = HIL_EXIT_RUNTIME;
		} else {
			write_plots(o.report, &r);
			if (!o.quiet)
				fprintf(stderr, "hil explain: report in %s/report.md, extended config "
						"%s/extended.yaml\n", o.report, o.report);
		}
	}
	if (o.out_config) {
		int e = hil_explain_write_config(o.out_config, c, &r);
		if (e) {
			fprintf(stderr, "hil explain: --out-config %s: %s\n", o.out_config, strerror(-e));
			rc = HIL_EXIT_RUNTIME;
		}
	}
	hil_explain_free(&r);
out_d:
	hil_data_free(&d);
	hil_config_free(c);
out_c:
out:
	free(c);
	free(rep);
	return rc;
}

