/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_replay.c - open-loop replay of measured commands through the plant,
 * residuals per output channel.
 */
#include "hil_replay.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A measured channel bound to a port: port = v * scale + offset. */
typedef struct src {
	int ch;
	double scale, offset;
} src;

/* The channel that carries port (its own name, or a bound frame signal). */
static src find_src(const hil_config *c, const hil_data *d, const char *port, int input)
{
	src s = {hil_data_find(d, port), 1, 0};
	if (s.ch >= 0)
		return s;
	size_t nm = input ? c->n_rx : c->n_tx;
	for (size_t i = 0; i < nm; i++) {
		const can_msgdef *m = input ? c->rx[i].msg : c->tx[i].msg;
		size_t nb = input ? c->rx[i].n : c->tx[i].n;
		for (size_t k = 0; k < nb; k++) {
			const hil_bind *b = input ? &c->rx[i].b[k] : &c->tx[i].b[k];
			const char *pn = input ? c->ops->in[b->port].name : hil_out_port_name(c->ops, b->port);
			if (strcmp(pn, port))
				continue;
			char name[160];
			snprintf(name, sizeof name, "%s.%s", m->name, m->sigs[b->sig].name);
			s.ch = hil_data_find(d, name);
			if (s.ch >= 0) {
				s.scale = b->scale, s.offset = b->offset;
				return s;
			}
		}
	}
	return s;
}

int hil_replay_source(const hil_config *c, const hil_data *d, const char *port, int input,
		      double *scale, double *offset)
{
	src s = find_src(c, d, port, input);
	*scale = s.scale, *offset = s.offset;
	return s.ch;
}

/* The sample in force at t (the last at or before it, within rounding). */
static int held(const hil_data_chan *ch, double t, size_t *i, double *v)
{
	while (*i < ch->n && ch->t_s[*i] <= t + 1e-9)
		(*i)++;
	if (*i == 0)
		return 0;
	*v = ch->v[*i - 1];
	return 1;
}

typedef struct run {
	size_t n_in, n_out;
	src *in, *out;
	size_t *in_pos;
	double *u, *u0, *y, *yh;   /* yh[port * (ticks + 1) + k] */
} run;

static void run_free(run *x)
{
	free(x->in), free(x->out), free(x->in_pos);
	free(x->u), free(x->u0), free(x->y), free(x->yh);
}

static int residuals(const hil_config *c, const hil_data *d, const run *x, hil_replay_result *r)
{
	size_t nt = (size_t)r->ticks + 1, n = 0;
	for (size_t p = 0; p < x->n_out; p++)
		n += x->out[p].ch >= 0;
	r->ch = calloc(n ? n : 1, sizeof *r->ch);
	if (!r->ch)
		return -ENOMEM;
	for (size_t p = 0; p < x->n_out; p++) {
		if (x->out[p].ch < 0)
			continue;
		const hil_data_chan *mc = &d->ch[x->out[p].ch];
		hil_replay_chan *rc = &r->ch[r->n_ch++];
		snprintf(rc->port, sizeof rc->port, "%s", c->ops->out[p].name);
		snprintf(rc->unit, sizeof rc->unit, "%s", c->ops->out[p].unit);
		snprintf(rc->source, sizeof rc->source, "%s", mc->name);
		rc->t_s = malloc((mc->n + 1) * sizeof *rc->t_s);
		rc->resid = malloc((mc->n + 1) * sizeof *rc->resid);
		if (!rc->t_s || !rc->resid)
			return -ENOMEM;
		double ss = 0, sum = 0;
		for (size_t j = 0; j < mc->n; j++) {
			double kf = (mc->t_s[j] - r->t0_s) / r->dt_s;
			if (kf < -1e-6 || kf > (double)(nt - 1) + 1e-6)
				continue;
			size_t k0 = kf <= 0 ? 0 : (size_t)floor(kf + 1e-6);
			if (k0 >= nt - 1)
				k0 = nt - 1;
			double a = kf - (double)k0;
			const double *yp = x->yh + p * nt;
			double ym = fabs(a) < 1e-6 || k0 + 1 >= nt ? yp[k0] : yp[k0] + a * (yp[k0 + 1] - yp[k0]);
			double e = mc->v[j] * x->out[p].scale + x->out[p].offset - ym;
			rc->t_s[rc->n] = mc->t_s[j], rc->resid[rc->n++] = e;
			ss += e * e, sum += e;
			rc->max_abs = fmax(rc->max_abs, fabs(e));
		}
		rc->rms = rc->n ? sqrt(ss / (double)rc->n) : NAN;
		rc->mean = rc->n ? sum / (double)rc->n : NAN;
	}
	return 0;
}

/* The first stamp of the n sources s (INFINITY when none has a sample). */
static double first_stamp(const hil_data *d, const src *s, size_t n)
{
	double t0 = INFINITY;
	for (size_t i = 0; i < n; i++)
		if (s[i].ch >= 0 && d->ch[s[i].ch].n)
			t0 = fmin(t0, d->ch[s[i].ch].t_s[0]);
	return t0;
}

/* The first command stamp: where the replay begins. */
static double start_time(const hil_data *d, const run *x)
{
	return first_stamp(d, x->in, x->n_in);
}

static double end_time(const hil_data *d, const run *x)
{
	double t1 = -INFINITY;
	for (size_t i = 0; i < x->n_in; i++)
		if (x->in[i].ch >= 0 && d->ch[x->in[i].ch].n)
			t1 = fmax(t1, d->ch[x->in[i].ch].t_s[d->ch[x->in[i].ch].n - 1]);
	for (size_t i = 0; i < x->n_out; i++)
		if (x->out[i].ch >= 0 && d->ch[x->out[i].ch].n)
			t1 = fmax(t1, d->ch[x->out[i].ch].t_s[d->ch[x->out[i].ch].n - 1]);
	return t1;
}

/* The ticks from t0 to t1 at dt, or -1 with err saying why: a span a
 * replay cannot hold (past HIL_REPLAY_MAX_TICKS, or with n_per values a
 * tick more than HIL_REPLAY_MAX_BYTES) is refused before anything is
 * allocated, and so is one that is not a finite number. */
static int64_t span_ticks(double t0, double t1, double dt, size_t n_per, char *err, size_t errn)
{
	double k = (t1 - t0) / dt;
	if (!isfinite(t0) || !isfinite(t1) || !isfinite(k)) {
		snprintf(err, errn, "the record's time stamps (%g to %g s) are not finite numbers", t0, t1);
		return -1;
	}
	double bytes = (k + 1) * (double)(n_per ? n_per : 1) * sizeof(double);
	if (k > (double)HIL_REPLAY_MAX_TICKS || bytes > (double)HIL_REPLAY_MAX_BYTES) {
		snprintf(err, errn, "the record spans %.6g s (%.6f to %.6f s): %.4g ticks at %g Hz, more "
			 "than a replay takes (%lld ticks, %lld MB); give --duration, or split the record",
			 t1 - t0, t0, t1, k, 1 / dt, (long long)HIL_REPLAY_MAX_TICKS,
			 (long long)(HIL_REPLAY_MAX_BYTES >> 20));
		return -1;
	}
	return (int64_t)floor(k + 1e-6);
}

int hil_replay_open_loop(const hil_config *c, const hil_data *d, const hil_replay_opts *o,
			 hil_replay_result *r, char *err, size_t errn)
{
	const hil_plant_ops *ops = c->ops;
	run x = {.n_in = ops->n_in, .n_out = ops->n_out};
	void *plant = NULL;
	const char *names[HIL_MAX_PARAMS];
	int rc = -ENOMEM;
	memset(r, 0, sizeof *r);
	x.in = calloc(x.n_in, sizeof *x.in), x.out = calloc(x.n_out, sizeof *x.out);
	x.in_pos = calloc(x.n_in, sizeof *x.in_pos);
	x.u = calloc(x.n_in, sizeof *x.u), x.u0 = calloc(x.n_in, sizeof *x.u0);
	x.y = calloc(x.n_out, sizeof *x.y);
	if (!x.in || !x.out || !x.in_pos || !x.u || !x.u0 || !x.y)
		goto out;
	for (size_t i = 0; i < x.n_in; i++) {
		x.in[i] = find_src(c, d, ops->in[i].name, 1);
		r->n_inputs_found += x.in[i].ch >= 0;
	}
	for (size_t i = 0; i < x.n_out; i++)
		x.out[i] = find_src(c, d, ops->out[i].name, 0);
	rc = -EINVAL;
	if (!r->n_inputs_found) {
		snprintf(err, errn, "no command channel for any input port of plant %s", ops->name);
		goto out;
	}
	r->dt_s = 1.0 / c->rate_hz;
	r->t0_s = start_time(d, &x);
	double t1 = o && o->duration_s > 0 ? r->t0_s + o->duration_s : end_time(d, &x);
	if ((r->ticks = span_ticks(r->t0_s, t1, r->dt_s, x.n_out, err, errn)) < 0)
		goto out;
	if (r->ticks < 1) {
		snprintf(err, errn, "the record is shorter than one tick");
		goto out;
	}
	rc = -ENOMEM;
	size_t nt = (size_t)r->ticks + 1;
	if (!(x.yh = malloc(nt * x.n_out * sizeof *x.yh)))
		goto out;
	for (size_t i = 0; i < c->n_params; i++)
		names[i] = c->param_name[i];
	uint64_t seed = o && o->seed_set ? o->seed : c->seed;
	if ((rc = ops->create(&plant, c->variant[0] ? c->variant : NULL, seed, c->n_params, names,
			      c->param_value, err, errn)))
		goto out;
	ops->inputs0(plant, x.u0);
	for (size_t k = 0;; k++) {
		ops->outputs(plant, x.y);
		for (size_t p = 0; p < x.n_out; p++)
			x.yh[p * nt + k] = x.y[p];
		if (k + 1 == nt)
			break;
		double t = r->t0_s + (double)k * r->dt_s;
		for (size_t i = 0; i < x.n_in; i++) {
			double v;
			x.u[i] = x.u0[i];
			if (x.in[i].ch >= 0 && held(&d->ch[x.in[i].ch], t, &x.in_pos[i], &v))
				x.u[i] = v * x.in[i].scale + x.in[i].offset;
		}
		if ((rc = ops->step(plant, x.u, r->dt_s))) {
			snprintf(err, errn, "the plant failed at t=%.3f s", t);
			goto out;
		}
	}
	rc = residuals(c, d, &x, r);
out:
	if (plant)
		ops->destroy(plant);
	run_free(&x);
	if (rc)
		hil_replay_free(r);
	return rc;
}

void hil_replay_free(hil_replay_result *r)
{
	for (size_t i = 0; i < r->n_ch; i++) {
		free(r->ch[i].t_s);
		free(r->ch[i].resid);
	}
	free(r->ch);
	r->ch = NULL, r->n_ch = 0;
}

/* Is input port p bound to a command frame by c (so a controller could set it)? */
static int commanded(const hil_config *c, size_t p)
{
	for (size_t i = 0; i < c->n_rx; i++)
		for (size_t k = 0; k < c->rx[i].n; k++)
			if ((size_t)c->rx[i].b[k].port == p)
				return 1;
	return 0;
}

/* The channel of signal sig of message m, or -1. */
static int msg_chan(const hil_data *d, const can_msgdef *m, int sig)
{
	char name[200];
	if (sig < 0 || (size_t)sig >= m->n_sigs)
		return -1;
	snprintf(name, sizeof name, "%s.%s", m->name, m->sigs[sig].name);
	return hil_data_find(d, name);
}

/* Where the bridge found a command message stale, its ports as the stale
 * response set them: no frame applied for more than the window (ticks on
 * the record's grid), or the alive counter repeated alive_frames times.
 * Before a message's first frame the resting inputs hold already. */
static void stale_pass(const hil_config *c, const hil_data *d, double t0_s, double dt, size_t n_ticks,
		       size_t n_in, double *u)
{
	for (size_t i = 0; i < c->n_rx; i++) {
		const hil_rx_msg *r = &c->rx[i];
		int ch = r->n ? msg_chan(d, r->msg, r->b[0].sig) : -1;
		if (ch < 0 || !d->ch[ch].n)
			continue;
		const hil_data_chan *C = &d->ch[ch];
		int ach = msg_chan(d, r->msg, r->alive_sig);
		const hil_data_chan *A = ach >= 0 && d->ch[ach].n == C->n ? &d->ch[ach] : NULL;
		int64_t window = hil_stale_window(c, r);
		size_t pos = 0;
		int same = 0;
		for (size_t k = 0; k < n_ticks; k++) {
			double t = t0_s + (double)k * dt;
			while (pos < C->n && C->t_s[pos] <= t + 1e-9) {
				if (A)
					same = pos && A->v[pos] == A->v[pos - 1] ? same + 1 : 0;
				pos++;
			}
			if (!pos)
				continue;
			int missing = llround((t - C->t_s[pos - 1]) / dt) > window;
			int frozen = A && r->alive_sig >= 0 && same >= c->stale_alive_frames;
			if (missing || frozen)
				hil_stale_inputs(c, r, u + k * n_in);
		}
	}
}

static int inputs(const hil_config *c, const hil_data *d, const hil_replay_in_opts *o, double *t0_s,
		  size_t *n_ticks, double **u, size_t *n_found, size_t *n_missing, char *err,
		  size_t errn)
{
	const hil_plant_ops *ops = c->ops;
	run x = {.n_in = ops->n_in, .n_out = ops->n_out};
	void *plant = NULL;
	double *lim = NULL;
	int rc = -ENOMEM, mask = o && o->mask;
	*u = NULL, *n_found = 0;
	if (n_missing)
		*n_missing = 0;
	x.in = calloc(x.n_in, sizeof *x.in), x.out = calloc(x.n_out, sizeof *x.out);
	x.in_pos = calloc(x.n_in, sizeof *x.in_pos);
	x.u0 = calloc(x.n_in, sizeof *x.u0);
	lim = calloc(x.n_in + 1, sizeof *lim);
	if (!x.in || !x.out || !x.in_pos || !x.u0 || !lim)
		goto out;
	for (size_t i = 0; i < x.n_in; i++) {
		x.in[i] = find_src(c, d, ops->in[i].name, 1);
		*n_found += x.in[i].ch >= 0;
		if (mask && x.in[i].ch >= 0 &&
		    (rc = hil_data_gap_limit(&d->ch[x.in[i].ch], o->gap_s, &lim[i])))
			goto out;
	}
	for (size_t i = 0; i < x.n_out; i++)
		x.out[i] = find_src(c, d, ops->out[i].name, 0);
	rc = -EINVAL;
	if (!*n_found && !mask) {
		snprintf(err, errn, "no command channel for any input port of plant %s", ops->name);
		goto out;
	}
	double dt = 1.0 / c->rate_hz;
	*t0_s = *n_found ? start_time(d, &x) : first_stamp(d, x.out, x.n_out);
	if (!isfinite(*t0_s)) {
		snprintf(err, errn, "no channel of the record is a port of plant %s", ops->name);
		goto out;
	}
	double dur = o ? o->duration_s : 0;
	double t1 = dur > 0 ? *t0_s + dur : end_time(d, &x);
	int64_t ticks = span_ticks(*t0_s, t1, dt, x.n_in, err, errn);
	if (ticks < 0)
		goto out;
	if (ticks < 1) {
		snprintf(err, errn, "the record is shorter than one tick");
		goto out;
	}
	*n_ticks = (size_t)ticks;
	rc = -ENOMEM;
	if (!(*u = malloc(*n_ticks * x.n_in * sizeof **u)))
		goto out;
	const char *names[HIL_MAX_PARAMS];
	for (size_t i = 0; i < c->n_params; i++)
		names[i] = c->param_name[i];
	if ((rc = ops->create(&plant, c->variant[0] ? c->variant : NULL, c->seed, c->n_params, names,
			      c->param_value, err, errn)))
		goto out;
	ops->inputs0(plant, x.u0);
	for (size_t i = 0; i < x.n_in; i++)
		if (mask && !commanded(c, i) && x.in[i].ch < 0)
			lim[i] = -1;   /* nothing can command it: its resting value */
	for (size_t k = 0; k < *n_ticks; k++) {
		double t = *t0_s + (double)k * dt, *uk = *u + k * x.n_in;
		for (size_t i = 0; i < x.n_in; i++) {
			double v;
			uk[i] = x.u0[i];
			int have = x.in[i].ch >= 0 && held(&d->ch[x.in[i].ch], t, &x.in_pos[i], &v);
			if (have)
				uk[i] = v * x.in[i].scale + x.in[i].offset;
			/* (the bridge's own record: after a command's first frame
			 * the bridge held it, then its stale response, stale_pass) */
			if (!mask || lim[i] < 0 || (o->bridge_stale && x.in[i].ch >= 0))
				continue;
			/* missing: never recorded, not yet, or the last sample too old */
			if (!have || (lim[i] > 0 && t - d->ch[x.in[i].ch].t_s[x.in_pos[i] - 1] > lim[i])) {
				uk[i] = NAN;
				if (n_missing)
					(*n_missing)++;
			}
		}
	}
	if (o && o->bridge_stale)
		stale_pass(c, d, *t0_s, dt, *n_ticks, x.n_in, *u);
	rc = 0;
out:
	if (plant)
		ops->destroy(plant);
	run_free(&x);
	free(lim);
	if (rc) {
		free(*u);
		*u = NULL;
	}
	return rc;
}

int hil_replay_inputs(const hil_config *c, const hil_data *d, double duration_s, double *t0_s,
		      size_t *n_ticks, double **u, size_t *n_found, char *err, size_t errn)
{
	hil_replay_in_opts o = {.duration_s = duration_s};
	return inputs(c, d, &o, t0_s, n_ticks, u, n_found, NULL, err, errn);
}

int hil_replay_inputs_with(const hil_config *c, const hil_data *d, const hil_replay_in_opts *o,
			   double *t0_s, size_t *n_ticks, double **u, size_t *n_found, char *err,
			   size_t errn)
{
	hil_replay_in_opts m = *o;
	m.mask = 0;
	return inputs(c, d, &m, t0_s, n_ticks, u, n_found, NULL, err, errn);
}

int hil_replay_inputs_mask(const hil_config *c, const hil_data *d, const hil_replay_in_opts *o,
			   double *t0_s, size_t *n_ticks, double **u, size_t *n_found,
			   size_t *n_missing, char *err, size_t errn)
{
	hil_replay_in_opts m = *o;
	m.mask = 1;
	return inputs(c, d, &m, t0_s, n_ticks, u, n_found, n_missing, err, errn);
}

/* ------------------------------------------------------------ stamps */

static int cmp_dbl(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* Whether message m is the one a channel named "MSG.SIG" belongs to
 * (its message name, l characters). */
static int is_msg(const can_msgdef *m, const char *name, size_t l)
{
	return m && strlen(m->name) == l && !strncmp(m->name, name, l);
}

/* The kind and tx index of channel ch's message; -1 when the bridge neither
 * sends nor receives it. */
static int chan_kind(const hil_config *c, const hil_data_chan *ch, int *msg)
{
	size_t l = strcspn(ch->name, ".");
	*msg = -1;
	if (is_msg(c->sync_msg, ch->name, l))
		return 2;
	for (size_t i = 0; i < c->n_tx; i++)
		if (is_msg(c->tx[i].msg, ch->name, l))
			return *msg = (int)i, 1;
	for (size_t i = 0; i < c->n_rx; i++)
		if (is_msg(c->rx[i].msg, ch->name, l))
			return 0;
	return -1;
}

/* Which way channel ch's message goes: 1 a command the bridge receives
 * (c->rx), 2 a frame it sends (c->tx, PlantSync included), 0 neither (the
 * tracking camera, a data.csv column). */
static int chan_dir(const hil_config *c, const hil_data_chan *ch)
{
	int msg, k = chan_kind(c, ch, &msg);
	return k < 0 ? 0 : k == 0 ? 1 : 2;
}

int hil_replay_snap_stamps(const hil_config *c, hil_data *d, hil_snap_info *si)
{
	memset(si, 0, sizeof *si);
	double dt = 1.0 / c->rate_hz;
	size_t n = 0;
	for (size_t i = 0; i < d->n_ch; i++)
		if (chan_dir(c, &d->ch[i]) == 2)
			n += d->ch[i].n;
	if (!n)
		return 0;
	double *ph = malloc(n * sizeof *ph);
	if (!ph)
		return -ENOMEM;
	size_t m = 0, off = 0;
	for (size_t i = 0; i < d->n_ch; i++) {
		if (chan_dir(c, &d->ch[i]) != 2)
			continue;
		for (size_t j = 0; j < d->ch[i].n; j++) {
			double k = d->ch[i].t_s[j] / dt, f = k - floor(k);
			off += fabs(k - nearbyint(k)) > 1e-6;
			ph[m++] = f * dt;
		}
	}
	si->n_frames = m;
	if (!off) {   /* on the ticks already (hil simulate --form a) */
		free(ph);
		return 0;
	}
	/* the bridge sends a tick's frames after the grid's tick: their
	 * phases cluster after it; the tick lies at the end of the largest gap
	 * between them, round the circle */
	qsort(ph, m, sizeof *ph, cmp_dbl);
	double gap = ph[0] + dt - ph[m - 1], phase = ph[0];
	for (size_t j = 1; j < m; j++)
		if (ph[j] - ph[j - 1] > gap)
			gap = ph[j] - ph[j - 1], phase = ph[j];
	free(ph);
	si->spread_s = dt - gap;
	if (gap < 0.2 * dt) {   /* latencies spread over most of a tick: no grid to find */
		si->ambiguous = 1;
		return 0;
	}
	phase -= 0.5 * fmin(gap, 1e-4);   /* the tick itself: a little before the earliest frame */
	si->phase_s = phase, si->snapped = 1;
	for (size_t i = 0; i < d->n_ch; i++) {
		hil_data_chan *ch = &d->ch[i];
		int dir = chan_dir(c, ch);
		if (!dir)
			continue;
		size_t w = 0;
		for (size_t j = 0; j < ch->n; j++) {
			/* the bridge sends a tick's frames at the end of the step that
			 * leads to it, after the grid's tick before; a command that
			 * arrives in that interval is applied at the next step: both
			 * belong to the grid's tick after their stamp */
			double k = ceil((ch->t_s[j] - phase) / dt - 1e-9);
			double t = phase + k * dt;
			if (w && t <= ch->t_s[w - 1]) {   /* two on one tick: the later one holds */
				ch->v[w - 1] = ch->v[j], ch->line[w - 1] = ch->line[j];
				si->n_merged++;
				continue;
			}
			ch->t_s[w] = t, ch->v[w] = ch->v[j], ch->line[w] = ch->line[j];
			w++;
		}
		ch->n = w;
	}
	return 0;
}

/* ------------------------------------------------------- sync ticks */

typedef struct sframe {
	unsigned line;
	int kind;      /* 0 a command, 1 a sent frame, 2 a sync */
	int msg;       /* c->tx index of a sent frame */
	double stamp;
	double sync_v; /* the sync's tick as read (NaN when not read here) */
	int64_t tick;  /* placed; INT64_MIN: dropped */
} sframe;

static int cmp_line(const void *a, const void *b)
{
	unsigned x = ((const sframe *)a)->line, y = ((const sframe *)b)->line;
	return (x > y) - (x < y);
}

static const sframe *frame_at(const sframe *f, size_t n, unsigned line)
{
	size_t lo = 0, hi = n;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (f[mid].line < line)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo < n && f[lo].line == line ? &f[lo] : NULL;
}

/* The first tick after b on the lattice tick % p == ph, the last at or before b. */
static int64_t lattice_after(int64_t b, int p, int ph)
{
	int64_t k = b + 1;
	return k + (((ph - k) % p) + p) % p;
}

static int64_t lattice_at_or_before(int64_t b, int p, int ph)
{
	return b - (((b - ph) % p) + p) % p;
}

static void place_frames(const hil_config *c, sframe *f, size_t n, hil_sync_info *si)
{
	double rate_hz = c->rate_hz;
	int64_t last[HIL_MAX_MSGS];
	size_t first_sync = n;
	for (size_t j = 0; j < n; j++)
		if (f[j].kind == 2 && isfinite(f[j].sync_v)) {
			first_sync = j;
			break;
		}
	/* the syncs' ticks, unwrapped from 32 bits */
	int64_t prev = 0;
	int have = 0;
	for (size_t j = first_sync; j < n; j++) {
		if (f[j].kind != 2)
			continue;
		if (!isfinite(f[j].sync_v)) {
			f[j].tick = INT64_MIN;
			continue;
		}
		uint32_t raw = (uint32_t)(int64_t)f[j].sync_v;
		int64_t t = have ? prev + (int32_t)(raw - (uint32_t)prev) : (int64_t)raw;
		if (have && t <= prev) {   /* a sync that does not advance: not the bridge's */
			f[j].tick = INT64_MIN;
			continue;
		}
		f[j].tick = prev = t, have = 1;
	}
	/* before the first sync: backwards from it, each message on its lattice */
	for (size_t i = 0; i < HIL_MAX_MSGS; i++)
		last[i] = first_sync < n ? f[first_sync].tick + 1 : 0;
	for (size_t j = first_sync; j-- > 0;) {
		if (f[j].kind == 2)   /* a sync whose tick was not read */
			f[j].tick = INT64_MIN;
		if (f[j].kind != 1)
			continue;
		const hil_tx_msg *t = &c->tx[f[j].msg];
		int64_t k = lattice_at_or_before(last[f[j].msg] - 1, t->period_ticks, t->phase_ticks);
		f[j].tick = k >= 0 ? k : INT64_MIN;
		if (k >= 0)
			last[f[j].msg] = k;
	}
	/* after it: the first tick of the schedule past the last sync and the
	 * message's previous frame, no later than the next sync */
	for (size_t i = 0; i < HIL_MAX_MSGS; i++)
		last[i] = INT64_MIN;
	int64_t lower = INT64_MIN, upper = INT64_MAX;
	size_t next = first_sync;
	for (size_t j = first_sync; j < n; j++) {
		if (j == next || (f[j].kind == 2 && f[j].tick != INT64_MIN)) {
			lower = f[j].tick;
			next = n, upper = INT64_MAX;
			for (size_t q = j + 1; q < n; q++)
				if (f[q].kind == 2 && f[q].tick != INT64_MIN) {
					next = q, upper = f[q].tick;
					break;
				}
			continue;
		}
		if (f[j].kind != 1)
			continue;
		const hil_tx_msg *t = &c->tx[f[j].msg];
		int64_t b = last[f[j].msg] > lower ? last[f[j].msg] : lower;
		int64_t k = lattice_after(b, t->period_ticks, t->phase_ticks);
		if (k > upper) {
			f[j].tick = INT64_MIN;
			continue;
		}
		f[j].tick = last[f[j].msg] = k;
	}
	/* commands: applied at the first step after they arrived, which lies
	 * between the tick of the last frame sent before them (sent at the end
	 * of the step before) and the step before the next one sent; where
	 * ticks without frames leave a choice, the stamps make it, the bridge's
	 * grid taken from the earlier of what those two frames' stamps say */
	int64_t nxt = INT64_MIN;
	double nxt_grid = INFINITY;   /* the next sent frame's stamp less its tick */
	double *grid_after = malloc(n * sizeof *grid_after);
	for (size_t j = n; j-- > 0;) {
		if (f[j].kind && f[j].tick != INT64_MIN)
			nxt = f[j].tick, nxt_grid = f[j].stamp - (double)f[j].tick / rate_hz;
		else if (!f[j].kind) {
			f[j].tick = nxt;   /* for now: the next sent frame's tick */
			if (grid_after)
				grid_after[j] = nxt_grid;
		}
	}
	int64_t sent = INT64_MIN;
	double s_stamp = 0;
	for (size_t j = 0; j < n; j++) {
		if (f[j].kind) {
			if (f[j].tick == INT64_MIN) {
				si->n_dropped++;
				continue;
			}
			si->n_sent++;
			if (f[j].tick > sent)
				sent = f[j].tick, s_stamp = f[j].stamp;
			continue;
		}
		int64_t hi = f[j].tick == INT64_MIN ? INT64_MAX : f[j].tick - 1;
		int64_t lo = sent != INT64_MIN ? sent : hi != INT64_MAX ? (hi > 0 ? hi : 0) : 0;
		int64_t k = lo;
		if (sent != INT64_MIN && hi > lo) {
			/* the step before tick `sent` woke at its frame's stamp at the
			 * latest, or at the next frame's less the ticks between */
			double g = s_stamp - (double)sent / rate_hz;
			if (grid_after && grid_after[j] < g)
				g = grid_after[j];
			double w = ceil((f[j].stamp - g) * rate_hz - (double)sent - 1e-9);
			double room = (double)hi - (double)lo + 1;   /* hi may be INT64_MAX */
			if (w > 1)
				k = w >= room ? hi : lo - 1 + (int64_t)w;
		}
		f[j].tick = k < lo ? lo : k > hi ? hi : k;
		si->n_cmd++;
	}
	free(grid_after);
}

void hil_applied_free(hil_applied *a)
{
	free(a->line);
	free(a->tick);
	free(a->used);
	memset(a, 0, sizeof *a);
}

static int applied_bad(hil_data_diag *dg, const char *path, long line, const char *why)
{
	memset(dg, 0, sizeof *dg);
	snprintf(dg->file, sizeof dg->file, "%s", path);
	dg->line = (int)line;
	snprintf(dg->msg, sizeof dg->msg, "%s", why);
	return -EBADMSG;
}

int hil_applied_read(const char *path, hil_applied *a, hil_data_diag *dg)
{
	memset(a, 0, sizeof *a);
	FILE *f = fopen(path, "r");
	if (!f) {
		int e = errno;
		memset(dg, 0, sizeof *dg);
		snprintf(dg->file, sizeof dg->file, "%s", path);
		snprintf(dg->msg, sizeof dg->msg, "%s", strerror(e));
		return -e;
	}
	char l[128];
	long ln = 1;
	int rc = 0;
	if (!fgets(l, sizeof l, f) || strcmp(l, "can_log_line,tick,result\n"))
		rc = applied_bad(dg, path, 1, "want the header can_log_line,tick,result");
	while (!rc && fgets(l, sizeof l, f)) {
		ln++;
		long long line, tick;
		char res[32], tail;
		if (sscanf(l, "%lld,%lld,%31[a-z_]%c", &line, &tick, res, &tail) != 4 || tail != '\n' ||
		    (strcmp(res, "applied") && strcmp(res, "rejected") && strcmp(res, "after_end") &&
		     strcmp(res, "fault_dropped"))) {
			rc = applied_bad(dg, path, ln, "want can_log_line,tick,applied|rejected|after_end|"
					 "fault_dropped");
			break;
		}
		if (line < 1 || line > (long long)UINT32_MAX || (a->n && (unsigned)line <= a->line[a->n - 1])) {
			rc = applied_bad(dg, path, ln, "can_log_line does not increase");
			break;
		}
		if (tick < 0 || tick > (long long)HIL_REPLAY_MAX_TICKS ||
		    (a->n && tick < a->tick[a->n - 1])) {
			rc = applied_bad(dg, path, ln, "tick goes backwards or past a record's span");
			break;
		}
		if (a->n == a->cap) {
			size_t cap = a->cap ? 2 * a->cap : 1024;
			unsigned *nl = realloc(a->line, cap * sizeof *nl);
			if (nl)
				a->line = nl;
			int64_t *nt = nl ? realloc(a->tick, cap * sizeof *nt) : NULL;
			if (nt)
				a->tick = nt;
			unsigned char *nu = nt ? realloc(a->used, cap) : NULL;
			if (!nu) {
				rc = -ENOMEM;
				break;
			}
			a->used = nu, a->cap = cap;
		}
		a->line[a->n] = (unsigned)line, a->tick[a->n] = tick;
		a->used[a->n++] = !strcmp(res, "applied");
	}
	fclose(f);
	if (rc)
		hil_applied_free(a);
	return rc;
}

/* The entry of can.log line `line` in ap, or -1. */
static long applied_at(const hil_applied *ap, unsigned line)
{
	size_t lo = 0, hi = ap->n;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (ap->line[mid] < line)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo < ap->n && ap->line[lo] == line ? (long)lo : -1;
}

int hil_replay_sync_ticks(const hil_config *c, hil_data *d, hil_sync_info *si)
{
	return hil_replay_sync_ticks_applied(c, d, NULL, si);
}

int hil_replay_sync_ticks_applied(const hil_config *c, hil_data *d, const hil_applied *ap,
				  hil_sync_info *si)
{
	memset(si, 0, sizeof *si);
	if (!c->sync_msg || c->sync_tick_sig < 0 || (size_t)c->sync_tick_sig >= c->sync_msg->n_sigs)
		return 0;
	double dt = 1.0 / c->rate_hz;
	char tick_name[200];
	snprintf(tick_name, sizeof tick_name, "%s.%s", c->sync_msg->name,
		 c->sync_msg->sigs[c->sync_tick_sig].name);
	size_t n = 0, off = 0;
	for (size_t i = 0; i < d->n_ch; i++) {
		int msg;
		if (chan_kind(c, &d->ch[i], &msg) < 0)
			continue;
		n += d->ch[i].n;
		for (size_t j = 0; j < d->ch[i].n; j++) {
			double k = d->ch[i].t_s[j] / dt;
			off += fabs(k - nearbyint(k)) > 1e-6;
		}
	}
	if (!n || !off)   /* nothing to place, or on the ticks already */
		return 0;
	sframe *f = malloc(n * sizeof *f);
	if (!f)
		return -ENOMEM;
	size_t m = 0;
	for (size_t i = 0; i < d->n_ch; i++) {
		const hil_data_chan *ch = &d->ch[i];
		int msg, kind = chan_kind(c, ch, &msg), is_tick = !strcmp(ch->name, tick_name);
		if (kind < 0)
			continue;
		for (size_t j = 0; j < ch->n; j++)
			f[m++] = (sframe){ch->line[j], kind, msg, ch->t_s[j], is_tick ? ch->v[j] : NAN, 0};
	}
	/* one entry per frame: the channels of a message share its line */
	qsort(f, m, sizeof *f, cmp_line);
	size_t u = 0;
	for (size_t j = 0; j < m; j++) {
		if (u && f[u - 1].line == f[j].line) {
			if (isfinite(f[j].sync_v))
				f[u - 1].sync_v = f[j].sync_v;
			continue;
		}
		f[u++] = f[j];
	}
	m = u;
	for (size_t j = 0; j < m; j++)
		si->n_sync += f[j].kind == 2 && isfinite(f[j].sync_v);
	if (si->n_sync < 2) {
		free(f);
		si->n_sync = 0;
		return 0;
	}
	place_frames(c, f, m, si);
	/* the bridge's own word on its commands' ticks */
	for (size_t j = 0; ap && ap->n && j < m; j++) {
		if (f[j].kind)
			continue;
		long e = applied_at(ap, f[j].line);
		if (e < 0)
			continue;
		if (!ap->used[e]) {
			f[j].tick = INT64_MIN, si->n_not_applied++;
			continue;
		}
		si->n_cmd_exact++;
		si->n_cmd_moved += f[j].tick != ap->tick[e];
		f[j].tick = ap->tick[e];
	}
	double t0 = INFINITY;
	for (size_t j = 0; j < m; j++)
		if (f[j].kind == 2 && f[j].tick != INT64_MIN && f[j].stamp - (double)f[j].tick * dt < t0)
			t0 = f[j].stamp - (double)f[j].tick * dt;
	for (size_t i = 0; i < d->n_ch; i++) {
		hil_data_chan *ch = &d->ch[i];
		int msg;
		if (chan_kind(c, ch, &msg) < 0)
			continue;
		size_t w = 0;
		int sorted = 1;
		for (size_t j = 0; j < ch->n; j++) {
			const sframe *fr = frame_at(f, m, ch->line[j]);
			if (!fr || fr->tick == INT64_MIN)
				continue;
			double t = t0 + (double)fr->tick * dt;
			if (fabs(t - ch->t_s[j]) > si->max_shift_s)
				si->max_shift_s = fabs(t - ch->t_s[j]);
			sorted &= !w || t > ch->t_s[w - 1] || (t == ch->t_s[w - 1] && ch->line[j] > ch->line[w - 1]);
			ch->t_s[w] = t, ch->v[w] = ch->v[j], ch->line[w] = ch->line[j];
			w++;
		}
		ch->n = w;
		/* samples out of line order (a reader that sorted by stamp): by
		 * tick, then line */
		for (size_t a = 1; !sorted && a < ch->n; a++)
			for (size_t b = a; b > 0 && (ch->t_s[b - 1] > ch->t_s[b] ||
						     (ch->t_s[b - 1] == ch->t_s[b] &&
						      ch->line[b - 1] > ch->line[b]));
			     b--) {
				double tt = ch->t_s[b], vv = ch->v[b];
				unsigned ll = ch->line[b];
				ch->t_s[b] = ch->t_s[b - 1], ch->v[b] = ch->v[b - 1], ch->line[b] = ch->line[b - 1];
				ch->t_s[b - 1] = tt, ch->v[b - 1] = vv, ch->line[b - 1] = ll;
			}
		/* two on one tick: the later one holds */
		size_t q = 0;
		for (size_t j = 0; j < ch->n; j++) {
			if (q && ch->t_s[q - 1] == ch->t_s[j]) {
				ch->v[q - 1] = ch->v[j], ch->line[q - 1] = ch->line[j];
				si->n_merged++;
				continue;
			}
			ch->t_s[q] = ch->t_s[j], ch->v[q] = ch->v[j], ch->line[q] = ch->line[j];
			q++;
		}
		ch->n = q;
	}
	free(f);
	si->applied = 1;
	return 0;
}
