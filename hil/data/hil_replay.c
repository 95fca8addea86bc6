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
			const char *pn = input ? c->ops->in[b->port].name : c->ops->out[b->port].name;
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
	r->ticks = (int64_t)floor((t1 - r->t0_s) / r->dt_s + 1e-6);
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
	int64_t ticks = (int64_t)floor((t1 - *t0_s) / dt + 1e-6);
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
			if (!mask || lim[i] < 0)
				continue;
			/* missing: never recorded, not yet, or the last sample too old */
			if (!have || (lim[i] > 0 && t - d->ch[x.in[i].ch].t_s[x.in_pos[i] - 1] > lim[i])) {
				uk[i] = NAN;
				if (n_missing)
					(*n_missing)++;
			}
		}
	}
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

/* Which way channel ch's message goes: 1 a command the bridge receives
 * (c->rx), 2 a frame it sends (c->tx, PlantSync included), 0 neither (the
 * tracking camera, a data.csv column). */
static int chan_dir(const hil_config *c, const hil_data_chan *ch)
{
	size_t l = strcspn(ch->name, ".");
	for (size_t i = 0; i < c->n_rx; i++)
		if (is_msg(c->rx[i].msg, ch->name, l))
			return 1;
	for (size_t i = 0; i < c->n_tx; i++)
		if (is_msg(c->tx[i].msg, ch->name, l))
			return 2;
	return is_msg(c->sync_msg, ch->name, l) ? 2 : 0;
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
	/* the bridge sends a tick's frames after the tick: their phases in
	 * the tick cluster after the tick's own; the tick lies at the end of
	 * the largest gap between them, round the circle */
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
			double k = (ch->t_s[j] - phase) / dt;
			/* a frame sent at the tick before its stamp; a command applied
			 * at the tick after its arrival */
			k = dir == 2 ? floor(k + 1e-9) : ceil(k - 1e-9);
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
