/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_exp.c - reference controller and experiment runner (see manta_exp.h). */
#include "manta/manta_exp.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define TWO_PI 6.283185307179586

void manta_exp_cfg_default(manta_exp_cfg *c, double f_hz, double beta_rad)
{
	memset(c, 0, sizeof *c);
	c->f_hz[0] = c->f_hz[1] = f_hz;
	c->beta_rad[0] = c->beta_rad[1] = beta_rad;
	c->t_end_s = 10.0;
	c->dt_s = 1e-3;
}

void manta_ctrl_init(manta_ctrl *c)
{
	memset(c, 0, sizeof *c);
	c->kp_v_per_rad = 30.0;
	c->ki_v_per_rads = 40.0;
	c->kff_vs_per_rad = 0.945;  /* back-EMF constant at the crank */
}

void manta_ctrl_update(manta_ctrl *c, const manta_params *p, const manta_outputs *y,
		       const double phi_ref[MANTA_N_MOTORS], double w_ref_radps[2], double dt,
		       manta_inputs *u)
{
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		double phi = (double)y->enc_counts[j] * TWO_PI / p->motor.enc_cpr;
		double e = phi_ref[j] - phi;
		double v = c->kff_vs_per_rad * w_ref_radps[j / 2] + c->kp_v_per_rad * e +
			   c->ki_v_per_rads * c->integ[j];
		double vmax = p->motor.v_max_v;
		if (fabs(v) < vmax)           /* anti-windup: integrate only unsaturated */
			c->integ[j] += e * dt;
		u->motor_v[j] = fmin(vmax, fmax(-vmax, v));
	}
}

/* Per-run bookkeeping of the metrics. */
typedef struct meter {
	double win_s, t_end;
	double u_sum, pitch_sum, n_win;
	double yaw0, yaw_prev, yaw_unwrap, yaw_at_win;
	int win_started;
	double q_max, e2, n_e, t0;
} meter;

double manta_exp_horiz_speed(const manta_outputs *y)
{
	double r0 = y->q_wb[0], r1 = y->q_wb[1], r2 = y->q_wb[2], r3 = y->q_wb[3];
	double r[6] = {1 - 2 * (r2 * r2 + r3 * r3), 2 * (r1 * r2 - r0 * r3), 2 * (r1 * r3 + r0 * r2),
		       2 * (r1 * r2 + r0 * r3), 1 - 2 * (r1 * r1 + r3 * r3), 2 * (r2 * r3 - r0 * r1)};
	const double *v = y->v_b_mps;
	double vx = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
	double vy = r[3] * v[0] + r[4] * v[1] + r[5] * v[2];
	return hypot(vx, vy);
}

/* Pitch over the full circle, atan2(-R31, R33): a dive past the vertical reads
 * beyond -90 deg instead of folding back as asin does. */
double manta_exp_pitch_full(const manta_outputs *y)
{
	const double *q = y->q_wb;
	double r31 = 2 * (q[1] * q[3] - q[0] * q[2]), r33 = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
	return atan2(-r31, r33);
}

static void meter_sample(meter *m, const manta_outputs *y, double dt, manta_exp_result *res)
{
	double yaw = y->rpy_rad[2];
	m->yaw_unwrap += remainder(yaw - m->yaw_prev, TWO_PI);
	m->yaw_prev = yaw;
	double u = manta_exp_horiz_speed(y);
	res->u_max_mps = fmax(res->u_max_mps, u);
	double q = y->w_b_radps[1];
	res->pitch_turn_rad += q * dt;
	if (y->t_s >= m->t0) {
		res->pitch_rate_max_radps = fmax(res->pitch_rate_max_radps, fabs(q));
		res->pitch_rate_down_max_radps = fmax(res->pitch_rate_down_max_radps, -q);
	}
	if (y->t_s > m->t_end - m->win_s - 1e-9) {
		if (!m->win_started) {
			m->win_started = 1;
			m->yaw_at_win = m->yaw_unwrap;
		}
		m->u_sum += u;
		m->pitch_sum += manta_exp_pitch_full(y);
		m->n_win += 1;
	}
}

/*
 * Pitch radius: the radius of the path of the body, as the paper reads it off
 * the roll of Fig. 16.  The centre of mass heaves and surges at the flapping
 * frequency, so the path is first averaged over one flapping period T: with
 * p_bar(t) the mean position over [t - T, t], its velocity is
 * (p(t) - p(t - T)) / T.  The radius is that of the averaged path in the
 * vertical plane of the heading, R = |v_bar| / |d chi_bar / dt| (chi_bar its
 * flight-path angle, differenced over 0.1 s), and the reported minimum is
 * taken while the period-mean nose-down pitch rate is at least half its
 * maximum (the roll itself, not the slow ends of a transition).
 */
#define RAD_RING 1024   /* samples per period, at 100 Hz: f >= 0.1 Hz */
#define RAD_KEEP 4096   /* samples after metric_t0 kept for the second pass */
#define RAD_EVERY_S 0.01
typedef struct radius_meter {
	int period, n, lag, kept;
	double ts;                             /* sample spacing [s] */
	double h0[2];                          /* heading at metric_t0 (horizontal unit) */
	double h[RAD_RING], z[RAD_RING], th[RAD_RING];
	double chi_prev[16];
	double r[RAD_KEEP], qbar[RAD_KEEP];
} radius_meter;

static void radius_sample(radius_meter *rm, const manta_outputs *y, double theta)
{
	int k = rm->n % RAD_RING, k0 = (rm->n - rm->period + RAD_RING) % RAD_RING;
	if (rm->n == 0) {
		const double *q = y->q_wb;
		double r11 = 1 - 2 * (q[2] * q[2] + q[3] * q[3]), r21 = 2 * (q[1] * q[2] + q[0] * q[3]);
		double n = hypot(r11, r21);
		rm->h0[0] = n > 0 ? r11 / n : 1, rm->h0[1] = n > 0 ? r21 / n : 0;
	}
	rm->h[k] = rm->h0[0] * y->p_w_m[0] + rm->h0[1] * y->p_w_m[1];
	rm->z[k] = y->p_w_m[2];
	rm->th[k] = theta;
	if (rm->n++ < rm->period)
		return;
	double tp = rm->period * rm->ts;
	double vh = (rm->h[k] - rm->h[k0]) / tp, vz = (rm->z[k] - rm->z[k0]) / tp;
	double qbar = (rm->th[k] - rm->th[k0]) / tp;
	double chi = atan2(-vz, vh);
	int j = rm->n % rm->lag;
	double chi_old = rm->chi_prev[j];
	rm->chi_prev[j] = chi;
	if (rm->n < rm->period + rm->lag + 1 || rm->kept >= RAD_KEEP)
		return;
	double dchi = fabs(remainder(chi - chi_old, TWO_PI)) / (rm->lag * rm->ts);
	rm->r[rm->kept] = dchi > 0 ? hypot(vh, vz) / dchi : INFINITY;
	rm->qbar[rm->kept] = -qbar;   /* nose-down positive: the forward roll */
	rm->kept++;
}

static double radius_min(const radius_meter *rm)
{
	double qmax = 0, rmin = NAN;
	for (int k = 0; k < rm->kept; k++)
		qmax = fmax(qmax, rm->qbar[k]);
	if (qmax <= 0)
		return NAN;
	for (int k = 0; k < rm->kept; k++)
		if (rm->qbar[k] >= 0.5 * qmax && !(rm->r[k] >= rmin))
			rmin = rm->r[k];
	return rmin;
}

static double psi_bias(const manta_exp_cfg *c, double t)
{
	double b = c->psi_b_rad;
	for (int i = 0; i < c->n_switch && i < 4; i++) {
		if (t < c->switch_t_s[i])
			break;
		double a = fmin(1.0, (t - c->switch_t_s[i]) / 0.5);
		double d = remainder(c->switch_psi_b_rad[i] - b, TWO_PI);
		b += a * d;
	}
	return b;
}

static void references(const manta_exp_cfg *c, double t, double phi[MANTA_N_MOTORS],
		       double w[2], manta_inputs *u)
{
	for (int side = 0; side < 2; side++) {
		w[side] = TWO_PI * c->f_hz[side];
		phi[2 * side] = w[side] * t + c->beta_rad[side];
		phi[2 * side + 1] = w[side] * t;
	}
	double f = 0.5 * (c->f_hz[0] + c->f_hz[1]);
	double psi = c->psi_m_rad * sin(TWO_PI * f * t + psi_bias(c, t));
	u->servo_cmd_rad[MANTA_P1] = psi;
	u->servo_cmd_rad[MANTA_P2] = -psi;
}

int manta_exp_run(const manta_params *p, const manta_exp_cfg *cfg, manta_exp_result *res)
{
	manta_state s;
	manta_ctrl ctl;
	manta_inputs u = {0};
	double phi[MANTA_N_MOTORS], w[2];
	int rc = manta_init(&s, p, 0.75);
	if (rc)
		return rc;
	memset(res, 0, sizeof *res);
	memset(&u, 0, sizeof u);
	manta_ctrl_init(&ctl);
	u.servo_cmd_rad[MANTA_B1] = s.servo_rad[MANTA_B1];
	u.servo_cmd_rad[MANTA_B2] = s.servo_rad[MANTA_B2];
	references(cfg, 0, phi, w, &u);
	for (int j = 0; j < MANTA_N_MOTORS; j++)
		s.x.crank_rad[j] = phi[j];
	manta_step(&s, &u, cfg->dt_s);   /* settle the encoder history */
	s.t_s = 0;
	double fmin_hz = fmin(cfg->f_hz[0], cfg->f_hz[1]);
	meter m = {.win_s = 3.0 / fmax(fmin_hz, 0.1), .t_end = cfg->t_end_s, .t0 = cfg->metric_t0_s};
	static _Thread_local radius_meter rm;
	int every = (int)fmax(1.0, round(RAD_EVERY_S / cfg->dt_s));
	double fmean = 0.5 * (cfg->f_hz[0] + cfg->f_hz[1]);
	memset(&rm, 0, offsetof(radius_meter, h));
	rm.ts = every * cfg->dt_s;
	rm.period = (int)fmin(RAD_RING - 1, fmax(2.0, round(1.0 / (fmax(fmean, 0.1) * rm.ts))));
	rm.lag = 10;
	long n = lround(cfg->t_end_s / cfg->dt_s);
	for (long k = 0; k < n; k++) {
		double t = k * cfg->dt_s;
		references(cfg, t, phi, w, &u);
		manta_ctrl_update(&ctl, p, &s.y, phi, w, cfg->dt_s, &u);
		if ((rc = manta_step(&s, &u, cfg->dt_s)))
			return rc;
		meter_sample(&m, &s.y, cfg->dt_s, res);
		for (int j = 0; j < MANTA_N_MOTORS; j++) {
			double e = phi[j] + w[j / 2] * cfg->dt_s - s.y.crank_rad[j];
			m.e2 += e * e, m.n_e += 1;
			res->i_peak_a = fmax(res->i_peak_a, fabs(s.y.motor_i_a[j]));
		}
		if (s.y.t_s >= cfg->metric_t0_s && k % every == 0)
			radius_sample(&rm, &s.y, res->pitch_turn_rad);
		if (cfg->rec && cfg->rec_every > 0 && k % cfg->rec_every == 0)
			cfg->rec(cfg->rec_ctx, &s.y, &u);
	}
	res->u_mean_mps = m.u_sum / fmax(m.n_win, 1);
	res->pitch_mean_rad = m.pitch_sum / fmax(m.n_win, 1);
	res->yaw_rate_radps = (m.yaw_unwrap - m.yaw_at_win) / m.win_s;
	res->pitch_radius_min_m = radius_min(&rm);
	res->rolled = fabs(res->pitch_turn_rad) > 1.5 * 3.141592653589793;
	res->crank_err_rms_rad = sqrt(m.e2 / fmax(m.n_e, 1));
	return 0;
}
