/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_explain.c - `hil explain`: what the simulation gets wrong on measured
 * data, the cause among the plant's extension terms, fitted, with the
 * held-out gain; a terminal summary, --json, a Markdown report with SVG
 * plots and an extended robot config the bridge runs as is.
 */
#include "closed_loop.h"
#include "explain.h"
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
	"                   [--schedule FILE] [--open-loop] [--restart S] [--quiet]\n";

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
	"the block sign-flip null.  Accepted terms join the model and the search\n"
	"repeats.  A residual that stays above the noise is reported unexplained,\n"
	"never forced onto the nearest term; the candidate that came closest (the\n"
	"largest gain not accepted) is named beside it.  Command channels sampled\n"
	"less often than their message comes (a data.csv slower than the commands)\n"
	"are warned about: the replay cannot hold commands the data do not have.\n"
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
	"                      (default 10; 0: always the whole record at once)\n"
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

/* How a form (a) log's stamps were put on the ticks (JSON "stamps"). */
typedef struct stamp_note {
	const char *how;   /* csv, on_ticks, syncs, grid, rounded */
	size_t n_sync, n_dropped, n_merged;
	double max_shift_s;
	size_t n_cmd_exact, n_cmd_moved, n_not_applied;   /* from applied.csv */
} stamp_note;

static int load_data(const ex_opts *o, const hil_config *c, hil_data *d, hil_data_report *rep, int *is_csv,
		     stamp_note *sn)
{
	*sn = (stamp_note){.how = "csv"};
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
			*sn = (stamp_note){"syncs", sy.n_sync, sy.n_dropped, sy.n_merged, sy.max_shift_s,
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

/* When a record stays unexplained, the candidate whose held-out gain was the
 * largest but not significant, if it removed more than a tenth of the error
 * and more than any accepted term: a term that is right in structure on data
 * the model does not match in detail (the rigid foil on the panel
 * fidelity's record of a tailed robot: hil/explain/README.md) helps most
 * blocks a lot and some not at all, which the block null cannot call
 * significant.  The user should see it beside the verdict. */
static const hil_explain_cand *big_unaccepted(const hil_explain_result *r)
{
	const hil_explain_cand *best = NULL;
	double acc = 0;
	for (size_t i = 0; i < r->n_eff; i++)
		acc = fmax(acc, r->eff[i].gain_pct / 100);
	if (r->verdict != HIL_EXPLAIN_UNEXPLAINED)
		return NULL;
	for (size_t i = 0; i < r->n_cand; i++) {
		const hil_explain_cand *c = &r->cand[i];
		int in_model = 0;   /* a term accepted in a later round is no candidate left out */
		for (size_t e = 0; e < r->n_eff; e++)
			in_model |= !strcmp(r->eff[e].term, c->term);
		if (c->fitted && !c->accepted && !in_model && c->gain > 0.1 && c->gain > acc &&
		    (!best || c->gain > best->gain))
			best = c;
	}
	return best;
}

static void big_say(FILE *f, const char *lead, const hil_explain_result *r, double alpha)
{
	const hil_explain_cand *c = big_unaccepted(r);
	if (c)
		fprintf(f, "%sthe largest held-out gain, %s's %.1f %% (round %d), is not significant block by "
			   "block (p = %.2g, alpha %.2g): the term may be right in structure while the model "
			   "misses more than it (see hil/explain/README.md, \"Data from another model\")\n",
			lead, c->term, 100 * c->gain, c->round, c->p_value, alpha);
}

/* A unit to print after a value: none for a pure number ("1"). */
static const char *unit_str(const char *u)
{
	return !strcmp(u, "1") ? "" : u;
}

/* --------------------------------------------------- sparse commands */

/* A command channel of a CSV sampled less often than its message comes (a
 * data.csv written at a lower rate than the controller sends): the data hold
 * only some of the commands, and the replay holds each kept one for the
 * whole interval, so even the right model leaves a residual above the noise.
 * The interval is the median one (a gap is the data's, counted elsewhere),
 * sparse above 1.1 cycles (hil simulate's commands_lost starts at 1.2: a
 * row every 6 ticks of 5-tick commands).  A can.log holds the frames as
 * they came, so it is not checked.  Said, not refused: it is how the data
 * are. */
typedef struct sparse_cmd {
	char chan[96], msg[64];
	double interval_s, cycle_s;
} sparse_cmd;
#define MAX_SPARSE 8

static int cmp_dbl(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static size_t sparse_commands(const hil_config *c, const hil_data *d, sparse_cmd *out)
{
	size_t n = 0;
	for (size_t i = 0; i < c->n_rx && n < MAX_SPARSE; i++) {
		const hil_rx_msg *m = &c->rx[i];
		if (m->msg->cycle_ms <= 0)
			continue;
		for (size_t j = 0; j < m->n && n < MAX_SPARSE; j++) {
			char sig[160];
			const char *port = c->ops->in[m->b[j].port].name;
			snprintf(sig, sizeof sig, "%s.%s", m->msg->name, m->msg->sigs[m->b[j].sig].name);
			for (size_t k = 0; k < d->n_ch; k++) {
				const hil_data_chan *ch = &d->ch[k];
				if ((strcmp(ch->name, port) && strcmp(ch->name, sig)) || ch->n < 3)
					continue;
				double *dt = malloc((ch->n - 1) * sizeof *dt);
				if (!dt)
					break;
				for (size_t q = 1; q < ch->n; q++)
					dt[q - 1] = ch->t_s[q] - ch->t_s[q - 1];
				qsort(dt, ch->n - 1, sizeof *dt, cmp_dbl);
				double iv = dt[(ch->n - 1) / 2], cyc = 1e-3 * m->msg->cycle_ms;
				free(dt);
				if (iv > 1.1 * cyc) {
					snprintf(out[n].chan, sizeof out[n].chan, "%s", ch->name);
					snprintf(out[n].msg, sizeof out[n].msg, "%s", m->msg->name);
					out[n].interval_s = iv, out[n].cycle_s = cyc;
					n++;
				}
				break;
			}
		}
	}
	return n;
}

static void sparse_say(FILE *f, const char *lead, const sparse_cmd *s, size_t n)
{
	for (size_t i = 0; i < n; i++)
		fprintf(f, "%s%s holds a command every %.3g ms, but %s comes every %.3g ms: the data keep "
			   "about 1 in %.0f of them and the replay holds each for %.3g ms, so even the right "
			   "model leaves a residual above the noise (record it at %.0f Hz or more, or give "
			   "the can.log)\n", lead, s[i].chan, 1e3 * s[i].interval_s, s[i].msg, 1e3 * s[i].cycle_s,
			s[i].interval_s / s[i].cycle_s, 1e3 * s[i].interval_s, 1 / s[i].cycle_s);
}

/* ------------------------------------------------------------- JSON */

static void jstr(FILE *f, const char *s)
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

static void jnum(FILE *f, double v)
{
	if (isfinite(v))
		fprintf(f, "%.6g", v);
	else
		fputs("null", f);
}

static void jparams(FILE *f, const hil_explain_param *p, size_t n)
{
	fputs("\"params\": {", f);
	for (size_t k = 0; k < n; k++) {
		fputs(k ? ", " : "", f);
		jstr(f, p[k].name);
		fputs(": ", f);
		jnum(f, p[k].value);
	}
	fputs("}, \"sd\": {", f);
	for (size_t k = 0; k < n; k++) {
		fputs(k ? ", " : "", f);
		jstr(f, p[k].name);
		fputs(": ", f);
		jnum(f, p[k].sd);
	}
	fputs("}", f);
}

static void print_json(FILE *f, const hil_explain_result *r, const hil_data_report *rep,
		       const sparse_cmd *sp, size_t n_sp, const stamp_note *sn)
{
	fprintf(f, "{\"verdict\": \"%s\", \"reason\": ", hil_explain_verdict_name(r->verdict));
	jstr(f, r->reason);
	fprintf(f, ", \"span_s\": %.6g, \"samples\": %zu, \"channels_weighed\": %zu, \"simulations\": %zu, "
		   "\"seconds\": %.3f, \"rms_base\": ", r->span_s, r->n_obs, r->n_ch, r->n_sims, r->seconds);
	jnum(f, r->rms_base);
	fputs(", \"rms_final\": ", f);
	jnum(f, r->rms_final);
	if (r->screen_s > 0) {   /* a long record, screened (only then: the answer's shape otherwise as ever) */
		fprintf(f, ",\n \"screen\": {\"s\": %.6g, \"simulations\": %zu, \"seconds\": %.3f, \"accepted\": [",
			r->screen_s, r->screen_sims, r->screen_seconds);
		for (size_t i = 0; i < r->n_screened; i++) {
			fputs(i ? ", " : "", f);
			jstr(f, r->screened[i]);
		}
		fprintf(f, "], \"confirmed\": %zu}", r->n_confirmed);
	}
	const hil_explain_cand *big = big_unaccepted(r);
	fputs(",\n \"largest_gain_not_accepted\": ", f);
	if (big) {
		fputs("{\"name\": ", f);
		jstr(f, big->term);
		fprintf(f, ", \"round\": %d, \"heldout_gain\": %.6g, \"p_value\": %.6g}", big->round, big->gain,
			big->p_value);
	} else {
		fputs("null", f);
	}
	fprintf(f, ",\n \"replay\": {\"closed_loop\": %s, \"controller\": ", r->closed_loop ? "true" : "false");
	jstr(f, r->ctrl_name);
	fprintf(f, ", \"ports_filled\": %zu, \"port_ticks_filled\": %zu, \"ticks\": %zu", r->n_ports_filled,
		r->n_missing, r->n_ticks);
	fputs(", \"horizon_s\": ", f);
	jnum(f, r->horizon_s);
	fputs(", \"restart_s\": ", f);
	jnum(f, r->restart_s);
	fputs(", \"restart_from\": [", f);
	for (size_t i = 0; i < r->n_restart; i++) {
		fputs(i ? ", " : "", f);
		jstr(f, r->restart_port[i]);
	}
	fputs("], \"restart_step\": [", f);
	for (size_t i = 0; i < r->n_restart; i++) {
		fputs(i ? ", " : "", f);
		jnum(f, r->restart_step[i]);
	}
	fprintf(f, "], \"impacts\": %zu, \"impact_window_s\": ", r->n_impacts);
	jnum(f, r->impact_window_s);
	fprintf(f, ", \"samples_left_out\": %zu}", r->n_left_out);
	fprintf(f, ",\n \"stamps\": {\"placed\": \"%s\", \"syncs\": %zu, \"dropped\": %zu, \"merged\": %zu, "
		   "\"max_shift_s\": %.6g, \"cmds_from_applied\": %zu, \"cmds_moved_by_applied\": %zu, "
		   "\"not_applied\": %zu}", sn->how, sn->n_sync, sn->n_dropped, sn->n_merged, sn->max_shift_s,
		sn->n_cmd_exact, sn->n_cmd_moved, sn->n_not_applied);
	fputs(",\n \"initial_state\": {", f);
	for (size_t i = 0; i < r->n_init; i++) {
		fputs(i ? ", " : "", f);
		jstr(f, r->init_port[i]);
		fputs(": ", f);
		jnum(f, r->init_v[i]);
	}
	fputs("},\n \"effects\": [", f);
	for (size_t i = 0; i < r->n_eff; i++) {
		const hil_explain_effect *e = &r->eff[i];
		fputs(i ? ",\n  {" : "\n  {", f);
		fputs("\"name\": ", f);
		jstr(f, e->term);
		fputs(", ", f);
		jparams(f, e->p, e->n_params);
		fputs(", \"rms_before\": ", f);
		jnum(f, e->rms_before);
		fputs(", \"rms_after\": ", f);
		jnum(f, e->rms_after);
		fputs(", \"gain_pct\": ", f);
		jnum(f, e->gain_pct);
		fputs(", \"p_value\": ", f);
		jnum(f, e->p_value);
		fputs("}", f);
	}
	fputs("],\n \"candidates\": [", f);
	for (size_t i = 0; i < r->n_cand; i++) {
		const hil_explain_cand *c = &r->cand[i];
		fprintf(f, "%s{\"round\": %d, \"name\": ", i ? ",\n  " : "\n  ", c->round);
		jstr(f, c->term);
		fputs(", \"score\": ", f);
		jnum(f, c->score);
		fprintf(f, ", \"fitted\": %s", c->fitted ? "true" : "false");
		if (c->fitted) {
			fputs(", ", f);
			jparams(f, c->p, c->n_params);
			fputs(", \"heldout_gain\": ", f);
			jnum(f, c->gain);
			fputs(", \"p_value\": ", f);
			jnum(f, c->p_value);
		}
		fprintf(f, ", \"accepted\": %s}", c->accepted ? "true" : "false");
	}
	fputs("],\n \"channels\": [", f);
	for (size_t i = 0; i < r->n_ch; i++) {
		const hil_explain_chan *c = &r->ch[i];
		fprintf(f, "%s{\"port\": ", i ? ",\n  " : "\n  ");
		jstr(f, c->port);
		fputs(", \"unit\": ", f);
		jstr(f, c->unit);
		fputs(", \"source\": ", f);
		jstr(f, c->source);
		fprintf(f, ", \"n\": %zu, \"sigma\": ", c->n);
		jnum(f, c->sigma);
		fputs(", \"rms_base\": ", f);
		jnum(f, c->rms_base);
		fputs(", \"rms_final\": ", f);
		jnum(f, c->rms_final);
		fputs(", \"ratio_base\": ", f);
		jnum(f, c->ratio_base);
		fputs(", \"ratio_final\": ", f);
		jnum(f, c->ratio_final);
		fputs(", \"limit\": ", f);
		jnum(f, c->limit);
		fputs(", \"loop_floor\": ", f);
		jnum(f, c->loop_floor);
		fputs(", \"lag1\": ", f);
		jnum(f, c->lag1);
		fputs(", \"f_dom_hz\": ", f);
		jnum(f, c->f_dom_hz);
		fputs(", \"f_share\": ", f);
		jnum(f, c->f_share);
		fputs(", \"xcorr_input\": ", f);
		jstr(f, c->xc_input);
		fputs(", \"xcorr\": ", f);
		jnum(f, c->xc);
		fputs(", \"xcorr_lag_s\": ", f);
		jnum(f, c->xc_lag_s);
		fputs("}", f);
	}
	fputs("],\n \"data\": {", f);
	for (int k = 0; k < HIL_DATA_EV_N; k++)
		fprintf(f, "%s\"%s\": %zu", k ? ", " : "", hil_data_ev_name((hil_data_ev_kind)k), rep->count[k]);
	fprintf(f, ", \"error_frames\": %zu, \"sparse_commands\": [", rep->error_frames);
	for (size_t i = 0; i < n_sp; i++) {
		fputs(i ? ", {\"channel\": " : "{\"channel\": ", f);
		jstr(f, sp[i].chan);
		fputs(", \"message\": ", f);
		jstr(f, sp[i].msg);
		fprintf(f, ", \"interval_s\": %.6g, \"cycle_s\": %.6g}", sp[i].interval_s, sp[i].cycle_s);
	}
	fputs("]}}\n", f);
}

/* ---------------------------------------------------------- summary */

static void print_summary(FILE *f, const hil_config *c, const hil_explain_result *r, const sparse_cmd *sp,
			  size_t n_sp, double alpha)
{
	fprintf(f, "\n%s on %.1f s of data (%zu samples, %zu channels weighed by their noise)\n", c->path,
		r->span_s, r->n_obs, r->n_ch);
	if (r->closed_loop)
		fprintf(f, "closed loop: %s commanded %zu input ports where the record holds no command "
			   "(%.0f%% of their ticks)\n", r->ctrl_name, r->n_ports_filled,
			100.0 * (double)r->n_missing / (double)(r->n_ticks * (r->n_ports_filled ? r->n_ports_filled : 1)));
	if (r->closed_loop) {
		fprintf(f, "closed-loop floor (a right model's residual / sensor noise, the loop answering the noise):");
		for (size_t i = 0; i < r->n_ch; i++)
			if (r->ch[i].loop_floor > 1.05)
				fprintf(f, " %s %.2f", r->ch[i].port, r->ch[i].loop_floor);
		fputc('\n', f);
	}
	if (r->n_restart) {
		int nq = 0;
		fprintf(f, "replay restarted every %.3g s from the record's noiseless readings:", r->restart_s);
		for (size_t i = 0; i < r->n_restart; i++) {
			fprintf(f, " %s", r->restart_port[i]);
			if (r->restart_step[i] > 0)
				fprintf(f, " (step %.3g)", r->restart_step[i]), nq++;
		}
		fputc('\n', f);
		if (nq)
			fprintf(f, "  a quantized reading bounds the model: it is moved only when it has left the "
				   "reading's step, and then just inside it\n");
	} else if (r->horizon_s > 0) {
		fprintf(f, "warning: this plant's replay follows a record for about %.3g s only, but the record "
			   "holds no noiseless reading to restart it from (only noisy ones): the replay "
			   "runs open loop over the whole record (hil/explain/README.md, \"Robots with tails: "
			   "restarts\")\n", r->horizon_s);
	}
	if (r->n_left_out)
		fprintf(f, "left out %zu samples within %.3g s of the base model's %zu stop impacts (a "
			   "reading there says on which side of its tick the jump fell)\n",
			r->n_left_out, r->impact_window_s, r->n_impacts);
	if (r->n_init) {
		fprintf(f, "started from the measured state:");
		for (size_t i = 0; i < r->n_init; i++)
			fprintf(f, " %s = %.4g", r->init_port[i], r->init_v[i]);
		fputc('\n', f);
	}
	fprintf(f, "base model: residual RMS %.2f x noise\n", r->rms_base);
	fputs("  channel              RMS / noise   worst window      lag-1  dominant        xcorr (input, lag)\n", f);
	for (size_t i = 0; i < r->n_ch; i++) {
		const hil_explain_chan *h = &r->ch[i];
		fprintf(f, "  %-20s %6.2f -> %5.2f  %5.1f-%5.1f s  %6.2f  %5.2f Hz %3.0f%%  %+.2f %s %+.3f s\n", h->port,
			h->ratio_base, h->ratio_final, h->worst_t0, h->worst_t1, h->lag1, h->f_dom_hz,
			100 * h->f_share, h->xc, h->xc_input, h->xc_lag_s);
	}
	fputs("candidates (score = predicted reduction of the weighted sum of squares):\n", f);
	for (size_t i = 0; i < r->n_cand; i++) {
		const hil_explain_cand *cd = &r->cand[i];
		fprintf(f, "  round %d  %-14s score %10.1f", cd->round, cd->term, cd->score);
		if (cd->fitted) {
			fprintf(f, "  held-out gain %6.1f %%  p = %.2g%s", 100 * cd->gain, cd->p_value,
				cd->accepted ? "  accepted" : "");
			for (size_t k = 0; k < cd->n_params; k++)
				fprintf(f, "  %s = %.4g", cd->p[k].name, cd->p[k].value);
		}
		fputc('\n', f);
	}
	fprintf(f, "verdict: %s: %s\n", hil_explain_verdict_name(r->verdict), r->reason);
	sparse_say(f, "  warning: ", sp, n_sp);
	big_say(f, "  note: ", r, alpha);
	for (size_t i = 0; i < r->n_eff; i++) {
		const hil_explain_effect *e = &r->eff[i];
		fprintf(f, "  %s (%s)\n", e->term, e->doc);
		for (size_t k = 0; k < e->n_params; k++)
			fprintf(f, "    %s = %.5g +- %.2g%s%s\n", e->p[k].name, e->p[k].value, e->p[k].sd,
				*unit_str(e->p[k].unit) ? " " : "", unit_str(e->p[k].unit));
		fprintf(f, "    held-out RMS %.3f -> %.3f x noise (%.1f %% of the error removed), p = %.2g\n",
			e->rms_before, e->rms_after, e->gain_pct, e->p_value);
	}
	if (r->screen_s > 0) {
		fprintf(f, "screened on the first %g s (%zu simulations in %.1f s): ", r->screen_s, r->screen_sims,
			r->screen_seconds);
		for (size_t i = 0; i < r->n_screened; i++)
			fprintf(f, "%s%s", i ? ", " : "", r->screened[i]);
		fprintf(f, "%s; %zu confirmed on the whole record\n", r->n_screened ? "" : "no term",
			r->n_confirmed);
	}
	fprintf(f, "%zu simulations in %.1f s%s\n", r->n_sims, r->seconds,
		r->screen_s > 0 ? " on the whole record" : "");
}

/* ------------------------------------------------- extended config */

/* The base config's text with plant.params replaced by the config's own
 * parameters and the fitted ones, and bus.dbc made absolute. */
static int write_config(const char *out, const hil_config *c, const hil_explain_result *r)
{
	FILE *in = fopen(c->path, "r");
	if (!in)
		return -errno;
	FILE *f = fopen(out, "w");
	if (!f) {
		int e = -errno;
		fclose(in);
		return e;
	}
	char names[HIL_MAX_PARAMS + 16][96];
	double vals[HIL_MAX_PARAMS + 16];
	size_t n = 0;
	for (size_t i = 0; i < c->n_params; i++) {
		snprintf(names[n], sizeof names[0], "%s", c->param_name[i]);
		vals[n++] = c->param_value[i];
	}
	for (size_t e = 0; e < r->n_eff; e++)
		for (size_t k = 0; k < r->eff[e].n_params; k++) {
			size_t j = 0;
			while (j < n && strcmp(names[j], r->eff[e].p[k].name))
				j++;
			if (j == n && n < sizeof vals / sizeof vals[0])
				snprintf(names[n++], sizeof names[0], "%s", r->eff[e].p[k].name);
			if (j < sizeof vals / sizeof vals[0])
				vals[j] = r->eff[e].p[k].value;
		}
	char dbc[PATH_MAX];
	if (!realpath(c->dbc_path, dbc))
		snprintf(dbc, sizeof dbc, "%s", c->dbc_path);
	fprintf(f, "# The extended model from `hil explain` (verdict: %s); the base config\n# was %s.\n",
		hil_explain_verdict_name(r->verdict), c->path);
	char line[1024];
	int in_plant = 0, skip_indent = -1;
	while (fgets(line, sizeof line, in)) {
		int ind = (int)strspn(line, " ");
		int blank = line[ind] == '\n' || line[ind] == '#' || !line[ind];
		if (skip_indent >= 0) {
			if (blank || ind > skip_indent)
				continue;
			skip_indent = -1;
		}
		if (!blank && ind == 0)
			in_plant = !strncmp(line, "plant:", 6);
		if (in_plant && ind > 0 && !strncmp(line + ind, "params:", 7)) {
			fprintf(f, "%*sparams: {", ind, "");
			for (size_t i = 0; i < n; i++)
				fprintf(f, "%s%s: %.9g", i ? ", " : "", names[i], vals[i]);
			fputs("}\n", f);
			skip_indent = ind;
			continue;
		}
		if (ind > 0 && !strncmp(line + ind, "dbc:", 4)) {
			fprintf(f, "%*sdbc: %s\n", ind, "", dbc);
			continue;
		}
		fputs(line, f);
	}
	fclose(in);
	return fclose(f) ? -EIO : 0;
}

/* --------------------------------------------------------- report */

static int cmp_ratio(const void *a, const void *b, void *ctx)
{
	const hil_explain_result *r = ctx;
	double x = r->ch[*(const size_t *)a].ratio_base, y = r->ch[*(const size_t *)b].ratio_base;
	return x < y ? 1 : x > y ? -1 : 0;
}

static int write_report(const char *dir, const hil_config *c, const ex_opts *o, const hil_explain_result *r,
			const sparse_cmd *sp, size_t n_sp)
{
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	char path[PATH_MAX];
	snprintf(path, sizeof path, "%s/extended.yaml", dir);
	int rc = write_config(path, c, r);
	if (rc)
		return rc;
	snprintf(path, sizeof path, "%s/report.md", dir);
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	fprintf(f, "# What the model gets wrong: %s\n\n", o->data);
	fprintf(f, "Config `%s`, %.1f s of data, %zu samples on %zu channels weighed by their "
		   "declared noise; %zu simulations in %.1f s.\n\n", c->path, r->span_s, r->n_obs, r->n_ch,
		r->n_sims, r->seconds);
	if (r->closed_loop)
		fprintf(f, "Replay in closed loop: %s commanded %zu input ports where the record holds no "
			   "command (%zu port-ticks of %zu ticks).\n\n", r->ctrl_name, r->n_ports_filled,
			r->n_missing, r->n_ticks);
	if (r->n_restart) {
		fprintf(f, "Replay restarted every %.3g s from the record's noiseless readings (multiple "
			   "shooting):", r->restart_s);
		for (size_t i = 0; i < r->n_restart; i++) {
			fprintf(f, "%s `%s`", i ? "," : "", r->restart_port[i]);
			if (r->restart_step[i] > 0)
				fprintf(f, " (quantized, step %.3g: a bound, not a value)", r->restart_step[i]);
		}
		fputs(".\n\n", f);
	} else if (r->horizon_s > 0) {
		fprintf(f, "**Open-loop replay of a chaotic plant:** the plant's replay follows a record for "
			   "about %.3g s, but the record holds no noiseless reading to restart it from.\n\n",
			r->horizon_s);
	}
	if (r->n_left_out)
		fprintf(f, "Left out: %zu samples within %.3g s of the base model's %zu stop impacts, where a "
			   "reading says on which side of its tick the jump fell.\n\n",
			r->n_left_out, r->impact_window_s, r->n_impacts);
	fprintf(f, "**Verdict: %s.** %s.\n\n", hil_explain_verdict_name(r->verdict), r->reason);
	if (n_sp) {
		sparse_say(f, "**Sparse commands:** ", sp, n_sp);
		fputc('\n', f);
	}
	if (big_unaccepted(r)) {
		big_say(f, "**Not accepted:** ", r, o->e.alpha);
		fputc('\n', f);
	}
	if (r->n_eff) {
		fputs("| effect | parameter | fitted | sd | held-out RMS before | after | error removed | p |\n"
		      "|---|---|---|---|---|---|---|---|\n", f);
		for (size_t i = 0; i < r->n_eff; i++) {
			const hil_explain_effect *e = &r->eff[i];
			for (size_t k = 0; k < e->n_params; k++)
				fprintf(f, "| %s | %s | %.5g %s | %.2g | %.3f | %.3f | %.1f %% | %.2g |\n",
					k ? "" : e->term, e->p[k].name, e->p[k].value, unit_str(e->p[k].unit), e->p[k].sd,
					e->rms_before, e->rms_after, e->gain_pct, e->p_value);
		}
		fputs("\nRMS in units of the sensor noise, on the blocks each fit did not see.\n"
		      "The extended config is `extended.yaml`.\n\n", f);
	}
	fputs("## Candidates\n\n| round | term | score | fitted | held-out gain | p | accepted |\n"
	      "|---|---|---|---|---|---|---|\n", f);
	for (size_t i = 0; i < r->n_cand; i++) {
		const hil_explain_cand *cd = &r->cand[i];
		if (cd->fitted)
			fprintf(f, "| %d | %s | %.1f | yes | %.1f %% | %.2g | %s |\n", cd->round, cd->term, cd->score,
				100 * cd->gain, cd->p_value, cd->accepted ? "yes" : "no");
		else
			fprintf(f, "| %d | %s | %.1f | no | | | |\n", cd->round, cd->term, cd->score);
	}
	fputs("\n## Channels\n\n| channel | noise | RMS base | RMS final | / noise base | / noise final | "
	      "worst window | lag-1 | dominant | xcorr |\n|---|---|---|---|---|---|---|---|---|---|\n", f);
	for (size_t i = 0; i < r->n_ch; i++) {
		const hil_explain_chan *h = &r->ch[i];
		fprintf(f, "| %s | %.3g %s | %.3g | %.3g | %.2f | %.2f | %.1f-%.1f s | %.2f | %.2f Hz (%.0f %%) | "
			   "%+.2f with %s at %+.3f s |\n",
			h->port, h->sigma, h->unit, h->rms_base, h->rms_final, h->ratio_base, h->ratio_final,
			h->worst_t0, h->worst_t1, h->lag1, h->f_dom_hz, 100 * h->f_share, h->xc, h->xc_input,
			h->xc_lag_s);
	}
	size_t order[128];
	for (size_t i = 0; i < r->n_ch && i < 128; i++)
		order[i] = i;
	qsort_r(order, r->n_ch < 128 ? r->n_ch : 128, sizeof order[0], cmp_ratio, (void *)r);
	fputs("\n## Plots\n\nThe channels where the base model is furthest from the data.\n\n", f);
	for (size_t q = 0; q < r->n_ch && q < 4; q++) {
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
		fprintf(f, "### %s (%.2f -> %.2f x noise)\n\n![fit](fit_%zu.svg)\n![residual](resid_%zu.svg)\n\n",
			h->port, h->ratio_base, h->ratio_final, q, q);
		free(rb), free(rf);
	}
	return fclose(f) ? -EIO : 0;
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
	stamp_note sn = {.how = "csv"};
	if ((rc = load_data(&o, c, &d, rep, &is_csv, &sn)))
		goto out_d;   /* a reader that failed part-way leaves channels to free */
	for (int k = 0; k < HIL_DATA_EV_N; k++)
		if (rep->count[k] && !o.quiet)
			fprintf(stderr, "hil explain: data: %zu %s (handled: see hil/data/README.md)\n", rep->count[k],
				hil_data_ev_name((hil_data_ev_kind)k));
	sparse_cmd sp[MAX_SPARSE];
	size_t n_sp = is_csv ? sparse_commands(c, &d, sp) : 0;   /* said in the summary */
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
	print_summary(o.json ? stderr : stdout, c, &r, sp, n_sp, o.e.alpha);
	if (o.json)
		print_json(stdout, &r, rep, sp, n_sp, &sn);
	rc = 0;
	if (o.report) {
		int e = write_report(o.report, c, &o, &r, sp, n_sp);
		if (e) {
			fprintf(stderr, "hil explain: --report %s: %s\n", o.report, strerror(-e));
			rc = HIL_EXIT_RUNTIME;
		} else if (!o.quiet) {
			fprintf(stderr, "hil explain: report in %s/report.md, extended config %s/extended.yaml\n",
				o.report, o.report);
		}
	}
	if (o.out_config) {
		int e = write_config(o.out_config, c, &r);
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
