/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * ctrl_law.c - the pure parts of the control laws: PID with anti-windup,
 * encoder unwrapping, the G1/G2 phase references, the manta's crank, fin and
 * depth loops and the fish's wheel-speed strategies.  No I/O, no clock.
 */
#include "ctrl.h"

#include <math.h>
#include <string.h>

/* ---------------------------------------------------------------- PID */

void ctrl_pid_init(ctrl_pid *p, double kp, double ki, double kd, double out_min, double out_max)
{
	memset(p, 0, sizeof *p);
	p->kp = kp, p->ki = ki, p->kd = kd;
	p->out_min = out_min, p->out_max = out_max;
}

void ctrl_pid_reset(ctrl_pid *p)
{
	p->integ = 0;
	p->saturated = 0;
}

double ctrl_pid_step(ctrl_pid *p, double e, double de, double ff, double dt)
{
	double u0 = ff + p->kp * e + p->kd * de + p->ki * p->integ;
	/* conditional integration: not while the output is pinned and e pushes it further */
	int pinned_hi = u0 >= p->out_max && e > 0, pinned_lo = u0 <= p->out_min && e < 0;
	if (!pinned_hi && !pinned_lo && dt > 0)
		p->integ += e * dt;
	if (p->ki != 0) {
		/* the integral term alone never exceeds what the actuator can give */
		double lim_hi = p->out_max / p->ki, lim_lo = p->out_min / p->ki;
		if (p->ki < 0) {
			double t = lim_hi;
			lim_hi = lim_lo, lim_lo = t;
		}
		p->integ = fmin(lim_hi, fmax(lim_lo, p->integ));
	}
	double u = ff + p->kp * e + p->kd * de + p->ki * p->integ;
	p->saturated = u > p->out_max || u < p->out_min;
	return fmin(p->out_max, fmax(p->out_min, u));
}

/* ------------------------------------------------- crank phase, encoder */

int64_t ctrl_unwrap_step(ctrl_unwrap *u, int32_t raw)
{
	if (!u->have) {
		u->have = 1;
		u->acc = raw;
	} else {
		/* the difference modulo 2^32, as a signed step */
		uint32_t d = (uint32_t)raw - (uint32_t)u->last;
		u->acc += (int32_t)d;
	}
	u->last = raw;
	return u->acc;
}

double ctrl_counts_to_rad(int64_t counts, double cpr)
{
	return (double)counts * CTRL_TWO_PI / cpr;
}

double ctrl_wrap_pi(double x)
{
	double r = remainder(x, CTRL_TWO_PI);
	return r <= -CTRL_TWO_PI / 2 ? r + CTRL_TWO_PI : r;
}

void ctrl_beta_refs(double phi_rad, double beta_rad, double *g1_rad, double *g2_rad)
{
	*g2_rad = phi_rad;
	*g1_rad = phi_rad + beta_rad;
}

double ctrl_turn_offset(double ref_rad, double meas_rad)
{
	double d = meas_rad - ref_rad;
	return d - ctrl_wrap_pi(d);
}

/* ---------------------------------------------------------- the manta */

void mlaw_gains_default(mlaw_gains *g)
{
	/* The plant engineer's loop (plant/manta/MODEL.md): V = k N w_ref + 30 e + 40 int e,
	 * k N = 0.0105 N m/A x 90 = 0.945 V s/rad, supply 8.4 V (2S). */
	*g = (mlaw_gains){
		.kp_v_per_rad = 30.0,
		.ki_v_per_rads = 40.0,
		.kd_vs_per_rad = 0.0,
		.kff_vs_per_rad = 0.945,
		.v_max_v = 8.4,
		/* buoyancy: +90 deg of servo = +25 mL = 0.25 N down; body drag ~8 N/(m/s)^2 */
		.depth_kp_deg_per_m = 60.0,
		.depth_ki_deg_per_ms = 4.0,
		.depth_kd_degs_per_m = 150.0,
		.depth_tau_s = 0.3,
		.b0_deg = 90.0,
		.b_lo_deg = 0.0,
		.b_hi_deg = 180.0,
		.psi_ramp_s = 0.5,
	};
}

void mlaw_init(mlaw *c, const mlaw_gains *g)
{
	memset(c, 0, sizeof *c);
	c->g = *g;
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		ctrl_pid_init(&c->motor[j], g->kp_v_per_rad, g->ki_v_per_rads, g->kd_vs_per_rad,
			      -g->v_max_v, g->v_max_v);
	double span = g->b_hi_deg - g->b_lo_deg;
	ctrl_pid_init(&c->depth, g->depth_kp_deg_per_m, g->depth_ki_deg_per_ms,
		      g->depth_kd_degs_per_m, -span, span);
	c->psi_b_rad = NAN;
}

void mlaw_reset(mlaw *c)
{
	c->anchored = 0;
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		ctrl_pid_reset(&c->motor[j]);
	ctrl_pid_reset(&c->depth);
	c->have_prev_depth = 0;
}

/* The four crank references from the common phase (L2 and R2 run at phi). */
static void crank_refs(const mlaw *c, const mlaw_sp *sp, double ref[MLAW_N_MOTORS])
{
	ctrl_beta_refs(c->phi_rad, sp->beta_rad[0], &ref[MLAW_L1], &ref[MLAW_L2]);
	ctrl_beta_refs(c->phi_rad, sp->beta_rad[1], &ref[MLAW_R1], &ref[MLAW_R2]);
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		ref[j] += c->turn_off_rad[j];
}

/* First feedback: the phase starts at L2's crank angle, every crank keeps its turn. */
static void anchor(mlaw *c, const mlaw_sp *sp, const double pos[MLAW_N_MOTORS])
{
	double ref[MLAW_N_MOTORS];
	memset(c->turn_off_rad, 0, sizeof c->turn_off_rad);
	c->phi_rad = pos[MLAW_L2];
	crank_refs(c, sp, ref);
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		c->turn_off_rad[j] = ctrl_turn_offset(ref[j], pos[j]);
		c->prev_pos_rad[j] = pos[j];
	}
	c->anchored = 1;
}

/* psi_b: spread a change over psi_ramp_s along the shorter way round. */
static double psi_bias(mlaw *c, double target)
{
	if (isnan(c->psi_b_rad) || c->g.psi_ramp_s <= 0) {
		c->psi_b_from_rad = c->psi_b_to_rad = c->psi_b_rad = target;
		return target;
	}
	if (target != c->psi_b_to_rad) {
		c->psi_b_from_rad = c->psi_b_rad;
		c->psi_b_to_rad = target;
		c->psi_b_t_s = c->t_s;
	}
	double a = fmin(1.0, (c->t_s - c->psi_b_t_s) / c->g.psi_ramp_s);
	c->psi_b_rad = c->psi_b_from_rad + a * ctrl_wrap_pi(c->psi_b_to_rad - c->psi_b_from_rad);
	return c->psi_b_rad;
}

/* Depth hold: deeper than wanted -> empty the reservoirs (smaller angle). */
static double depth_servo(mlaw *c, const mlaw_sp *sp, const mlaw_fb *fb, double dt)
{
	const mlaw_gains *g = &c->g;
	if (isnan(sp->depth_m) || !fb->have_depth) {
		ctrl_pid_reset(&c->depth);
		c->have_prev_depth = 0;
		return g->b0_deg;
	}
	/* the depth rate through a first-order filter: the Depth frame comes at its own
	 * cycle (repeated values between) and the pressure has sensor noise */
	if (c->have_prev_depth && dt > 0) {
		double raw = (fb->depth_m - c->prev_depth_m) / dt;
		c->depth_rate_mps += dt / (g->depth_tau_s + dt) * (raw - c->depth_rate_mps);
	} else {
		c->depth_rate_mps = 0;
	}
	double rate = c->depth_rate_mps;
	c->prev_depth_m = fb->depth_m;
	c->have_prev_depth = 1;
	c->depth.out_min = g->b_lo_deg - g->b0_deg;
	c->depth.out_max = g->b_hi_deg - g->b0_deg;
	double e = sp->depth_m - fb->depth_m;   /* > 0: too shallow, take water in */
	return g->b0_deg + ctrl_pid_step(&c->depth, e, -rate, 0, dt);
}

void mlaw_step(mlaw *c, const mlaw_sp *sp, const mlaw_fb *fb, double dt_s, mlaw_out *out)
{
	double w = CTRL_TWO_PI * sp->f_hz;
	memset(out, 0, sizeof *out);
	c->t_s += dt_s;
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		out->pos_rad[j] = ctrl_counts_to_rad(fb->counts[j], fb->cpr);
	if (fb->have_enc) {
		if (!c->anchored)
			anchor(c, sp, out->pos_rad);
		else
			c->phi_rad += w * dt_s;
		crank_refs(c, sp, out->ref_rad);
		for (int j = 0; j < MLAW_N_MOTORS; j++) {
			double e = out->ref_rad[j] - out->pos_rad[j];
			double vel = dt_s > 0 ? (out->pos_rad[j] - c->prev_pos_rad[j]) / dt_s : w;
			c->prev_pos_rad[j] = out->pos_rad[j];
			out->v[j] = ctrl_pid_step(&c->motor[j], e, w - vel,
						  c->g.kff_vs_per_rad * w, dt_s);
		}
		out->motors_on = 1;
	}
	out->beta_meas_rad[0] = ctrl_wrap_pi(out->pos_rad[MLAW_L1] - out->pos_rad[MLAW_L2]);
	out->beta_meas_rad[1] = ctrl_wrap_pi(out->pos_rad[MLAW_R1] - out->pos_rad[MLAW_R2]);
	/* Eq. (4): psi = psi_m sin(2 pi f t + psi_b) with 2 pi f t the crank phase;
	 * P1 (left) swings by psi, P2 (right) by -psi. */
	double psi = sp->psi_m_rad * sin(c->phi_rad + psi_bias(c, sp->psi_b_rad));
	out->servo_rad[MLAW_P1] = psi;
	out->servo_rad[MLAW_P2] = -psi;
	double b = depth_servo(c, sp, fb, dt_s) * CTRL_DEG;
	out->servo_rad[MLAW_B1] = out->servo_rad[MLAW_B2] = b;
	out->servo_rad[MLAW_T] = sp->tail_rad;
}

/* ----------------------------------------------------------- the fish */

void flaw_gains_default(flaw_gains *g)
{
	/* plant/fish: k_e = 0.513 V s/rad (7.4 V gives 825 deg/s against the bearing
	 * friction), R = 30 ohm; the plant's own speed mode uses 0.5 duty per rad/s
	 * = 3.7 V/(rad/s). */
	*g = (flaw_gains){
		.kp_v_per_radps = 3.7,
		.ki_v_per_rad = 20.0,
		.kff_vs_per_rad = 0.513,
		.v_max_v = 7.4,
	};
}

double flaw_ref(const flaw_sp *sp, double t_s)
{
	double t = t_s - sp->t0_s;
	switch (sp->mode) {
	case FLAW_SPIN:
		return sp->omega_radps;
	case FLAW_SINE:
		return sp->amp_radps * sin(sp->nu_radps * t);
	case FLAW_BURST: {
		double cyc = sp->t_on_s + sp->t_off_s;
		if (cyc <= 0)
			return sp->omega_radps;
		return fmod(fmax(t, 0), cyc) < sp->t_on_s ? sp->omega_radps : 0;
	}
	case FLAW_REST:
	default:
		return 0;
	}
}
