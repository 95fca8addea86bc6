/* SPDX-License-Identifier: GPL-3.0-or-later */
/* manta_exp.c - reference controller and experiment runner (see manta_exp.h). */
#include "manta/manta_exp.h"

#include <math.h>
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
	double qa = fabs(q);
	if (y->t_s >= m->t0 && qa > res->pitch_rate_max_radps)
		res->pitch_rate_max_radps = qa;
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

/* Pitch radius over the run, from a second pass over the recorded maximum. */
static void radius_sample(const manta_outputs *y, double qthr, manta_exp_result *res)
{
	double q = fabs(y->w_b_radps[1]);
	if (q < qthr || q <= 0)
		return;
	const double *v = y->v_b_mps;
	double r = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) / q;
	if (res->pitch_radius_min_m == 0 || r < res->pitch_radius_min_m)
		res->pitch_radius_min_m = r;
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
	manta_inputs u;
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
		if (s.y.t_s > fmax(1.0, cfg->metric_t0_s))
			radius_sample(&s.y, 0.7 * res->pitch_rate_max_radps, res);
		if (cfg->rec && cfg->rec_every > 0 && k % cfg->rec_every == 0)
			cfg->rec(cfg->rec_ctx, &s.y, &u);
	}
	res->u_mean_mps = m.u_sum / fmax(m.n_win, 1);
	res->pitch_mean_rad = m.pitch_sum / fmax(m.n_win, 1);
	res->yaw_rate_radps = (m.yaw_unwrap - m.yaw_at_win) / m.win_s;
	res->rolled = fabs(res->pitch_turn_rad) > 1.5 * 3.141592653589793;
	res->crank_err_rms_rad = sqrt(m.e2 / fmax(m.n_e, 1));
	return 0;
}
