/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * explain_observe.c - what the record says and how the base model misses
 * it (explain_internal.h).  Takes the record and the config's plant; gives
 * the observations (each weighed channel's samples, thinned, on ticks, in
 * blocks, weighed by 1 / noise), the measured initial state, the restart
 * events of multiple shooting, the samples next to a model's impacts left
 * out, the closed loop's noise floor; and on a prediction, each channel's
 * residual diagnosed and its RMS / noise against its limit.
 */
#include "explain_internal.h"

#include <errno.h>
#include <gsl/gsl_multifit.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hil_replay.h"

/* A noisy reading's value at its first sample j: the intercept of a
 * straight line through its first samples, as many (2^k, 4 to 64, within
 * 0.1 s) as a line still fits to their noise (residual RMS at most 1.5
 * noise SDs), with n the samples taken; the sample itself (n = 1) where even
 * 4 do not (a motor current, a crank rate: they move within milliseconds). */
static double start_value(const hil_data_chan *dc, size_t j, double sigma, size_t *n_used)
{
	double best = dc->v[j];
	*n_used = 1;
	if (!(sigma > 0))
		return best;
	for (size_t w = 4; w <= 64 && j + w <= dc->n && dc->t_s[j + w - 1] - dc->t_s[j] <= 0.1; w *= 2) {
		double st = 0, sv = 0, stt = 0, stv = 0;
		size_t k;
		for (k = j; k < j + w && isfinite(dc->v[k]); k++) {
			double tt = dc->t_s[k] - dc->t_s[j];
			st += tt, sv += dc->v[k], stt += tt * tt, stv += tt * dc->v[k];
		}
		if (k < j + w)
			break;
		double n = (double)w, den = n * stt - st * st;
		if (!(den > 0))
			break;
		double b = (n * stv - st * sv) / den, a = (sv - b * st) / n, sse = 0;
		for (k = j; k < j + w; k++) {
			double e = dc->v[k] - a - b * (dc->t_s[k] - dc->t_s[j]);
			sse += e * e;
		}
		if (sqrt(sse / (n - 2)) > 1.5 * sigma)
			break;
		best = a, *n_used = w;
	}
	return best;
}

/* The noise's correlation from one sample to the next of a channel whose
 * noise SD is sigma, from the whole channel: its successive differences
 * hold 2 sigma^2 (1 - rho) of noise (and, at a tick's interval, next to
 * nothing of a slow reading's own motion), so rho = 1 - mean(dv^2) /
 * (2 sigma^2), in [0, 0.95].  Coloured noise (a filtered sensor: the
 * hidden-effect records draw rho up to 0.9) makes a line through the first
 * samples as uncertain as far fewer of them: n (1 - rho) / (1 + rho). */
static double noise_rho(const hil_data_chan *dc, double sigma)
{
	double s2 = 0;
	size_t n = 0;
	for (size_t k = 1; k < dc->n; k++)
		if (isfinite(dc->v[k]) && isfinite(dc->v[k - 1])) {
			double dv = dc->v[k] - dc->v[k - 1];
			s2 += dv * dv, n++;
		}
	if (!n || !(sigma > 0))
		return 0;
	double rho = 1 - s2 / (double)n / (2 * sigma * sigma);
	return rho > 0.95 ? 0.95 : rho > 0 ? rho : 0;
}

/* 5 SDs of a noisy reading's start value from nu samples of noise with
 * SD sigma and correlation rho (the intercept of a line through nu
 * independent samples has an SD of sigma sqrt(2 (2n - 1) / (n (n + 1)))). */
static double start_tol(double sigma, size_t nu, double rho)
{
	double n = (double)nu * (1 - rho) / (1 + rho);
	if (n < 1)
		n = 1;
	return 5 * sigma * sqrt(2 * (2 * n - 1) / (n * (n + 1)));
}

/* Which outputs some term of the library moves at the start itself, before
 * any step (a sensor's bias: the depth gauge's): a reading there that is off
 * the plant's start may be that term's effect as well as the state's, and
 * is judged as one sample against 5 noise SDs, as always. */
static void term_moved(ctx *x, const double *y0, unsigned char *moved)
{
	const hil_plant_ops *ops = x->ops;
	memset(moved, 0, ops->n_out);
	size_t nt = 0;
	const plant_ext_desc *tab = ops->extensions ? ops->extensions(&nt) : NULL;
	const char *names[HIL_MAX_PARAMS + 1];
	double vals[HIL_MAX_PARAMS + 1];
	size_t nb = x->c->n_params < HIL_MAX_PARAMS ? x->c->n_params : HIL_MAX_PARAMS;
	for (size_t i = 0; i < nb; i++)
		names[i] = x->c->param_name[i], vals[i] = x->c->param_value[i];
	for (size_t i = 0; i < nt; i++) {
		if (&tab[i] == ops->hidden_state || tab[i].noise_only)
			continue;
		for (size_t k = 0; k < tab[i].n_params; k++) {
			const plant_ext_param *pp = &tab[i].params[k];
			char nm[96];
			ex_pname(&tab[i], k, nm, sizeof nm);
			/* halfway to the farther end of its range */
			double v = pp->hi - pp->neutral > pp->neutral - pp->lo ? 0.5 * (pp->neutral + pp->hi)
									     : 0.5 * (pp->neutral + pp->lo);
			names[nb] = nm, vals[nb] = v;
			void *pl = NULL;
			char err[128];
			if (ops->create(&pl, x->c->variant[0] ? x->c->variant : NULL, x->c->seed, nb + 1, names, vals,
					err, sizeof err))
				continue;
			double y[128];
			ops->noise_off(pl);
			ops->outputs(pl, y);
			for (size_t p = 0; p < ops->n_out; p++)
				moved[p] |= !(fabs(y[p] - y0[p]) <= 1e-9 * (1 + fabs(y0[p])));
			ops->destroy(pl);
		}
	}
}

static double quantum(const hil_data_chan *dc);

/* The index of dc's first sample at the replay's first tick (within half a
 * tick of it) in *j; -1 when the channel has none there. */
static int sample_at_start(const ctx *x, const hil_data_chan *dc, size_t *j)
{
	size_t k = 0;
	while (k < dc->n && dc->t_s[k] < x->t0 - 1e-9)
		k++;
	*j = k;
	return k == dc->n || dc->t_s[k] > x->t0 + 0.5 * x->dt ? -1 : 0;
}

/* Port p's value at the record's start as the slope of its rate source's
 * first noiseless samples (hil.h): a parabola through its first 5 samples,
 * its slope at the start, or where the source is quantized (encoder counts)
 * through those within 64 ms.  A crank's angle gives the rate as it is; its
 * counts (a quantum of 1.34 mrad) to a median 0.0064 rad/s off the angle's
 * slope at a 6.3 rad/s crank, 92 starts (a line over 20 ms: 0.011; a
 * parabola over 10 ms: 0.089), where the rate's own reading, a count
 * difference over a tick (an SD of up to half a count, 0.67 rad/s), is a
 * median 0.43 rad/s off.  0, or -1: no source. */
static int rate_start(const ctx *x, const hil_data *d, const double *sd, size_t p, double *v)
{
	const hil_plant_ops *ops = x->ops;
	double scale;
	int src;
	for (size_t i = 0; (src = ops->rate_source(x->plant0, p, i, &scale)) >= 0; i++) {
		double sc, of;
		int ch = src < (int)ops->n_out && !(sd[src] > 0)
				 ? hil_replay_source(x->c, d, ops->out[src].name, 0, &sc, &of) : -1;
		if (ch < 0)
			continue;
		const hil_data_chan *dc = &d->ch[ch];
		size_t j, n = 0, n_max = quantum(dc) > 0 ? 65 : 5;
		if (sample_at_start(x, dc, &j))
			continue;
		while (j + n < dc->n && n < n_max && dc->t_s[j + n] - dc->t_s[j] <= 0.064 + 1e-9 &&
		       isfinite(dc->v[j + n]))
			n++;
		if (n < 5)
			continue;
		/* least squares v = c0 + c1 t + c2 t^2, t from the first sample (GSL) */
		gsl_matrix *X = gsl_matrix_alloc(n, 3), *cov = gsl_matrix_alloc(3, 3);
		gsl_vector *y = gsl_vector_alloc(n), *c = gsl_vector_alloc(3);
		gsl_multifit_linear_workspace *w = gsl_multifit_linear_alloc(n, 3);
		double chisq, slope = NAN;
		if (X && cov && y && c && w) {
			for (size_t k = 0; k < n; k++) {
				double t = dc->t_s[j + k] - dc->t_s[j];
				gsl_matrix_set(X, k, 0, 1), gsl_matrix_set(X, k, 1, t), gsl_matrix_set(X, k, 2, t * t);
				gsl_vector_set(y, k, dc->v[j + k]);
			}
			if (!gsl_multifit_linear(X, y, c, cov, &chisq, w))
				slope = gsl_vector_get(c, 1);   /* in the channel's units a second */
		}
		gsl_matrix_free(X), gsl_matrix_free(cov), gsl_vector_free(y), gsl_vector_free(c);
		gsl_multifit_linear_free(w);
		*v = slope * sc * scale;
		if (isfinite(*v))
			return 0;
	}
	return -1;
}

/* Where the record starts: each output port the plant can start from (its
 * own channel or a bound frame signal) whose value at the first tick differs
 * from the plant's own start by more than 5 SDs of what the record says of
 * it: a noisy reading's start value from a line through its first samples
 * (start_value: of n samples, an SD of sigma sqrt(2 (2n - 1) / (n (n + 1))),
 * about 2 sigma / sqrt(n), n made fewer by the noise's colour: start_tol),
 * a noiseless one's first sample (1e-6).  One noisy
 * sample against 5 SDs of its noise left a mid-run manta record's heading 3.9
 * SDs off for the whole replay, where no term could take it back.  A reading
 * a term moves at the start (term_moved) is judged by its first sample
 * against 5 noise SDs: set from a biased depth gauge, the initial depth would
 * hide the bias.  A record that starts where the plant starts leaves the
 * plant as it is. */
static void initial_state(ctx *x, const hil_data *d, const double *sd, hil_explain_result *r)
{
	const hil_plant_ops *ops = x->ops;
	double y0[128];
	double ys[128];
	unsigned char moved_by_term[128];
	ops->noise_off(x->plant0);
	ops->outputs(x->plant0, y0);
	memcpy(ys, y0, ops->n_out * sizeof *ys);
	term_moved(x, y0, moved_by_term);
	for (size_t p = 0; p < ops->n_out && x->n_init < HIL_EXPLAIN_MAX_INIT; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		if (ch < 0)
			continue;
		const hil_data_chan *dc = &d->ch[ch];
		size_t j;
		if (sample_at_start(x, dc, &j))
			continue;   /* no sample at the start: the plant's own start stands */
		double sigma = sd[p];
		size_t nu = 1;
		double v = (moved_by_term[p] || sc == 0 ? dc->v[j] : start_value(dc, j, sigma / fabs(sc), &nu)) * sc + of;
		double tol = sigma > 0 ? start_tol(sigma, nu, nu > 1 ? noise_rho(dc, sigma / fabs(sc)) : 0)
				       : 1e-6 * (1 + fabs(v));
		if (!(fabs(v - y0[p]) > tol) || ops->set_output(x->plant0, p, v))
			continue;
		x->init_port[x->n_init] = (uint32_t)p, x->init_v[x->n_init++] = v;
		ops->outputs(x->plant0, y0);
	}
	/* settings that cancel (a biased reading set a rate the true state then
	 * set back) leave the plant where it starts: the record starts there */
	int moved = 0;
	for (size_t p = 0; p < ops->n_out; p++)
		moved |= !(fabs(y0[p] - ys[p]) <= 1e-9 * (1 + fabs(ys[p])));
	if (!moved)
		x->n_init = 0;
	/* a record that starts elsewhere (mid-run): the plant's own start says
	 * nothing of it, so every noisy reading no term moves is set from its
	 * start value, however near the plant's (a roll 0.5 noise SDs off,
	 * unseen in the roll reading, left a lateral accelerometer a bias's
	 * worth off for the whole replay) */
	for (size_t p = 0; moved && p < ops->n_out && x->n_init < HIL_EXPLAIN_MAX_INIT; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		if (ch < 0 || !(sd[p] > 0) || moved_by_term[p] || sc == 0)
			continue;
		int done = 0;
		for (size_t i = 0; i < x->n_init && !done; i++)
			done = x->init_port[i] == (uint32_t)p;
		const hil_data_chan *dc = &d->ch[ch];
		size_t j, nu;
		if (done || sample_at_start(x, dc, &j))
			continue;
		double v = start_value(dc, j, sd[p] / fabs(sc), &nu) * sc + of;
		if (nu < 4 || ops->set_output(x->plant0, p, v))
			continue;   /* a fast reading (one sample) is left to the plant */
		x->init_port[x->n_init] = (uint32_t)p, x->init_v[x->n_init++] = v;
		ops->outputs(x->plant0, y0);
	}
	/* a rate whose reading is a count difference over one tick: from the
	 * slope of its source's first samples instead (hil.h, rate_source) */
	for (size_t p = 0; moved && ops->rate_source && p < ops->n_out; p++) {
		double v;
		if (rate_start(x, d, sd, p, &v))
			continue;
		size_t i = 0;
		while (i < x->n_init && x->init_port[i] != (uint32_t)p)
			i++;
		if (i == HIL_EXPLAIN_MAX_INIT || ops->set_output(x->plant0, p, v))
			continue;
		x->init_port[i] = (uint32_t)p, x->init_v[i] = v;
		if (i == x->n_init)
			x->n_init++;
		ops->outputs(x->plant0, y0);
	}
	r->n_init = x->n_init;
	for (size_t i = 0; i < x->n_init; i++) {
		snprintf(r->init_port[i], sizeof r->init_port[i], "%s", ops->out[x->init_port[i]].name);
		r->init_v[i] = x->init_v[i];
	}
}

/* The quantum of a channel whose values lie on a lattice (a CAN signal's
 * factor, encoder counts), in the channel's units; 0 for a reading that is
 * not quantized.  The quantum starts as the smallest step between
 * successive samples and is taken down to the common divisor of it and each
 * sample (Euclid's, to a tolerance); a lattice that collapses to the
 * tolerance is no lattice. */
static double fgcd(double a, double b, double tol)
{
	while (b > tol) {
		double t = fmod(a, b);
		a = b, b = t;
	}
	return a;
}

static double quantum(const hil_data_chan *dc)
{
	double q = INFINITY, big = 0;
	for (size_t j = 0; j < dc->n; j++) {
		if (!isfinite(dc->v[j]))
			continue;
		big = fmax(big, fabs(dc->v[j]));
		double dv = j ? fabs(dc->v[j] - dc->v[j - 1]) : 0;
		if (dv > 0 && dv < q)
			q = dv;
	}
	if (!isfinite(q))
		return 0;   /* constant: as exact as it gets */
	double tol = 1e-9 * (big + q);
	for (size_t j = 0; j < dc->n; j++) {
		if (!isfinite(dc->v[j]))
			continue;
		double r = fmod(fabs(dc->v[j]), q);
		r = fmin(r, q - r);
		if (r > tol)
			q = fgcd(q, r, tol);
		if (q < 1e3 * tol)
			return 0;
	}
	return q;
}

static int rev_cmp(const void *a, const void *b, void *arg)
{
	const uint32_t *t = arg, i = *(const uint32_t *)a, j = *(const uint32_t *)b;
	return t[i] < t[j] ? -1 : t[i] > t[j] ? 1 : (i > j) - (i < j);
}

/* Multiple shooting: every restart interval, each port the plant can be set
 * from and whose reading has no declared noise is set again from its sample
 * nearest that time, at the sample's own tick (a CAN log sends its frames on
 * ticks of their own).  A noisy reading is never used: set into a free
 * hinge, a gyro's noise, even smoothed (a local parabola over 30 ms either
 * side, which also fails at the stops), left 18 and 39 x the noise on a
 * right model's two tail gyros (robot D, restarts every 0.5 s).  A quantized
 * reading (a CAN log's hinge angles at 0.01 deg) says only which cell of its
 * lattice the state is in: set to the reading itself, a rounding at a stop
 * starts a contact the record never had, and a tail gyro was left 261 x its
 * noise; so it is applied as a bound: the model is moved only when it has
 * left the cell, and then just inside it (ex_simulate_u, explain_sim.c). */
static int restarts(ctx *x, const hil_data *d, const hil_explain_opts *o, const double *sd,
		    hil_explain_result *r)
{
	const hil_plant_ops *ops = x->ops;
	double rs = o->restart_s;
	if (rs < 0)
		rs = ops->horizon_s ? ops->horizon_s(x->plant0) : 0;
	if (!(rs > 0) || !ops->set_output)
		return 0;
	size_t every = (size_t)llround(rs / x->dt);
	if (every < 1)
		every = 1;
	if (every >= x->n_ticks)
		return 0;   /* the record is within the horizon */
	r->horizon_s = rs;
	int ch[128];
	double sc[128], of[128], yv[128];
	ops->outputs(x->plant0, yv);
	x->n_rsp = 0;
	unsigned char avail[128] = {0};
	for (size_t p = 0; p < ops->n_out && p < 128; p++) {
		double s1, o1;
		avail[p] = sd[p] == 0 && hil_replay_source(x->c, d, ops->out[p].name, 0, &s1, &o1) >= 0;
	}
	for (size_t p = 0; p < ops->n_out && p < 128; p++) {
		double s1, o1;
		int c = hil_replay_source(x->c, d, ops->out[p].name, 0, &s1, &o1);
		/* noisy, one the plant would not be restarted from, or a port no
		 * state can be set from (asked of the config's plant with its
		 * own reading): left to the model */
		if (c < 0 || sd[p] > 0 || (ops->restart_port && !ops->restart_port(x->plant0, p, avail)) ||
		    ops->set_output(x->plant0, p, yv[p]) == -ENOTSUP)
			continue;
		ch[x->n_rsp] = c, sc[x->n_rsp] = s1, of[x->n_rsp] = o1;
		x->rs_half[x->n_rsp] = 0.5 * quantum(&d->ch[c]) * fabs(s1);
		x->rs_port[x->n_rsp++] = (uint32_t)p;
	}
	size_t n_rs = (x->n_ticks - 1) / every, cap = n_rs * x->n_rsp;
	if (!x->n_rsp || !n_rs) {
		x->n_rsp = 0;
		return 0;
	}
	uint32_t *perm = malloc(cap * sizeof *perm), *tk = malloc(cap * sizeof *tk);
	uint32_t *ri = malloc(cap * sizeof *ri);
	double *rv = malloc(cap * sizeof *rv);
	x->rev_tick = malloc(cap * sizeof *x->rev_tick), x->rev_i = malloc(cap * sizeof *x->rev_i);
	x->rev_v = malloc(cap * sizeof *x->rev_v);
	if (!perm || !tk || !ri || !rv || !x->rev_tick || !x->rev_i || !x->rev_v) {
		free(perm), free(tk), free(ri), free(rv);
		return -ENOMEM;
	}
	size_t n = 0;
	for (size_t i = 0; i < x->n_rsp; i++) {
		const hil_data_chan *dc = &d->ch[ch[i]];
		size_t j = 0;
		long last = -1;
		for (size_t q = 1; q <= n_rs; q++) {
			double t = x->t0 + (double)(q * every) * x->dt;
			while (j + 1 < dc->n && fabs(dc->t_s[j + 1] - t) <= fabs(dc->t_s[j] - t))
				j++;
			if (j >= dc->n || !isfinite(dc->v[j]) ||
			    fabs(dc->t_s[j] - t) > 0.5 * (double)every * x->dt)
				continue;
			long k = lround((dc->t_s[j] - x->t0) / x->dt);
			if (k < 1 || k >= (long)x->n_ticks || k == last)
				continue;   /* a sample used once, none at the start or the end */
			last = k;
			tk[n] = (uint32_t)k, ri[n] = (uint32_t)i, rv[n] = dc->v[j] * sc[i] + of[i];
			perm[n] = (uint32_t)n;
			n++;
		}
	}
	qsort_r(perm, n, sizeof *perm, rev_cmp, tk);
	for (size_t e = 0; e < n; e++)
		x->rev_tick[e] = tk[perm[e]], x->rev_i[e] = ri[perm[e]], x->rev_v[e] = rv[perm[e]];
	free(perm), free(tk), free(ri), free(rv);
	x->n_rev = n;
	if (!n) {
		x->n_rsp = 0;
		return 0;
	}
	x->rs_every = every;
	r->restart_s = (double)every * x->dt;
	for (size_t i = 0; i < x->n_rsp && r->n_restart < 16; i++) {
		r->restart_step[r->n_restart] = 2 * x->rs_half[i];
		snprintf(r->restart_port[r->n_restart++], sizeof r->restart_port[0], "%s",
			 ops->out[x->rs_port[i]].name);
	}
	return 0;
}

/* The observations: every weighed output channel, thinned, sorted by tick. */
int ex_observe(ctx *x, const hil_data *d, const hil_explain_opts *o, hil_explain_result *r,
	       char *err, size_t errn)
{
	const hil_plant_ops *ops = x->ops;
	void *plant = NULL;
	const char *names[HIL_MAX_PARAMS];
	for (size_t i = 0; i < x->c->n_params; i++)
		names[i] = x->c->param_name[i];
	if (ops->create(&plant, x->c->variant[0] ? x->c->variant : NULL, x->c->seed, x->c->n_params,
			names, x->c->param_value, err, errn))
		return -EINVAL;
	size_t cap = 0;
	for (size_t p = 0; p < ops->n_out; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		if (ch >= 0)
			cap += d->ch[ch].n;
	}
	r->ch = calloc(ops->n_out, sizeof *r->ch);
	x->tick = malloc((cap + 1) * sizeof *x->tick), x->port = malloc((cap + 1) * sizeof *x->port);
	x->chan = malloc((cap + 1) * sizeof *x->chan), x->block = malloc((cap + 1) * sizeof *x->block);
	x->y = malloc((cap + 1) * sizeof *x->y), x->w = malloc((cap + 1) * sizeof *x->w);
	x->plant0 = plant;   /* destroyed with the context */
	if (!r->ch || !x->tick || !x->port || !x->chan || !x->block || !x->y || !x->w)
		return -ENOMEM;
	double sd[128];   /* the declared noise, before the initial state turns it off */
	for (size_t p = 0; p < ops->n_out; p++)
		sd[p] = ops->noise_sd ? ops->noise_sd(plant, p, x->dt) : 0;
	double min_dt = o->analysis_hz > 0 ? 1.0 / o->analysis_hz : 0;
	double span = (double)x->n_ticks * x->dt;
	size_t n = 0;
	for (size_t p = 0; p < ops->n_out; p++) {
		double sc, of;
		int ch = hil_replay_source(x->c, d, ops->out[p].name, 0, &sc, &of);
		double sigma = sd[p];
		if (ch < 0 || !(sigma > 0))
			continue;
		hil_explain_chan *ec = &r->ch[r->n_ch];
		snprintf(ec->port, sizeof ec->port, "%s", ops->out[p].name);
		snprintf(ec->unit, sizeof ec->unit, "%s", ops->out[p].unit);
		snprintf(ec->source, sizeof ec->source, "%s", d->ch[ch].name);
		ec->sigma = sigma;
		double last = -INFINITY;
		const hil_data_chan *dc = &d->ch[ch];
		for (size_t j = 0; j < dc->n; j++) {
			double kf = (dc->t_s[j] - x->t0) / x->dt;
			if (kf < -1e-6 || kf > (double)x->n_ticks + 1e-6 || dc->t_s[j] < last + min_dt - 1e-9)
				continue;
			last = dc->t_s[j];
			long k = lround(kf);
			x->tick[n] = (uint32_t)k, x->port[n] = (uint32_t)p, x->chan[n] = (uint32_t)r->n_ch;
			size_t b = (size_t)((double)k * x->dt / span * (double)x->n_blocks);
			x->block[n] = (uint32_t)(b >= x->n_blocks ? x->n_blocks - 1 : b);
			x->y[n] = dc->v[j] * sc + of, x->w[n] = 1.0 / sigma;
			n++, ec->n++;
		}
		if (ec->n)
			r->n_ch++;
	}
	x->plant0 = plant;
	x->n_obs = n;
	if (o->initial_state && ops->set_output)
		initial_state(x, d, sd, r);
	if (x->n_init) {
		/* a record the plant is started from (mid-run): its first tick's
		 * readings are what the start put there, or what the plant has not
		 * computed before a step (the specific force an accelerometer
		 * reads: 26 noise SDs off at the first tick of a mid-run manta
		 * record, which alone took the channel to 1.56 x its noise over
		 * 4 s), not a prediction; they are left out */
		size_t m = 0;
		for (size_t i = 0; i < n; i++) {
			if (x->tick[i] == 0) {
				r->ch[x->chan[i]].n--;
				continue;
			}
			x->tick[m] = x->tick[i], x->port[m] = x->port[i], x->chan[m] = x->chan[i];
			x->block[m] = x->block[i], x->y[m] = x->y[i], x->w[m] = x->w[i];
			m++;
		}
		n = x->n_obs = m;
	}
	if (restarts(x, d, o, sd, r))
		return -ENOMEM;
	if (!n) {
		snprintf(err, errn, "no measured output of plant %s with a known noise level in the data "
			 "(`hil run --ports %s` lists the ports)", ops->name, ops->name);
		return -EINVAL;
	}
	/* sort by tick (stable: a counting sort over ticks) */
	size_t *cnt = calloc(x->n_ticks + 2, sizeof *cnt);
	uint32_t *perm = malloc(n * sizeof *perm);
	if (!cnt || !perm) {
		free(cnt), free(perm);
		return -ENOMEM;
	}
	for (size_t i = 0; i < n; i++)
		cnt[x->tick[i] + 1]++;
	for (size_t k = 1; k <= x->n_ticks + 1; k++)
		cnt[k] += cnt[k - 1];
	for (size_t i = 0; i < n; i++)
		perm[cnt[x->tick[i]]++] = (uint32_t)i;
	free(cnt);
	uint32_t *a = malloc(n * sizeof *a);
	double *v = malloc(n * sizeof *v);
	if (!a || !v) {
		free(perm), free(a), free(v);
		return -ENOMEM;
	}
#define PERMUTE(arr, tmp)                         \
	do {                                      \
		for (size_t i = 0; i < n; i++)    \
			tmp[i] = arr[perm[i]];    \
		memcpy(arr, tmp, n * sizeof *tmp); \
	} while (0)
	PERMUTE(x->tick, a);
	PERMUTE(x->port, a);
	PERMUTE(x->chan, a);
	PERMUTE(x->block, a);
	PERMUTE(x->y, v);
	PERMUTE(x->w, v);
#undef PERMUTE
	free(perm), free(a), free(v);
	return 0;
}

/* A plant whose state jumps (the fish's hinges arriving at their stops: the
 * rates change within a step) makes a reading sampled next to the jump say
 * mostly on which side of the sample's tick the jump fell.  A replay whose
 * impact comes a tick before or after the record's leaves the whole jump in
 * that one sample: on a 4 s record of robot C, one sample of 0.3 rad/s
 * against a tail gyro's noise of 0.004 rad/s doubled the channel's RMS and
 * left a right fit unexplained.  The samples within IMPACT_S of a jump are
 * left out of every comparison, the jumps those of the models in m: for an
 * analysis the base model's, and each model's that accepts a term (the
 * samples left so far compared again under the new set; along, a per-sample
 * array such as the base model's prediction, is compacted with them); for a
 * visibility the base and the extended model's.  Counted in r.  0, or -1
 * when a model failed or the jumps would leave less than half the samples
 * (nothing left out then: such a record is compared whole). */
#define IMPACT_S 0.002
int ex_leave_out_impacts(ctx *x, const model *m, size_t nm, hil_explain_result *r, double *along)
{
	if (!x->ops->events || !x->n_obs)
		return 0;
	unsigned char *mark = calloc(x->n_ticks + 2, 1);
	double *pred = malloc(x->n_obs * sizeof *pred);
	x->ev_tick = malloc((x->n_ticks + 1) * sizeof *x->ev_tick);
	int rc = mark && pred && x->ev_tick ? 0 : -1;
	long w = lround(IMPACT_S / x->dt);
	if (w < 1)
		w = 1;
	for (size_t q = 0; !rc && q < nm; q++) {
		x->n_ev = 0;
		if (ex_simulate(x, &m[q], pred)) {
			rc = -1;
			break;
		}
		/* a jump in step k shows from tick k + 1 on: a replay up to w
		 * steps off it differs at ticks k + 1 - w .. k + w */
		for (size_t e = 0; e < x->n_ev; e++) {
			long k = (long)x->ev_tick[e];
			for (long t = k + 1 - w; t <= k + w; t++)
				if (t >= 0 && (size_t)t <= x->n_ticks)
					mark[t] = 1;
		}
		if (q == 0 && !r->n_impacts)
			r->n_impacts = x->n_ev;
	}
	size_t n = 0;
	for (size_t i = 0; !rc && i < x->n_obs; i++)
		n += !mark[x->tick[i]];
	if (!rc && 2 * n < x->n_obs)
		rc = -1;
	n = 0;
	for (size_t i = 0; !rc && i < x->n_obs; i++) {
		if (mark[x->tick[i]]) {
			r->ch[x->chan[i]].n--, r->n_left_out++;
			continue;
		}
		x->tick[n] = x->tick[i], x->port[n] = x->port[i], x->chan[n] = x->chan[i];
		x->block[n] = x->block[i], x->y[n] = x->y[i], x->w[n] = x->w[i];
		if (along)
			along[n] = along[i];
		n++;
	}
	if (!rc) {
		x->n_obs = n;
		r->impact_window_s = (double)w * x->dt;
	}
	free(mark), free(pred), free(x->ev_tick);
	x->ev_tick = NULL, x->n_ev = 0;
	return rc;
}
/* In closed loop the controller answers the sensor noise it sees, so even a
 * right model leaves more than the sensor noise on the channels the loop
 * drives (a motor's current follows the voltage the noisy encoder asked
 * for).  That floor is measured: the base model in closed loop with the
 * plant's noise on, LOOP_MC seeds, against the same without noise; a
 * channel whose expected residual exceeds its sensor noise is weighed by
 * the larger figure (r->ch[].loop_floor, the ratio). */
#define LOOP_MC 4
int ex_loop_floor(ctx *x, hil_explain_result *r)
{
	model *m = calloc(LOOP_MC + 1, sizeof *m);
	double *pred[LOOP_MC + 1] = {0};
	int rc[LOOP_MC + 1], ok = m != NULL;
	for (int i = 0; ok && i <= LOOP_MC; i++)
		ok = (pred[i] = malloc(x->n_obs * sizeof(double))) != NULL;
	if (ok) {
		for (int i = 0; i < LOOP_MC; i++)
			m[i].noisy = i + 1;
		ex_run_batch(x, m, LOOP_MC + 1, pred, rc);
		for (int i = 0; i <= LOOP_MC; i++)
			ok &= !rc[i];
	}
	if (ok) {
		double ss[128] = {0};
		size_t cnt[128] = {0};
		for (int k = 0; k < LOOP_MC; k++)
			for (size_t i = 0; i < x->n_obs; i++) {
				double e = (pred[k][i] - pred[LOOP_MC][i]) * x->w[i];
				ss[x->chan[i]] += e * e, cnt[x->chan[i]]++;
			}
		for (size_t c = 0; c < r->n_ch; c++) {
			double rho = cnt[c] ? sqrt(ss[c] / (double)cnt[c]) : 1;
			r->ch[c].loop_floor = rho;
			if (rho > 1)
				r->ch[c].sigma *= rho;
		}
		for (size_t i = 0; i < x->n_obs; i++)
			if (r->ch[x->chan[i]].loop_floor > 1)
				x->w[i] /= r->ch[x->chan[i]].loop_floor;
	}
	for (int i = 0; i <= LOOP_MC; i++)
		free(pred[i]);
	free(m);
	return ok ? 0 : -1;
}

/* --------------------------------------------------------- diagnosis */

double ex_lag1(const double *r, size_t n)
{
	double s0 = 0, s1 = 0, m = 0;
	for (size_t i = 0; i < n; i++)
		m += r[i];
	m = n ? m / (double)n : 0;
	for (size_t i = 0; i < n; i++) {
		s0 += (r[i] - m) * (r[i] - m);
		if (i)
			s1 += (r[i] - m) * (r[i - 1] - m);
	}
	return s0 > 0 ? s1 / s0 : 0;
}

/* The frequency whose sinusoid (least squares) removes most of r's variance. */
static void dominant(const double *t, const double *r, size_t n, double span, double fmax, double *f,
		     double *share)
{
	double var = 0, m = 0;
	for (size_t i = 0; i < n; i++)
		m += r[i];
	m = n ? m / (double)n : 0;
	for (size_t i = 0; i < n; i++)
		var += (r[i] - m) * (r[i] - m);
	*f = 0, *share = 0;
	if (!(var > 0) || span <= 0)
		return;
	double df = 0.5 / span;
	for (double fr = df * 2; fr <= fmax; fr += df) {
		double cc = 0, ss = 0, cs = 0, rc = 0, rs = 0;
		for (size_t i = 0; i < n; i++) {
			double c = cos(2 * M_PI * fr * t[i]), s = sin(2 * M_PI * fr * t[i]), e = r[i] - m;
			cc += c * c, ss += s * s, cs += c * s, rc += e * c, rs += e * s;
		}
		double det = cc * ss - cs * cs;
		if (!(det > 0))
			continue;
		double a = (rc * ss - rs * cs) / det, b = (rs * cc - rc * cs) / det;
		double red = a * rc + b * rs;
		if (red / var > *share)
			*share = red / var, *f = fr;
	}
}

void ex_diagnose(ctx *x, hil_explain_result *r, const double *pred)
{
	double *rr = malloc(x->n_obs * sizeof *rr), *tt = malloc(x->n_obs * sizeof *tt);
	if (!rr || !tt)
		goto out;
	for (size_t c = 0; c < r->n_ch; c++) {
		hil_explain_chan *ch = &r->ch[c];
		size_t n = 0;
		double sse[MAX_BLOCKS] = {0};
		size_t cnt[MAX_BLOCKS] = {0};
		double sum = 0;
		for (size_t i = 0; i < x->n_obs; i++) {
			if (x->chan[i] != c)
				continue;
			double e = (x->y[i] - pred[i]) * x->w[i];
			rr[n] = e, tt[n] = x->t0 + x->tick[i] * x->dt;
			sse[x->block[i]] += e * e, cnt[x->block[i]]++;
			sum += e;
			n++;
		}
		ch->mean_base = n ? sum / (double)n * ch->sigma : 0;
		ch->lag1 = ex_lag1(rr, n);
		double span = (double)x->n_ticks * x->dt;
		double fs = n > 1 ? (double)(n - 1) / (tt[n - 1] - tt[0]) : 1;
		dominant(tt, rr, n, span, fmin(10.0, 0.45 * fs), &ch->f_dom_hz, &ch->f_share);
		for (size_t b = 0; b < x->n_blocks; b++) {
			double ratio = cnt[b] ? sqrt(sse[b] / (double)cnt[b]) : 0;
			if (ratio > ch->worst_ratio) {
				ch->worst_ratio = ratio;
				ch->worst_t0 = r->t0_s + span * (double)b / (double)x->n_blocks;
				ch->worst_t1 = r->t0_s + span * (double)(b + 1) / (double)x->n_blocks;
			}
		}
		/* residual-input cross-correlation over lags of -0.2 .. 0.2 s */
		int maxlag = (int)lround(0.2 / x->dt), step = maxlag / 20 > 0 ? maxlag / 20 : 1;
		ch->xc = 0;
		for (size_t in = 0; in < x->n_in; in++) {
			for (int lag = -maxlag; lag <= maxlag; lag += step) {
				double su = 0, suu = 0, sru = 0, srr = 0, sr = 0;
				size_t m = 0;
				size_t k = 0;
				for (size_t i = 0; i < x->n_obs; i++) {
					if (x->chan[i] != c)
						continue;
					long tk = (long)x->tick[i] - lag;
					double e = rr[k++];
					if (tk < 0 || (size_t)tk >= x->n_ticks)
						continue;
					double u = (x->ub ? x->ub : x->u)[(size_t)tk * x->n_in + in];
					su += u, suu += u * u, sru += e * u, srr += e * e, sr += e;
					m++;
				}
				if (m < 10)
					continue;
				double cu = suu - su * su / (double)m, cr = srr - sr * sr / (double)m;
				if (!(cu > 1e-12 * (suu + 1e-300)) || !(cr > 0))
					continue;
				double cor = (sru - sr * su / (double)m) / sqrt(cu * cr);
				if (fabs(cor) > fabs(ch->xc)) {
					ch->xc = cor, ch->xc_lag_s = lag * x->dt;
					snprintf(ch->xc_input, sizeof ch->xc_input, "%s", x->ops->in[in].name);
				}
			}
		}
	}
out:
	free(rr), free(tt);
}

void ex_per_channel(const ctx *x, const double *pred, double *ss, size_t *cnt, size_t nch)
{
	for (size_t c = 0; c < nch; c++)
		ss[c] = 0, cnt[c] = 0;
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		ss[x->chan[i]] += isfinite(e) ? e * e : 1e12;
		cnt[x->chan[i]]++;
	}
}

/* Each channel's RMS / noise under pred and the limit above which its
 * residual is more than noise: fixed when limit_fixed > 0, else
 * 1 + max(0.15, 5 SE), SE the standard error of an RMS ratio of n samples
 * of AR(1) noise with the residual's own lag-1 correlation rho,
 * sqrt((1 + rho^2) / (2 n (1 - rho^2))). */
void ex_channel_limits(const ctx *x, const double *pred, size_t nch, double limit_fixed, double *ratio,
		       double *limit)
{
	double sum[128] = {0}, ss[128] = {0}, s1[128] = {0}, prev[128] = {0};
	size_t cnt[128] = {0};
	for (size_t i = 0; i < x->n_obs; i++) {
		double e = (x->y[i] - pred[i]) * x->w[i];
		sum[x->chan[i]] += isfinite(e) ? e : 1e6;
		cnt[x->chan[i]]++;
	}
	for (size_t c = 0; c < nch; c++)
		sum[c] = cnt[c] ? sum[c] / (double)cnt[c] : 0, cnt[c] = 0;
	double s0[128] = {0};
	for (size_t i = 0; i < x->n_obs; i++) {
		size_t c = x->chan[i];
		double e = (x->y[i] - pred[i]) * x->w[i];
		if (!isfinite(e))
			e = 1e6;
		ss[c] += e * e;
		double d = e - sum[c];
		s0[c] += d * d;
		if (cnt[c])
			s1[c] += d * prev[c];
		prev[c] = d;
		cnt[c]++;
	}
	for (size_t c = 0; c < nch; c++) {
		ratio[c] = cnt[c] ? sqrt(ss[c] / (double)cnt[c]) : 0;
		double rho = s0[c] > 0 ? s1[c] / s0[c] : 0;
		rho = fmin(0.95, fmax(0, rho));
		double se = cnt[c] ? sqrt((1 + rho * rho) / (2.0 * (double)cnt[c] * (1 - rho * rho))) : 1;
		limit[c] = limit_fixed > 0 ? limit_fixed : 1 + fmax(0.15, 5 * se);
	}
}
