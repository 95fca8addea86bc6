/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_run.c - acceptance and the verdict (explain.h: hil_explain_run).
 * Takes a config and a record; runs the stages (the replay and the
 * observations, the base model and its diagnosis, then rounds of scoring,
 * fitting and the block sign-flip null: a term joins the model only when
 * its held-out gain is significant; a long record screened on its first
 * seconds and what the screen accepted confirmed on the whole first); gives
 * the effects, the candidates, each channel's final ratio and the verdict.
 */
#include "explain_internal.h"

#include <errno.h>
#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* One-sided p-value of sum d_b under the sign-flip null, exactly. */
double ex_signflip_p(const double *d, size_t nb)
{
	double obs = 0;
	for (size_t b = 0; b < nb; b++)
		obs += d[b];
	size_t ge = 0, total = (size_t)1 << nb;
	for (size_t s = 0; s < total; s++) {
		double v = 0;
		for (size_t b = 0; b < nb; b++)
			v += (s >> b & 1) ? -d[b] : d[b];
		ge += v >= obs - 1e-12 * fabs(obs);
	}
	return (double)ge / (double)total;
}

/* ------------------------------------------------------------ engine */

const char *hil_explain_verdict_name(hil_explain_verdict v)
{
	return v == HIL_EXPLAIN_EFFECT ? "effect" : v == HIL_EXPLAIN_UNEXPLAINED ? "unexplained" : "none";
}

void hil_explain_opts_default(hil_explain_opts *o)
{
	*o = (hil_explain_opts){
		.analysis_hz = 100,
		.n_blocks = 16,
		.alpha = 0.01,
		.min_gain = 0.005,
		.unexplained = 0,
		.settled = 1.2,
		.min_score = 40,
		.top_k = 3,
		.initial_state = 1,
		.restart_s = -1,
		.max_effects = 3,
		.threads = 2,
		.screen_s = 5,
	};
}

static void progress(const hil_explain_opts *o, const char *fmt, const char *a, double v)
{
	if (o->progress) {
		fprintf(o->progress, fmt, a, v);
		fflush(o->progress);
	}
}

/* The screen of a long record: the whole analysis on its first screen_s
 * seconds (NULL when it failed); r notes the window and its cost. */
static hil_explain_result *screen(const hil_config *c, const hil_data *d, const hil_explain_opts *o,
				  hil_explain_result *r)
{
	hil_explain_opts so = *o;
	so.screen_s = 0, so.duration_s = o->screen_s, so.progress = NULL;
	so.no_pairs = 1;   /* its terms are confirmed one by one: a pair's members alone would fail */
	hil_explain_result *pre = calloc(1, sizeof *pre);
	char err[256];
	if (o->progress)
		fprintf(o->progress, "explain: screening the first %g s of %.1f s\n", o->screen_s, r->span_s);
	if (!pre || hil_explain_run(c, d, &so, pre, err, sizeof err)) {
		free(pre);
		if (o->progress)
			fprintf(o->progress, "explain: the screen failed: the record is searched whole\n");
		return NULL;
	}
	r->screen_s = o->screen_s, r->screen_sims = pre->n_sims, r->screen_seconds = pre->seconds;
	for (size_t i = 0; i < pre->n_eff && r->n_screened < HIL_EXPLAIN_MAX_EFFECTS; i++)
		snprintf(r->screened[r->n_screened++], sizeof r->screened[0], "%s", pre->eff[i].term);
	if (o->progress) {
		fprintf(o->progress, "explain: the first %g s: %s", o->screen_s,
			pre->n_eff ? "" : "no term accepted");
		for (size_t i = 0; i < pre->n_eff; i++)
			fprintf(o->progress, "%s%s", i ? ", " : "", pre->eff[i].term);
		fprintf(o->progress, " (%zu simulations in %.1f s)\n", pre->n_sims, pre->seconds);
	}
	return pre;
}

/* The model with these fitted values: the hidden state fitted again, the
 * new model's own impacts left out (compared from here on without them),
 * predc simulated.  0, or -1 when the model failed. */
static int model_take(ctx *x, const hil_config *c, model *cur, const hil_explain_param *p, size_t np,
		      hil_explain_result *r, const hil_explain_opts *o, double *pred0, double *predc)
{
	for (size_t k = 0; k < np; k++)
		ex_model_set(cur, p[k].name, p[k].value);
	if (x->n_init && c->ops->hidden_state && c->ops->set_hidden)
		ex_fit_hidden(x, cur, r, o, 1);
	ex_leave_out_impacts(x, cur, 1, r, pred0);
	r->n_obs = x->n_obs;
	return ex_simulate(x, cur, predc) ? -1 : 0;
}

/* A new effect of term d from its accepted candidate cd: d's parameters of
 * cd (all of them for a term alone; of a pair, those named D.), the held-out
 * figures and channels cd's; joint names the pair's other term. */
static hil_explain_effect *effect_add(hil_explain_result *r, const hil_explain_cand *cd, const plant_ext_desc *d,
				      const char *joint)
{
	hil_explain_effect *e = &r->eff[r->n_eff++];
	memset(e, 0, sizeof *e);
	snprintf(e->term, sizeof e->term, "%s", d->name);
	snprintf(e->doc, sizeof e->doc, "%s", d->doc);
	snprintf(e->joint, sizeof e->joint, "%s", joint ? joint : "");
	size_t ln = strlen(d->name);
	e->edge_k = -1;
	for (size_t k = 0; k < cd->n_params && e->n_params < HIL_EXPLAIN_MAX_PARAMS; k++) {
		if (joint && (strncmp(cd->p[k].name, d->name, ln) || cd->p[k].name[ln] != '.'))
			continue;
		if (cd->edge_k == (int)k)
			e->edge_k = (int)e->n_params;
		e->p[e->n_params++] = cd->p[k];
	}
	e->rms_before = sqrt(cd->sse_base / (double)r->n_obs);
	e->rms_after = sqrt(cd->sse_ext / (double)r->n_obs);
	e->gain_pct = 100 * cd->gain;
	e->p_value = cd->p_value;
	e->n_ch = cd->n_ch;
	memcpy(e->ch_before, cd->ch_before, sizeof e->ch_before);
	memcpy(e->ch_after, cd->ch_after, sizeof e->ch_after);
	return e;
}

/* A significant candidate that leaves some channel past its limit (as
 * judged channel by channel against cr). */
static int leaves_off(const hil_explain_cand *cd, const chref *cr)
{
	for (size_t ch = 0; ch < cd->n_ch && ch < cr->n_ch; ch++)
		if (cd->ch_after[ch] > cr->lim[ch])
			return 1;
	return 0;
}

/* A round's scores and fits on the whole record.  The second search
 * retraces the first until it takes a pair (everything is deterministic):
 * up to there each round's singles are the first search's, taken from
 * here instead of simulated again; only the pairs are new.  It tries pairs
 * in round 1 alone and ends there when it takes none: one round kept. */
#define MEMO_ROUNDS 1
typedef struct rmemo {
	int have;
	size_t nc, nj;                 /* the round's candidates alone; fits */
	term scored[HIL_EXPLAIN_MAX_CANDS], terms[HIL_EXPLAIN_MAX_CANDS];   /* as scored; as fitted */
	hil_explain_cand cand[HIL_EXPLAIN_MAX_CANDS];
	double z[HIL_EXPLAIN_MAX_CANDS][HIL_EXPLAIN_MAX_PARAMS], sdz[HIL_EXPLAIN_MAX_CANDS][HIL_EXPLAIN_MAX_PARAMS];
	double bse[HIL_EXPLAIN_MAX_CANDS][MAX_BLOCKS];
} rmemo;

/* One search: the rounds, term by term, and with pairs (below) where pairs;
 * mm (MEMO_ROUNDS of them, or NULL) keeps the rounds (the first search) or
 * gives them (the second, until it takes a pair). */
static int search(const hil_config *c, const hil_data *d, const hil_explain_opts *oin, int pairs,
		  rmemo *mm, hil_explain_result *r, char *err, size_t errn)
{
	hil_explain_opts o;
	if (oin)
		o = *oin;
	else
		hil_explain_opts_default(&o);
	double t_start = ex_now_s();
	memset(r, 0, sizeof *r);
	gsl_set_error_handler_off();   /* every GSL status is checked here: never abort */
	if (o.n_blocks < 4 || o.n_blocks > MAX_BLOCKS || o.n_blocks % 2) {
		snprintf(err, errn, "blocks: %d: expected an even number from 4 to %d", o.n_blocks, MAX_BLOCKS);
		return -EINVAL;
	}
	if (!c->ops->noise_sd || c->ops->n_out > 128 || c->ops->n_in > 128) {
		snprintf(err, errn, "plant %s declares no measurement noise", c->ops->name);
		return -EINVAL;
	}
	ctx x;
	ex_ctx_init(&x, c, &o);
	int rc = ex_replay_setup(&x, d, &o, r, err, errn);
	double *pred0 = NULL, *predc = NULL, *r0 = NULL;
	hil_explain_result *pre = NULL;   /* a long record's screen */
	size_t n_conf = 0;                /* its effects tried here */
	if (rc)
		goto out;
	r->t0_s = x.t0, r->dt_s = x.dt, r->n_ticks = x.n_ticks, r->span_s = (double)x.n_ticks * x.dt;
	if ((rc = ex_observe(&x, d, &o, r, err, errn)))
		goto out;
	{
		model base = {0};
		ex_leave_out_impacts(&x, &base, 1, r, NULL);   /* a failing base model is reported below */
	}
	r->n_obs = x.n_obs;
	progress(&o, "explain: %s", "", 0);
	if (o.progress)
		fprintf(o.progress, "%zu samples on %zu channels, %.1f s at %.0f Hz\n", x.n_obs, r->n_ch,
			r->span_s, c->rate_hz);
	rc = -ENOMEM;
	pred0 = malloc(x.n_obs * sizeof *pred0), predc = malloc(x.n_obs * sizeof *predc);
	r0 = malloc(x.n_obs * sizeof *r0);
	if (!pred0 || !predc || !r0)
		goto out;
	model cur = {0};
	if (x.closed && o.progress)
		fprintf(o.progress, "explain: commands missing on %zu input ports (%zu port-ticks): "
			"the loop closed through %s\n", r->n_ports_filled, r->n_missing, r->ctrl_name);
	if (x.closed && ex_loop_floor(&x, r)) {
		snprintf(err, errn, "the base model failed in closed loop with the plant's noise on");
		rc = -EINVAL;
		goto out;
	}
	if (x.n_init && c->ops->hidden_state && c->ops->set_hidden)
		ex_fit_hidden(&x, &cur, r, &o, 0);
	if (ex_simulate_u(&x, &cur, pred0, x.ub)) {
		snprintf(err, errn, "the base model failed on the recorded commands");
		rc = -EINVAL;
		goto out;
	}
	memcpy(predc, pred0, x.n_obs * sizeof *predc);
	ex_diagnose(&x, r, pred0);
	const plant_ext_desc *tab[HIL_EXPLAIN_MAX_CANDS];
	size_t nt = ex_table(&x, &o, tab);
	int used[HIL_EXPLAIN_MAX_CANDS] = {0};
	int n_refit = 0;   /* accepted terms fitted again (a round each, at most two) */
	int diverged = 0;  /* a pair taken: the rounds from here are this search's own */
	term terms[HIL_EXPLAIN_MAX_CANDS];
	for (int round = 1; round <= o.max_effects + n_refit && r->n_eff < HIL_EXPLAIN_MAX_EFFECTS; round++) {
		double ss_cur = ex_resid(&x, predc, r0, NULL);
		double bse_base[MAX_BLOCKS];
		ex_block_sse(&x, predc, bse_base);
		double rho = ex_lag1(r0, x.n_obs);
		double infl = rho > 0 ? (1 + rho) / (1 - rho) : 1;
		/* the current model's channels: each significant candidate is
		 * judged against them channel by channel */
		chref cr;
		cr.n_ch = r->n_ch;
		ex_per_channel(&x, predc, cr.ss, cr.cnt, r->n_ch);
		{   /* every channel at its noise: nothing (left) to explain; in round 1
		     * the base model already fits, and a term that would still pass
		     * the null there is the null's own alpha, not an effect */
			double rat[128], *lim = cr.lim;
			ex_channel_limits(&x, predc, r->n_ch, o.unexplained, rat, lim);
			int settled = 1;
			for (size_t ch = 0; ch < r->n_ch; ch++)
				settled &= rat[ch] <= fmin(lim[ch], o.settled);
			if (settled) {
				if (o.progress)
					fprintf(o.progress, "explain: round %d: every channel at its noise%s: done\n", round,
						round == 1 ? " under the base model" : "");
				break;
			}
		}
		int best = -1;
		double best_gain = 0, best_z[HIL_EXPLAIN_MAX_PARAMS], best_sd[HIL_EXPLAIN_MAX_PARAMS];
		size_t best_cand = 0, best_j = 0;
		/* a long record: its first screen_s seconds analysed first, and what
		 * that accepted confirmed here, one term a round, before any term is
		 * scored on the whole record */
		if (round == 1 && o.screen_s > 0 && r->span_s > 2 * o.screen_s)
			pre = screen(c, d, &o, r);
		while (best < 0 && pre && n_conf < pre->n_eff && r->n_cand < HIL_EXPLAIN_MAX_CANDS) {
			const hil_explain_effect *se = &pre->eff[n_conf++];
			size_t i = 0;
			while (i < nt && (used[i] || strcmp(tab[i]->name, se->term)))
				i++;
			if (i == nt)
				continue;
			term *t = &terms[i];
			memset(t, 0, sizeof *t);
			t->d = tab[i], t->confirm = 1;
			for (size_t k = 0; k < se->n_params && t->np < HIL_EXPLAIN_MAX_PARAMS; k++)
				for (size_t q = 0; q < tab[i]->n_params; q++) {
					char nb[96];
					ex_pname(tab[i], q, nb, sizeof nb);
					if (strcmp(nb, se->p[k].name))
						continue;
					t->pi[t->np] = (int)q;
					t->value0[t->np] = ex_current(&x, &cur, nb, tab[i]->params[q].neutral);
					t->start[t->np++] = se->p[k].value;
				}
			for (size_t a = 0; a < pre->n_cand; a++)
				if (pre->cand[a].accepted && !strcmp(pre->cand[a].term, se->term))
					t->score = pre->cand[a].score;
			if (!t->np)
				continue;
			if (o.progress)
				fprintf(o.progress, "explain: round %d: confirming %s (the first %g s' fit) on the "
						    "whole record\n", round, se->term, o.screen_s);
			hil_explain_cand *cd = &r->cand[r->n_cand++];
			double z[HIL_EXPLAIN_MAX_PARAMS], sdz[HIL_EXPLAIN_MAX_PARAMS];
			ex_fit_candidate(&x, &cur, t, infl, bse_base, &cr, round, &o, cd, z, sdz, NULL);
			if (cd->p_value < o.alpha && cd->gain > o.min_gain && !cd->refused) {
				best = (int)i, best_gain = cd->gain, best_cand = r->n_cand - 1;
				memcpy(best_z, z, sizeof z);
				memcpy(best_sd, sdz, sizeof sdz);
				r->n_confirmed++;
			} else {
				n_conf = pre->n_eff;   /* the record is searched whole from here */
				if (o.progress)
					fprintf(o.progress, "explain: round %d: %s not confirmed (held-out gain %.1f %%, "
							    "p = %.2g%s%s): the whole record is searched\n",
						round, se->term, 100 * cd->gain, cd->p_value, cd->refused ? ", " : "",
						cd->refused ? hil_explain_refused_name(cd->refused) : "");
			}
		}
		if (best < 0) {
		/* a residual far above the noise: an effect that large may have
		 * changed the motion itself, beyond what the slopes at the model
		 * see; the scores scan each range coarsely too */
		int coarse = ss_cur > 9.0 * (double)x.n_obs;
		if (o.progress)
			fprintf(o.progress, "explain: round %d: residual RMS %.3f x noise; scoring %zu terms%s\n",
				round, sqrt(ss_cur / (double)x.n_obs), nt,
				coarse ? " (and each range coarsely: the residual is far above the noise)" : "");
		double ts0 = ex_now_s();
		size_t ns0 = x.n_sims, n_cand0 = r->n_cand;
		rmemo *m = mm && round <= MEMO_ROUNDS ? &mm[round - 1] : NULL;
		int memo_in = pairs && m && m->have && !diverged;
		if (memo_in)
			memcpy(terms, m->scored, sizeof terms);
		else
			ex_score_all(&x, &cur, r0, tab, nt, used, terms, o.min_score / 4, coarse);
		if (!pairs && m)
			memcpy(m->scored, terms, sizeof terms);
		if (o.progress)
			fprintf(o.progress, "explain: round %d: scored: %zu simulations in %.1f s%s\n", round,
				x.n_sims - ns0, ex_now_s() - ts0, memo_in ? " (the first search's)" : "");
		/* rank: score, then name (so the table's order never decides a tie) */
		size_t idx[HIL_EXPLAIN_MAX_CANDS], ni = 0;
		for (size_t i = 0; i < nt; i++)
			if (!used[i] || (terms[i].revisit && n_refit < 2))
				idx[ni++] = i;
		for (size_t a = 1; a < ni; a++)
			for (size_t b = a; b > 0; b--) {
				const term *p = &terms[idx[b - 1]], *q = &terms[idx[b]];
				if (q->score > p->score || (q->score == p->score && strcmp(q->d->name, p->d->name) < 0)) {
					size_t s = idx[b];
					idx[b] = idx[b - 1], idx[b - 1] = s;
				}
			}
		/* the top candidates' fits are independent of one another: they run
		 * side by side (their simulations share the context's slots), and
		 * are then compared in the ranking's order */
		fitjob jobs[HIL_EXPLAIN_MAX_CANDS];
		size_t nj = 0;
		for (size_t a = 0; a < ni && r->n_cand < HIL_EXPLAIN_MAX_CANDS; a++) {
			term *t = &terms[idx[a]];
			hil_explain_cand *cd = &r->cand[r->n_cand++];
			snprintf(cd->term, sizeof cd->term, "%s", t->d->name);
			cd->round = round, cd->score = t->score, cd->p_value = 1, cd->revisit = used[idx[a]];
			/* an accepted term revisited is fitted beside the top ones: its
			 * score is what is left of its own misfit, small beside a new
			 * term's, and a joint fit may still take it to the noise */
			if (((int)a >= o.top_k && !(used[idx[a]] && t->revisit)) || t->score < o.min_score || !t->np)
				continue;
			if (o.progress)
				fprintf(o.progress, "explain: round %d: fitting %s (score %.0f)\n", round, t->d->name,
					t->score);
			jobs[nj++] = (fitjob){.x = &x, .cur = &cur, .t = t, .infl = infl, .bse_base = bse_base,
					      .cr = &cr, .round = round, .o = &o, .cd = cd, .term_i = idx[a],
					      .cand_i = r->n_cand - 1};
		}
		double tj0 = ex_now_s();
		size_t nj0 = x.n_sims;
		/* the same candidates, ranked alike, and as many fitted */
		memo_in = memo_in && m->nj == nj && m->nc == r->n_cand - n_cand0;
		for (size_t i = 0; memo_in && i < m->nc; i++)
			memo_in = !strcmp(r->cand[n_cand0 + i].term, m->cand[i].term) &&
				  r->cand[n_cand0 + i].score == m->cand[i].score;
		if (memo_in) {
			memcpy(terms, m->terms, sizeof terms);   /* as fitted (a dead parameter's refit) */
			for (size_t j = 0; j < nj; j++) {
				memcpy(jobs[j].z, m->z[j], sizeof jobs[j].z);
				memcpy(jobs[j].sdz, m->sdz[j], sizeof jobs[j].sdz);
				memcpy(jobs[j].bse, m->bse[j], sizeof jobs[j].bse);
			}
			memcpy(&r->cand[n_cand0], m->cand, m->nc * sizeof r->cand[0]);
		} else {
			ex_run_fits(jobs, nj);
		}
		if (!pairs && m) {   /* kept for the second search */
			m->have = 1, m->nc = r->n_cand - n_cand0, m->nj = nj;
			memcpy(m->terms, terms, sizeof terms);
			memcpy(m->cand, &r->cand[n_cand0], m->nc * sizeof r->cand[0]);
			for (size_t j = 0; j < nj; j++) {
				memcpy(m->z[j], jobs[j].z, sizeof jobs[j].z);
				memcpy(m->sdz[j], jobs[j].sdz, sizeof jobs[j].sdz);
				memcpy(m->bse[j], jobs[j].bse, sizeof jobs[j].bse);
			}
		}
		if (o.progress && nj)
			fprintf(o.progress, "explain: round %d: %zu candidate(s) fitted side by side: %zu simulations in "
					    "%.1f s%s\n", round, nj, x.n_sims - nj0, ex_now_s() - tj0,
				memo_in ? " (the first search's fits)" : "");
		for (size_t j = 0; j < nj; j++) {
			const hil_explain_cand *cd = jobs[j].cd;
			if (cd->refused && o.progress)
				fprintf(o.progress, "explain: round %d: %s refused: %s (held-out gain %.1f %%, p = %.2g)\n",
					round, cd->term, hil_explain_refused_name(cd->refused), 100 * cd->gain,
					cd->p_value);
			if (cd->p_value < o.alpha && cd->gain > o.min_gain && cd->gain > best_gain && !cd->refused) {
				best = (int)jobs[j].term_i, best_gain = cd->gain, best_cand = jobs[j].cand_i;
				best_j = j;
				memcpy(best_z, jobs[j].z, sizeof best_z);
				memcpy(best_sd, jobs[j].sdz, sizeof best_sd);
			}
		}
		/* pairs: two effects on one channel (the fish's gyro reads both a
		 * bias and its added mass) leave each term alone a misfit that
		 * helps some blocks and hurts others, so neither is significant,
		 * or the wrong one wins the round.  Where no candidate was
		 * accepted, or the best leaves a channel past its limit, the
		 * round's fitted new candidates that helped (up to three, by
		 * gain; none refused, none a delay) are paired and each pair
		 * fitted jointly from its members' fits.  A pair is taken only
		 * when significant and judged as any candidate is, better than the
		 * best alone, and better than it on the held-out blocks by the
		 * sign-flip null too. */
		if (pairs && round == 1 && nj >= 2 && r->n_eff + 2 <= HIL_EXPLAIN_MAX_EFFECTS &&
		    (best < 0 || leaves_off(&r->cand[best_cand], &cr))) {
			size_t mem[3], nm = 0;
			for (size_t j = 0; j < nj; j++) {
				const hil_explain_cand *cj = jobs[j].cd;
				int lattice = 0;   /* a delay is fitted on its tick lattice, not by slopes */
				for (size_t k = 0; k < jobs[j].t->np; k++)
					lattice |= ex_tpar(jobs[j].t, k)->smooth == PLANT_EXT_DELAY;
				if (!cj->fitted || used[jobs[j].term_i] || cj->gain <= 0 || lattice || cj->refused)
					continue;
				size_t q = nm < 3 ? nm++ : 3;
				while (q > 0 && jobs[mem[q - 1]].cd->gain < cj->gain) {
					if (q < 3)
						mem[q] = mem[q - 1];
					q--;
				}
				if (q < 3)
					mem[q] = j;
			}
			term pt[3];
			fitjob pj[3];
			size_t npr = 0, pb[3];
			for (size_t a = 0; a < nm; a++)
				for (size_t b = a + 1; b < nm && npr < 3 && r->n_cand < HIL_EXPLAIN_MAX_CANDS; b++) {
					const fitjob *ja = &jobs[mem[a]], *jb = &jobs[mem[b]];
					const term *ta = ja->t, *tb = jb->t;
					if (ta->np + tb->np > HIL_EXPLAIN_MAX_PARAMS)
						continue;
					term *t = &pt[npr];
					memset(t, 0, sizeof *t);
					t->d = ta->d, t->d2 = tb->d, t->n1 = ta->np;
					for (size_t k = 0; k < ta->np; k++) {
						t->pi[t->np] = ta->pi[k], t->value0[t->np] = ta->value0[k];
						t->start[t->np++] = ja->cd->p[k].value;
					}
					for (size_t k = 0; k < tb->np; k++) {
						t->pi[t->np] = tb->pi[k], t->value0[t->np] = tb->value0[k];
						t->start[t->np++] = jb->cd->p[k].value;
					}
					t->score = ta->score + tb->score;
					hil_explain_cand *cd = &r->cand[r->n_cand++];
					ex_tname(t, cd->term, sizeof cd->term);
					cd->round = round, cd->score = t->score, cd->p_value = 1, cd->pair = 1;
					if (o.progress)
						fprintf(o.progress, "explain: round %d: fitting %s jointly (%s)\n", round,
							cd->term, best < 0 ? "no term alone is significant"
									   : "the best alone leaves a channel off its noise");
					pj[npr] = (fitjob){.x = &x, .cur = &cur, .t = t, .infl = infl, .bse_base = bse_base,
							   .cr = &cr, .round = round, .o = &o, .cd = cd, .term_i = ja->term_i,
							   .cand_i = r->n_cand - 1};
					pb[npr++] = jb->term_i;
				}
			ex_run_fits(pj, npr);
			int bp = -1;
			for (size_t q = 0; q < npr; q++) {
				const hil_explain_cand *cq = pj[q].cd;
				if (!(cq->p_value < o.alpha && cq->gain > o.min_gain && !cq->refused && cq->gain > best_gain))
					continue;
				if (best >= 0) {   /* better than the best alone, block by block */
					double dl[MAX_BLOCKS];
					for (size_t b = 0; b < x.n_blocks; b++)
						dl[b] = jobs[best_j].bse[b] - pj[q].bse[b];
					if (ex_signflip_p(dl, x.n_blocks) >= o.alpha)
						continue;
				}
				if (bp < 0 || cq->gain > pj[bp].cd->gain)
					bp = (int)q;
			}
			if (bp >= 0) {
				hil_explain_cand *cq = pj[bp].cd;
				cq->accepted = 1;
				diverged = 1;
				used[pj[bp].term_i] = used[pb[bp]] = 1;
				r->n_obs = x.n_obs;
				effect_add(r, cq, pt[bp].d, pt[bp].d2->name);
				effect_add(r, cq, pt[bp].d2, pt[bp].d->name);
				if (model_take(&x, c, &cur, cq->p, cq->n_params, r, &o, pred0, predc))
					break;
				if (o.progress)
					fprintf(o.progress, "explain: round %d: accepted %s and %s jointly (held-out error "
							    "-%.1f %%, p = %.2g)\n",
						round, pt[bp].d->name, pt[bp].d2->name, 100 * cq->gain, cq->p_value);
				continue;
			}
		}
		}
		/* pairs are tried in round 1, from the base model, where two
		 * effects on one channel hide each other; none taken there, this
		 * search would only retrace the first: it ends */
		if (pairs && !diverged) {
			rc = 1;
			goto out;
		}
		if (best < 0)
			break;
		hil_explain_cand *cd = &r->cand[best_cand];
		cd->accepted = 1;
		if (used[best]) {
			/* an accepted term fitted again with more of its parameters: its
			 * effect takes the joint fit's values (its held-out figures stay
			 * those of its acceptance; the refit's gain is noted) */
			hil_explain_effect *e = NULL;
			for (size_t i = 0; i < r->n_eff; i++)
				if (!strcmp(r->eff[i].term, cd->term))
					e = &r->eff[i];
			n_refit++;
			if (e) {
				for (size_t k = 0; k < cd->n_params; k++) {
					size_t q = 0;
					while (q < e->n_params && strcmp(e->p[q].name, cd->p[k].name))
						q++;
					if (q == e->n_params && e->n_params < HIL_EXPLAIN_MAX_PARAMS)
						e->n_params++;
					if (q < e->n_params)
						e->p[q] = cd->p[k];
				}
				e->refit_round = round, e->refit_gain_pct = 100 * cd->gain;
				if (cd->n_ch && e->n_ch == cd->n_ch)   /* each channel after it, as it now stands */
					memcpy(e->ch_after, cd->ch_after, sizeof e->ch_after);
			}
			if (model_take(&x, c, &cur, cd->p, cd->n_params, r, &o, pred0, predc))
				break;
			if (o.progress)
				fprintf(o.progress, "explain: round %d: %s fitted again with more of its parameters "
						    "(held-out error -%.1f %%, p = %.2g)\n",
					round, cd->term, 100 * cd->gain, cd->p_value);
			continue;
		}
		used[best] = 1;
		r->n_obs = x.n_obs;
		hil_explain_effect *e = effect_add(r, cd, terms[best].d, NULL);
		if (model_take(&x, c, &cur, e->p, e->n_params, r, &o, pred0, predc))
			break;
		if (o.progress)
			fprintf(o.progress, "explain: round %d: accepted %s (held-out error -%.1f %%, p = %.2g)\n",
				round, e->term, e->gain_pct, e->p_value);
	}
	/* the verdict: is every channel back at its noise? */
	double ssb[128], ssf[128];
	size_t cnt[128];
	ex_per_channel(&x, pred0, ssb, cnt, r->n_ch);
	ex_per_channel(&x, predc, ssf, cnt, r->n_ch);
	double worst = 0, allb = 0, allf = 0, rat[128], lim[128];
	size_t worst_c = 0;
	ex_channel_limits(&x, predc, r->n_ch, o.unexplained, rat, lim);
	for (size_t ch = 0; ch < r->n_ch; ch++) {
		hil_explain_chan *h = &r->ch[ch];
		h->ratio_base = cnt[ch] ? sqrt(ssb[ch] / (double)cnt[ch]) : 0;
		h->ratio_final = cnt[ch] ? sqrt(ssf[ch] / (double)cnt[ch]) : 0;
		h->limit = lim[ch];
		h->rms_base = h->ratio_base * h->sigma, h->rms_final = h->ratio_final * h->sigma;
		allb += ssb[ch], allf += ssf[ch];
		if (h->ratio_final / h->limit > worst)
			worst = h->ratio_final / h->limit, worst_c = ch;
	}
	r->rms_base = sqrt(allb / (double)x.n_obs), r->rms_final = sqrt(allf / (double)x.n_obs);
	if (worst > 1) {
		const hil_explain_chan *h = &r->ch[worst_c];
		r->verdict = HIL_EXPLAIN_UNEXPLAINED;
		/* the refused candidate that would have removed most: said, so that
		 * "unexplained" is not read as "nothing came near" */
		const hil_explain_cand *rf = NULL;
		for (size_t i = 0; i < r->n_cand; i++)
			if (r->cand[i].refused && (!rf || r->cand[i].gain > rf->gain))
				rf = &r->cand[i];
		char why[160] = "";
		if (rf)
			snprintf(why, sizeof why, "; %s would remove %.0f %% of the error but was refused: %s", rf->term,
				 100 * rf->gain, hil_explain_refused_name(rf->refused));
		snprintf(r->reason, sizeof r->reason,
			 "%s stays at %.2f x its noise after %s (its limit %.2f)%s", h->port, h->ratio_final,
			 r->n_eff ? "the accepted terms"
				  : o.max_effects < 1 ? "the base model (no term searched for: at most 0 terms)"
				  : rf ? "the base model (no term of the library fits within its limits)"
				       : "the base model (no term of the library fits)",
			 h->limit, why);
	} else if (r->n_eff) {
		r->verdict = HIL_EXPLAIN_EFFECT;
		snprintf(r->reason, sizeof r->reason, "every channel back within its noise limit with %zu term(s)",
			 r->n_eff);
	} else {
		r->verdict = HIL_EXPLAIN_NONE;
		snprintf(r->reason, sizeof r->reason, "%s",
			 r->n_cand ? "no term's held-out gain is significant and every channel is within its noise limit"
				   : "the base model leaves every channel at its noise: nothing to explain");
	}
	/* the series for plots */
	r->t_s = malloc(x.n_obs * sizeof *r->t_s), r->meas = malloc(x.n_obs * sizeof *r->meas);
	r->base = malloc(x.n_obs * sizeof *r->base), r->final = malloc(x.n_obs * sizeof *r->final);
	if (!r->t_s || !r->meas || !r->base || !r->final)
		goto out;
	size_t off = 0;
	for (size_t ch = 0; ch < r->n_ch; ch++) {
		r->ch[ch].off = off;
		for (size_t i = 0; i < x.n_obs; i++) {
			if (x.chan[i] != ch)
				continue;
			r->t_s[off] = x.t0 + x.tick[i] * x.dt, r->meas[off] = x.y[i];
			r->base[off] = pred0[i], r->final[off] = predc[i];
			off++;
		}
	}
	rc = 0;
out:
	r->n_sims = x.n_sims;
	r->seconds = ex_now_s() - t_start;
	if (pre) {
		hil_explain_free(pre);
		free(pre);
	}
	free(pred0), free(predc), free(r0);
	ex_ctx_free(&x);
	if (rc)
		hil_explain_free(r);
	return rc;
}

/* The search term by term; where it leaves a channel past its limit, the
 * search again with pairs, kept only when that one brings every channel
 * within its limit. */
int hil_explain_run(const hil_config *c, const hil_data *d, const hil_explain_opts *oin,
		    hil_explain_result *r, char *err, size_t errn)
{
	hil_explain_opts o;
	if (oin)
		o = *oin;
	else
		hil_explain_opts_default(&o);
	if (o.max_effects < 2)   /* a pair is two terms */
		o.no_pairs = 1;
	rmemo *m = o.no_pairs ? NULL : calloc(MEMO_ROUNDS, sizeof *m);
	int rc = search(c, d, &o, 0, m, r, err, errn);
	if (rc || o.no_pairs || r->verdict != HIL_EXPLAIN_UNEXPLAINED) {
		free(m);
		return rc;
	}
	hil_explain_result *r2 = calloc(1, sizeof *r2);
	char err2[256];
	if (!r2) {
		free(m);
		r->pair_search = HIL_EXPLAIN_PAIRS_KEPT_FIRST;
		snprintf(r->first_reason, sizeof r->first_reason, "%s", r->reason);
		return 0;
	}
	if (o.progress)
		fprintf(o.progress, "explain: %s: searched again, pairs of candidates fitted jointly where no "
				    "term alone is enough\n", r->reason);
	int rc2 = search(c, d, &o, 1, m, r2, err2, sizeof err2);
	free(m);
	if (rc2) {   /* the first search's answer stands, and says so */
		if (o.progress && rc2 == 1)
			fprintf(o.progress, "explain: no pair taken in round 1: the first search's answer stands\n");
		else if (o.progress)
			fprintf(o.progress, "explain: the search with pairs failed: %s\n", err2);
		r->pair_search = HIL_EXPLAIN_PAIRS_KEPT_FIRST;
		snprintf(r->first_reason, sizeof r->first_reason, "%s", r->reason);
		r->pair_sims = r2->n_sims;
		r->n_sims += r2->n_sims, r->seconds += r2->seconds;
		free(r2);
		return 0;
	}
	/* kept only where it explains the record plainly: every channel within
	 * half its limit's margin of its noise (1 + 2.5 SE, or 1.075).  The
	 * second search tries many more models (three pairs a round), and a pair
	 * can bend to an effect outside the library: a fish pushed by a yaw
	 * torque no term models was taken for a wake and a gyro bias, its gyro
	 * left at 1.15 x its noise (its limit 1.19), where the true pairs leave
	 * 0.99-1.03 x */
	int taken = r2->verdict == HIL_EXPLAIN_EFFECT;
	for (size_t ch = 0; taken && ch < r2->n_ch; ch++)
		taken = r2->ch[ch].ratio_final <= 1 + 0.5 * (r2->ch[ch].limit - 1);
	hil_explain_result *keep = taken ? r2 : r, *drop = taken ? r : r2;
	keep->pair_search = taken ? HIL_EXPLAIN_PAIRS_TAKEN : HIL_EXPLAIN_PAIRS_KEPT_FIRST;
	snprintf(keep->first_reason, sizeof keep->first_reason, "%s", r->reason);
	keep->pair_sims = drop->n_sims;
	keep->n_sims += drop->n_sims, keep->seconds += drop->seconds;
	if (o.progress)
		fprintf(o.progress, "explain: with pairs: %s (%s)%s\n", hil_explain_verdict_name(r2->verdict),
			r2->reason, taken ? ": taken"
			: r2->verdict == HIL_EXPLAIN_EFFECT ? ", but not every channel within half its limit's margin: "
							      "the first search's answer stands"
							    : ": the first search's answer stands");
	hil_explain_free(drop);
	if (taken)
		*r = *r2;
	free(r2);
	return 0;
}

void hil_explain_free(hil_explain_result *r)
{
	free(r->ch), free(r->t_s), free(r->meas), free(r->base), free(r->final);
	r->ch = NULL, r->t_s = r->meas = r->base = r->final = NULL;
	r->n_ch = 0;
}
