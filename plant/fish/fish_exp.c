/* SPDX-License-Identifier: GPL-3.0-or-later */
/* fish_exp.c - the paper's maneuvers on the reduced-order fish plant. */
#include "fish/fish_exp.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void fish_exp_cfg_default(fish_exp_cfg *c, fish_exp_kind kind)
{
	memset(c, 0, sizeof *c);
	c->kind = kind;
	c->dt_s = 1e-3;
	c->spin_radps = 825 * DEG;
	c->turn_s = 15;
	c->swim_amp_radps = 825 * DEG;
	c->swim_nu_radps = 2 * M_PI;
	c->swim_target_mps = 0.10;
	c->swim_max_s = 60;
	c->burst_on_s = 3.5;
	c->burst_off_s = 0.67272; /* not in the paper: calibrated ("slowed to a stop") */
	c->bursts = 3;
	c->trace_dt_s = 0.02;
	if (kind == FISH_EXP_SWIM)
		c->turn_s = 30;
}

static int step(fish_state *s, fish_panel *fp, const fish_inputs *in, double dt)
{
	return fp ? fish_step_panel(s, fp, in, dt) : fish_step(s, in, dt);
}

int fish_exp_swim_up(fish_state *s, fish_panel *fp, const fish_exp_cfg *c, double *v,
		     double *t_used)
{
	return fish_exp_swim_up_trace(s, fp, c, v, t_used, NULL, 0, NULL);
}

int fish_exp_swim_up_trace(fish_state *s, fish_panel *fp, const fish_exp_cfg *c, double *v,
			   double *t_used, double *v_per, int cap, int *n_per)
{
	if (n_per)
		*n_per = 0;
	double per = 2 * M_PI / c->swim_nu_radps;
	long nper = lround(per / c->dt_s), k = 0;
	double x0 = s->q[0], y0 = s->q[1];
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 0};
	*v = 0;
	while (k * c->dt_s < c->swim_max_s) {
		in.wheel_cmd_radps = c->swim_amp_radps * sin(c->swim_nu_radps * k * c->dt_s);
		if (step(s, fp, &in, c->dt_s))
			return -EDOM;
		k++;
		if (k % nper == 0) {
			*v = hypot(s->q[0] - x0, s->q[1] - y0) / (nper * c->dt_s);
			x0 = s->q[0], y0 = s->q[1];
			if (v_per && n_per && *n_per < cap)
				v_per[(*n_per)++] = *v;
			if (*v >= c->swim_target_mps)
				break;
		}
	}
	*t_used = k * c->dt_s;
	return 0;
}

/* Wheel command of the turn phase at time t since its start. */
static double turn_cmd(const fish_exp_cfg *c, double t)
{
	if (c->kind == FISH_EXP_SWIM)
		return c->swim_amp_radps * sin(c->swim_nu_radps * t);
	if (c->kind != FISH_EXP_BURST)
		return c->spin_radps;
	double cyc = c->burst_on_s + c->burst_off_s;
	int i = (int)floor(t / cyc);
	if (i >= c->bursts)
		return c->swim_amp_radps * sin(c->swim_nu_radps * (t - c->bursts * cyc));
	return fmod(t, cyc) < c->burst_on_s ? c->spin_radps : 0;
}

static double phase_of(double re, double im)
{
	return atan2(im, re);
}

static int run(fish_state *s, fish_panel *fp, const fish_params *p, const fish_exp_cfg *c,
	       fish_exp_result *r);

int fish_exp_run(const fish_params *p, const fish_exp_cfg *c, fish_exp_result *r)
{
	memset(r, 0, sizeof *r);
	fish_state *s = malloc(sizeof *s); /* own state: experiments may run in threads */
	fish_panel *fp = c->panel ? malloc(sizeof *fp) : NULL;
	int rc = !s || (c->panel && !fp) ? -ENOMEM : 0;
	if (!rc && fp)
		rc = fish_panel_init(fp, p, c->dt_s);
	if (!rc && (rc = run(s, fp, p, c, r)) == -EDOM)
		r->t_fail_s = s->t_s;
	free(fp);
	free(s);
	return rc;
}

static int run(fish_state *s, fish_panel *fp, const fish_params *p, const fish_exp_cfg *c,
	       fish_exp_result *r)
{
	int rc = fish_init(s, p, 1);
	if (rc)
		return rc;
	if (c->kind == FISH_EXP_SPEED || c->kind == FISH_EXP_BURST) {
		rc = fish_exp_swim_up_trace(s, fp, c, &r->v_start_mps, &r->t_swim_s, r->v_up,
					    FISH_SWIM_UP_MAX, &r->n_up);
		if (rc)
			return rc;
	}
	double dur = c->turn_s;
	if (c->kind == FISH_EXP_BURST)
		dur = c->bursts * (c->burst_on_s + c->burst_off_s) + 3.0;
	long nsteps = lround(dur / c->dt_s), every = lround(c->trace_dt_s / c->dt_s);
	if (every < 1)
		every = 1;
	double th0 = s->q[2], x0 = s->q[0], y0 = s->q[1];
	double hx = cos(th0), hy = sin(th0);
	r->t180_s = -1;
	/* first-harmonic projections for the swim phase analysis */
	double br = 0, bi = 0, tr[FISH_MAX_SEG] = {0}, ti[FISH_MAX_SEG] = {0}, ar = 0, ai = 0;
	double xs = 0, ys = 0, ts = 0;
	fish_inputs in = {FISH_DRIVE_SPEED, 0, 0};
	for (long k = 0; k <= nsteps; k++) {
		double t = k * c->dt_s;
		fish_outputs o;
		fish_outputs_get(s, &o);
		/* positive wheel rate turns the body to negative theta */
		double dth = -(o.theta_rad - th0) / DEG;
		if (dth > r->dtheta_max_deg)
			r->dtheta_max_deg = dth;
		double lat = fabs(-(o.x_m - x0) * hy + (o.y_m - y0) * hx);
		if (r->t180_s < 0) {
			if (dth >= 180)
				r->t180_s = t;
			else if (lat > r->disp_bl)
				r->disp_bl = lat;
		}
		if (k % every == 0 && r->n < FISH_TRACE_MAX) {
			r->t[r->n] = t;
			r->dtheta[r->n] = dth;
			r->x[r->n] = o.x_m;
			r->y[r->n] = o.y_m;
			r->wheel[r->n] = o.wheel_rate_radps / DEG;
			r->n++;
		}
		if (c->kind == FISH_EXP_SWIM && t >= dur / 2) {
			double cw = cos(c->swim_nu_radps * t), sw = sin(c->swim_nu_radps * t);
			br += o.gyro_body_radps * cw, bi += o.gyro_body_radps * sw;
			for (int j = 0; j < p->n_seg; j++)
				tr[j] += o.gyro_tail_radps[j] * cw, ti[j] += o.gyro_tail_radps[j] * sw;
			double bl = p->n_seg ? o.beta_rad[p->n_seg - 1] : 0;
			ar += bl * cw, ai += bl * sw;
			if (ts == 0)
				xs = o.x_m, ys = o.y_m, ts = t;
		}
		if (k == nsteps)
			break;
		in.wheel_cmd_radps = turn_cmd(c, t);
		if (step(s, fp, &in, c->dt_s))
			return -EDOM;
	}
	r->dtheta_deg = r->n ? r->dtheta[r->n - 1] : 0;
	r->disp_bl /= p->length_total_m;
	if (c->kind == FISH_EXP_SWIM) {
		double nsamp = (nsteps - lround(dur / 2 / c->dt_s)) + 1;
		r->v_mean_mps = hypot(s->q[0] - xs, s->q[1] - ys) / (dur - ts);
		double pb = phase_of(br, bi);
		r->body_amp_deg = 2 * hypot(br, bi) / nsamp / c->swim_nu_radps / DEG;
		r->tail_amp_deg = 2 * hypot(ar, ai) / nsamp / DEG;
		for (int j = 0; j < p->n_seg; j++) {
			double d = (phase_of(tr[j], ti[j]) - pb) / DEG;
			d = fmod(d + 540.0, 360.0) - 180.0;
			r->phase_tail_deg[j] = fabs(d);
		}
	}
	return 0;
}
