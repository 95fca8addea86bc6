/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_report.c - the writers of a result (explain_report.h): takes a
 * hil_explain_result, the config and what the caller found reading the
 * record; gives the terminal summary, the JSON object, the extended config
 * and report.md (its plots the caller's).
 */
#include "explain_report.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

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

const char *hil_explain_refused_name(int refused)
{
	return refused == HIL_EXPLAIN_REFUSED_TRADES	   ? "trades one channel for another"
	       : refused == HIL_EXPLAIN_REFUSED_IMPLAUSIBLE ? "a fitted value past its plausible range"
							   : "";
}

/* Why a candidate was refused, or that a value sits at an edge, in words
 * (empty when neither). */
static void cand_note(const hil_explain_result *r, const hil_explain_cand *cd, char *buf, size_t n)
{
	buf[0] = 0;
	if (cd->refused == HIL_EXPLAIN_REFUSED_TRADES && cd->worse_ch >= 0 && (size_t)cd->worse_ch < r->n_ch) {
		int w = cd->worse_ch, b = cd->better_ch;
		if (b >= 0 && (size_t)b < r->n_ch)
			snprintf(buf, n, "refused: it helps %s (%.2f -> %.2f x noise) but takes %s from %.2f to %.2f "
					 "(its limit %.2f)", r->ch[b].port, cd->ch_before[b], cd->ch_after[b],
				 r->ch[w].port, cd->ch_before[w], cd->ch_after[w], r->ch[w].limit);
		else
			snprintf(buf, n, "refused: it takes %s from %.2f to %.2f x noise (its limit %.2f)",
				 r->ch[w].port, cd->ch_before[w], cd->ch_after[w], r->ch[w].limit);
	} else if (cd->refused == HIL_EXPLAIN_REFUSED_IMPLAUSIBLE && cd->implausible_k >= 0) {
		snprintf(buf, n, "refused: %s = %.4g %s lies past its plausible range", cd->p[cd->implausible_k].name,
			 cd->p[cd->implausible_k].value, unit_str(cd->p[cd->implausible_k].unit));
	} else if (cd->edge_k >= 0) {
		snprintf(buf, n, "%s = %.4g %s sits at the edge of its range", cd->p[cd->edge_k].name,
			 cd->p[cd->edge_k].value, unit_str(cd->p[cd->edge_k].unit));
	}
}

/* --------------------------------------------------- sparse commands */

static int cmp_dbl(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

size_t hil_explain_sparse_commands(const hil_config *c, const hil_data *d, hil_explain_sparse *out)
{
	size_t n = 0;
	for (size_t i = 0; i < c->n_rx && n < HIL_EXPLAIN_MAX_SPARSE; i++) {
		const hil_rx_msg *m = &c->rx[i];
		if (m->msg->cycle_ms <= 0)
			continue;
		for (size_t j = 0; j < m->n && n < HIL_EXPLAIN_MAX_SPARSE; j++) {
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

static void sparse_say(FILE *f, const char *lead, const hil_explain_sparse *s, size_t n)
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

/* "channels": [{"port", "before", "after"}...] of a judged candidate or an effect. */
static void jchannels(FILE *f, const hil_explain_result *r, size_t n_ch, const double *before,
		      const double *after)
{
	fputs(", \"channels\": [", f);
	for (size_t ch = 0; ch < n_ch && ch < r->n_ch; ch++) {
		fputs(ch ? ", {\"port\": " : "{\"port\": ", f);
		jstr(f, r->ch[ch].port);
		fputs(", \"before\": ", f);
		jnum(f, before[ch]);
		fputs(", \"after\": ", f);
		jnum(f, after[ch]);
		fputs("}", f);
	}
	fputs("]", f);
}

void hil_explain_print_json(FILE *f, const hil_explain_result *r, const hil_data_report *rep,
			    const hil_explain_sparse *sp, size_t n_sp, const hil_explain_stamps *sn)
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
	if (r->pair_search) {   /* searched again with pairs (only then) */
		fprintf(f, ",\n \"pair_search\": {\"taken\": %s, \"first_reason\": ",
			r->pair_search == HIL_EXPLAIN_PAIRS_TAKEN ? "true" : "false");
		jstr(f, r->first_reason);
		fprintf(f, ", \"simulations_not_kept\": %zu}", r->pair_sims);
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
		if (e->n_ch)
			jchannels(f, r, e->n_ch, e->ch_before, e->ch_after);
		if (e->joint[0]) {
			fputs(", \"fitted_with\": ", f);
			jstr(f, e->joint);
		}
		if (e->refit_round > 0) {
			fprintf(f, ", \"refit_round\": %d, \"refit_gain_pct\": ", e->refit_round);
			jnum(f, e->refit_gain_pct);
		}
		if (e->edge_k >= 0) {
			fputs(", \"at_edge\": ", f);
			jstr(f, e->p[e->edge_k].name);
		}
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
			if (c->n_ch)
				jchannels(f, r, c->n_ch, c->ch_before, c->ch_after);
			if (c->refused) {
				char note[400];
				cand_note(r, c, note, sizeof note);
				fprintf(f, ", \"refused\": \"%s\", \"note\": ",
					c->refused == HIL_EXPLAIN_REFUSED_TRADES ? "trades" : "implausible");
				jstr(f, note);
			} else if (c->edge_k >= 0) {
				fputs(", \"at_edge\": ", f);
				jstr(f, c->p[c->edge_k].name);
			}
		}
		fprintf(f, ", \"accepted\": %s%s%s}", c->accepted ? "true" : "false",
			c->revisit ? ", \"revisit\": true" : "", c->pair ? ", \"pair\": true" : "");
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

void hil_explain_print_summary(FILE *f, const hil_config *c, const hil_explain_result *r,
			       const hil_explain_sparse *sp, size_t n_sp, double alpha)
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
			char note[400];
			cand_note(r, cd, note, sizeof note);
			if (note[0])
				fprintf(f, "\n           %s", note);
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
		if (e->joint[0])
			fprintf(f, "    fitted jointly with %s: the figures are the pair's (neither alone was "
				   "enough)\n", e->joint);
		if (e->refit_round > 0)
			fprintf(f, "    fitted again in round %d with more of its parameters (held-out error -%.1f %%)\n",
				e->refit_round, e->refit_gain_pct);
		if (e->edge_k >= 0)
			fprintf(f, "    note: %s sits at the edge of its range\n", e->p[e->edge_k].name);
		if (e->n_ch) {   /* what it did to each channel (all the data, x noise) */
			fputs("    channels (x noise, before -> after):", f);
			for (size_t ch = 0; ch < e->n_ch && ch < r->n_ch; ch++)
				fprintf(f, "%s %s %.2f -> %.2f", ch && ch % 4 == 0 ? "\n     " : "", r->ch[ch].port,
					e->ch_before[ch], e->ch_after[ch]);
			fputc('\n', f);
		}
	}
	if (r->screen_s > 0) {
		fprintf(f, "screened on the first %g s (%zu simulations in %.1f s): ", r->screen_s, r->screen_sims,
			r->screen_seconds);
		for (size_t i = 0; i < r->n_screened; i++)
			fprintf(f, "%s%s", i ? ", " : "", r->screened[i]);
		fprintf(f, "%s; %zu confirmed on the whole record\n", r->n_screened ? "" : "no term",
			r->n_confirmed);
	}
	if (r->pair_search == HIL_EXPLAIN_PAIRS_TAKEN)
		fprintf(f, "searched again with pairs: term by term, %s; with pairs every channel is within half "
			   "its limit's margin (%zu simulations of the first search)\n", r->first_reason, r->pair_sims);
	else if (r->pair_search)
		fprintf(f, "searched again with pairs: no pair brought every channel within half its limit's "
			   "margin; the answer above is the search term by term (%zu simulations with pairs)\n",
			r->pair_sims);
	fprintf(f, "%zu simulations in %.1f s%s\n", r->n_sims, r->seconds,
		r->screen_s > 0 ? " on the whole record" : "");
}

/* ------------------------------------------------- extended config */

int hil_explain_write_config(const char *out, const hil_config *c, const hil_explain_result *r)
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

size_t hil_explain_plot_channels(const hil_explain_result *r, size_t *order, size_t max)
{
	size_t all[128], n = r->n_ch < 128 ? r->n_ch : 128;
	for (size_t i = 0; i < n; i++)
		all[i] = i;
	qsort_r(all, n, sizeof all[0], cmp_ratio, (void *)r);
	if (n > max)
		n = max;
	memcpy(order, all, n * sizeof *order);
	return n;
}

int hil_explain_write_report(const char *dir, const hil_config *c, const char *data,
			     const hil_explain_result *r, double alpha, const hil_explain_sparse *sp,
			     size_t n_sp)
{
	if (mkdir(dir, 0777) && errno != EEXIST)
		return -errno;
	char path[PATH_MAX];
	snprintf(path, sizeof path, "%s/extended.yaml", dir);
	int rc = hil_explain_write_config(path, c, r);
	if (rc)
		return rc;
	snprintf(path, sizeof path, "%s/report.md", dir);
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	fprintf(f, "# What the model gets wrong: %s\n\n", data);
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
		big_say(f, "**Not accepted:** ", r, alpha);
		fputc('\n', f);
	}
	if (r->n_eff) {
		fputs("| effect | parameter | fitted | sd | held-out RMS before | after | error removed | p |\n"
		      "|---|---|---|---|---|---|---|---|\n", f);
		for (size_t i = 0; i < r->n_eff; i++) {
			const hil_explain_effect *e = &r->eff[i];
			for (size_t k = 0; k < e->n_params; k++)
				fprintf(f, "| %s%s%s%s | %s | %.5g %s | %.2g | %.3f | %.3f | %.1f %% | %.2g |\n",
					k ? "" : e->term, !k && e->joint[0] ? " (jointly with " : "",
					k ? "" : e->joint, !k && e->joint[0] ? ")" : "", e->p[k].name, e->p[k].value, unit_str(e->p[k].unit), e->p[k].sd,
					e->rms_before, e->rms_after, e->gain_pct, e->p_value);
		}
		for (size_t i = 0; i < r->n_eff; i++)
			if (r->eff[i].joint[0] && strcmp(r->eff[i].term, r->eff[i].joint) < 0)
				fprintf(f, "\n%s and %s were fitted jointly, as a pair: neither alone was enough; "
					   "the held-out figures are the pair's.\n", r->eff[i].term, r->eff[i].joint);
		fputs("\nRMS in units of the sensor noise, on the blocks each fit did not see.\n"
		      "The extended config is `extended.yaml`.\n\n", f);
	}
	fputs("## Candidates\n\n| round | term | score | fitted | held-out gain | p | accepted | note |\n"
	      "|---|---|---|---|---|---|---|---|\n", f);
	for (size_t i = 0; i < r->n_cand; i++) {
		const hil_explain_cand *cd = &r->cand[i];
		char note[400] = "";
		if (cd->fitted)
			cand_note(r, cd, note, sizeof note);
		if (cd->fitted)
			fprintf(f, "| %d | %s | %.1f | yes | %.1f %% | %.2g | %s | %s |\n", cd->round, cd->term,
				cd->score, 100 * cd->gain, cd->p_value, cd->accepted ? "yes" : "no", note);
		else
			fprintf(f, "| %d | %s | %.1f | no | | | | |\n", cd->round, cd->term, cd->score);
	}
	/* each accepted term channel by channel: where it helps, where it costs */
	for (size_t i = 0; i < r->n_eff; i++) {
		const hil_explain_effect *e = &r->eff[i];
		if (!e->n_ch)
			continue;
		fprintf(f, "\n### %s channel by channel\n\n| channel | before | after | limit |\n|---|---|---|---|\n",
			e->term);
		for (size_t ch = 0; ch < e->n_ch && ch < r->n_ch; ch++)
			fprintf(f, "| %s | %.2f | %.2f | %.2f |\n", r->ch[ch].port, e->ch_before[ch], e->ch_after[ch],
				r->ch[ch].limit);
		fputs("\nRMS in units of the sensor noise on all the data, under the model before the term "
		      "and with it; the limit is the final model's.\n", f);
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
	size_t order[HIL_EXPLAIN_PLOTS];
	size_t np = hil_explain_plot_channels(r, order, HIL_EXPLAIN_PLOTS);
	fputs("\n## Plots\n\nThe channels where the base model is furthest from the data.\n\n", f);
	for (size_t q = 0; q < np; q++) {
		const hil_explain_chan *h = &r->ch[order[q]];
		fprintf(f, "### %s (%.2f -> %.2f x noise)\n\n![fit](fit_%zu.svg)\n![residual](resid_%zu.svg)\n\n",
			h->port, h->ratio_base, h->ratio_final, q, q);
	}
	return fclose(f) ? -EIO : 0;
}
