/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_step.c - one tick of the manta plant, a fixed pipeline:
 *   delayed commands -> servos (rate limit, deadband) -> reservoirs (mass,
 *   centre of gravity) -> motor currents -> RK4 of body and cranks ->
 *   encoders, IMU, pressure.
 *
 * Integrator: classical RK4 at the 1 kHz tick.  The fastest mechanical mode is
 * the crank loop (|lambda| ~ 50 1/s), far inside RK4's stability region
 * (|lambda dt| < 2.78); the armature current (L/R = 0.2 ms) is stiff at this
 * tick, so it is advanced apart by its exact exponential with the crank rate
 * frozen over the tick (Lie splitting, first order in that coupling only).
 * Servo angles move linearly over a tick at their slew rate.
 */
#include "manta/manta_internal.h"
#include "manta/manta_body.h"
#include "manta/manta_vec.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

/* What stays fixed while RK4 evaluates the derivative over one tick. */
typedef struct tick_ctx {
	const manta_params *p;
	manta_mass mass;
	double tau_motor[MANTA_N_MOTORS];   /* gearbox output torque [N m] */
	double psi0[2], psid[2];            /* fin yaw at tick start, rate */
	double tail_rad;
	/* filled by the last derivative evaluation */
	double f_fin[3], m_fin[3], q_crank[MANTA_N_MOTORS];
} tick_ctx;

/* Weight and buoyancy, body frame, about the origin. */
static void gravity_wrench(const tick_ctx *c, const double g_b[3], double f[3], double m[3])
{
	const manta_body_params *b = &c->p->body;
	const manta_ext_params *e = &c->p->ext;
	double fw[3], fb[3], t[3];
	double rb[3] = {e->cb_off_m[0], e->cb_off_m[1], -b->rb_up_m + e->cb_off_m[2]};
	double mb = b->mass_kg * (1.0 + e->buoy_excess);
	for (int j = 0; j < 3; j++)
		fw[j] = c->mass.m_kg * g_b[j], fb[j] = -mb * g_b[j];
	v3_axpy(fw, 1.0, fb, f);
	v3_cross(c->mass.r_g_m, fw, m);
	v3_cross(rb, fb, t);
	v3_axpy(m, 1.0, t, m);
}

/* Tail fin: a flap at x_t deflected by the T servo; lift on the surge speed. */
static void tail_wrench(const tick_ctx *c, const double v_b[3], double f[3], double m[3])
{
	const manta_body_params *b = &c->p->body;
	double u = v_b[0];
	double lift = 0.5 * b->rho_kgpm3 * b->tail_area_m2 * b->tail_cl_per_rad * c->tail_rad *
		      u * fabs(u);
	v3_set(f, 0, 0, -lift);
	v3_set(m, 0, b->tail_x_m * lift, 0);   /* r x F with r = (x_t, 0, 0) */
}

/* Crank equation at the gearbox output. */
static double crank_accel(const tick_ctx *c, int j, double w, double q)
{
	const manta_motor_params *mp = &c->p->motor;
	double j_eq = mp->gear_ratio * mp->gear_ratio * mp->j_rotor_kgm2 + mp->j_crank_kgm2;
	double fr = mp->b_nms * w + mp->tau_c_nm * w / sqrt(w * w + 0.0025);  /* smooth sign, 0.05 rad/s */
	return (c->tau_motor[j] - fr + q) / j_eq;
}

/* State derivative at time t0 + tau. */
static void deriv(tick_ctx *c, double tau, const manta_x *x, manta_x *dx)
{
	const manta_params *p = c->p;
	double r[9], g_b[3], f[3] = {0, 0, 0}, m[3] = {0, 0, 0}, ft[3], mt[3];
	quat_to_dcm(x->q_wb, r);
	m3_tmul(r, (double[3]){0, 0, p->body.g_mps2}, g_b);
	memset(c->q_crank, 0, sizeof c->q_crank);
	if (p->hydro_on) {
		double psi[2] = {c->psi0[0] + c->psid[0] * tau, c->psi0[1] + c->psid[1] * tau};
		/* a water current (fault.current): the fluid forces see the body's
		 * velocity relative to the water; the kinematics its own */
		const manta_x *xf = x;
		manta_x xr;
		const double *cw = p->ext.current_w_mps;
		if (cw[0] != 0 || cw[1] != 0 || cw[2] != 0) {
			double cb[3];
			m3_tmul(r, cw, cb);
			xr = *x;
			for (int j = 0; j < 3; j++)
				xr.v_b_mps[j] -= cb[j];
			xf = &xr;
		}
		manta_fin_wrench(p, xf, psi, c->psid, c->f_fin, c->m_fin, c->q_crank);
		manta_body_drag(p, xf->v_b_mps, x->w_b_radps, ft, mt);
		v3_axpy(c->f_fin, 1.0, ft, f);
		v3_axpy(c->m_fin, 1.0, mt, m);
		tail_wrench(c, xf->v_b_mps, ft, mt);
		v3_axpy(f, 1.0, ft, f);
		v3_axpy(m, 1.0, mt, m);
	}
	m[2] += p->ext.dist_yaw_nm;
	if (p->gravity_on) {
		gravity_wrench(c, g_b, ft, mt);
		v3_axpy(f, 1.0, ft, f);
		v3_axpy(m, 1.0, mt, m);
	}
	manta_body_accel(p, &c->mass, x->v_b_mps, x->w_b_radps, f, m, dx->v_b_mps, dx->w_b_radps);
	m3_mul(r, x->v_b_mps, dx->p_w_m);
	const double *q = x->q_wb, *w = x->w_b_radps;
	dx->q_wb[0] = -0.5 * (q[1] * w[0] + q[2] * w[1] + q[3] * w[2]);
	dx->q_wb[1] = 0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]);
	dx->q_wb[2] = 0.5 * (q[0] * w[1] + q[3] * w[0] - q[1] * w[2]);
	dx->q_wb[3] = 0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0]);
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		int held = p->ext.locked[j] >= 0.5;   /* a locked rotor: fault.locked */
		dx->crank_rad[j] = held ? 0 : x->crank_radps[j];
		dx->crank_radps[j] = held ? 0 : crank_accel(c, j, x->crank_radps[j], c->q_crank[j]);
	}
}

static void axpy_x(const manta_x *a, double k, const manta_x *b, manta_x *r)
{
	const double *pa = (const double *)a, *pb = (const double *)b;
	double *pr = (double *)r;
	for (size_t i = 0; i < MANTA_NX; i++)
		pr[i] = pa[i] + k * pb[i];
}

static void rk4(tick_ctx *c, manta_x *x, double dt)
{
	manta_x k1, k2, k3, k4, t;
	deriv(c, 0, x, &k1);
	axpy_x(x, 0.5 * dt, &k1, &t);
	deriv(c, 0.5 * dt, &t, &k2);
	axpy_x(x, 0.5 * dt, &k2, &t);
	deriv(c, 0.5 * dt, &t, &k3);
	axpy_x(x, dt, &k3, &t);
	deriv(c, dt, &t, &k4);
	double *px = (double *)x;
	const double *a = (double *)&k1, *b = (double *)&k2, *d = (double *)&k3, *e = (double *)&k4;
	for (size_t i = 0; i < MANTA_NX; i++)
		px[i] += dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * d[i] + e[i]);
	double n = sqrt(v3_dot(&x->q_wb[1], &x->q_wb[1]) + x->q_wb[0] * x->q_wb[0]);
	for (int i = 0; i < 4; i++)
		x->q_wb[i] /= n;
}

/* The commands as the actuators see them: the transport-delay extension.  A
 * delay between whole ticks interpolates linearly between the two commands
 * around it, so the delay is a smooth parameter and not only a whole number
 * of ticks. */
static const manta_inputs *delayed(manta_state *s, const manta_inputs *u, double dt,
				   manta_inputs *buf)
{
	double d = s->p.ext.delay_s / dt;
	if (!(d > 1e-9))
		return u;
	if (d > MANTA_DELAY_MAX - 2)
		d = MANTA_DELAY_MAX - 2;
	if (!s->delay_primed) {   /* before any history: the first command held */
		for (unsigned k = 0; k < MANTA_DELAY_MAX; k++)
			s->delay[k] = *u;
		s->delay_primed = 1;
	}
	s->delay_head = (s->delay_head + 1) % MANTA_DELAY_MAX;
	s->delay[s->delay_head] = *u;
	unsigned d0 = (unsigned)d;
	double w = d - d0;
	const manta_inputs *a = &s->delay[(s->delay_head + MANTA_DELAY_MAX - d0) % MANTA_DELAY_MAX];
	const manta_inputs *b = &s->delay[(s->delay_head + MANTA_DELAY_MAX - d0 - 1) % MANTA_DELAY_MAX];
	if (w < 1e-12)
		return a;
	const double *pa = (const double *)a, *pb = (const double *)b;
	double *o = (double *)buf;
	for (size_t k = 0; k < sizeof *buf / sizeof(double); k++)
		o[k] = (1 - w) * pa[k] + w * pb[k];
	return buf;
}

/* Servo: first-order position loop, slew-rate limit, deadband, travel stops. */
static void servo_rate(const manta_servo_params *sp, double pos, double cmd, double *rate)
{
	cmd = fmin(sp->hi_rad, fmax(sp->lo_rad, cmd));
	double err = cmd - pos;
	if (fabs(err) <= sp->deadband_rad) {
		*rate = 0;
		return;
	}
	*rate = fmin(sp->rate_max_radps, fmax(-sp->rate_max_radps, err / sp->tau_s));
}

/* Armature current over one tick (exact for a frozen crank rate) and the
 * resulting gearbox output torque, with current and torque limits. */
static void motors(manta_state *s, const manta_inputs *u, double dt, tick_ctx *c)
{
	const manta_motor_params *mp = &s->p.motor;
	double a = exp(-mp->r_ohm * dt / mp->l_h);
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		double v = fmin(mp->v_max_v, fmax(-mp->v_max_v, u->motor_v[j]));
		if (u->motor_mode[j] == MANTA_MOTOR_BRAKE)
			v = 0; /* the armature shorted */
		double emf = mp->kt_nm_per_a * mp->gear_ratio * s->x.crank_radps[j];
		double iss = (v - emf) / mp->r_ohm;
		/* open: the current dies through the driver's freewheel within a
		 * few L/R (0.2 ms), well inside a tick */
		double i = u->motor_mode[j] == MANTA_MOTOR_COAST ? 0 : iss + (s->motor_i_a[j] - iss) * a;
		i = fmin(mp->i_max_a, fmax(-mp->i_max_a, i));
		s->motor_i_a[j] = i;
		double tau = mp->eta * mp->gear_ratio * mp->kt_nm_per_a * i;
		double tmax = s->p.ext.tau_max_nm;
		c->tau_motor[j] = fmin(tmax, fmax(-tmax, tau));
	}
}

static double fill_of(const manta_servo_params *sp, double pos)
{
	return (pos - sp->lo_rad) / (sp->hi_rad - sp->lo_rad);
}

static void sensors(manta_state *s, const double v_w0[3], double dt);

int manta_step(manta_state *s, const manta_inputs *u_in, double dt)
{
	if (!(dt > 0 && dt <= 0.01) || s->p.fin.n_strips < 1 ||
	    s->p.fin.n_strips > MANTA_N_STRIPS_MAX)
		return -EINVAL;
	manta_inputs ubuf;
	const manta_inputs *u = delayed(s, u_in, dt, &ubuf);
	tick_ctx c = {.p = &s->p};
	for (int k = 0; k < MANTA_N_SERVOS; k++)
		servo_rate(&s->p.servo[k], s->servo_rad[k], u->servo_cmd_rad[k], &s->servo_radps[k]);
	double fill[2] = {fill_of(&s->p.servo[MANTA_B1], s->servo_rad[MANTA_B1]),
			  fill_of(&s->p.servo[MANTA_B2], s->servo_rad[MANTA_B2])};
	manta_mass_props(&s->p, fill, &c.mass);
	for (int side = 0; side < 2; side++) {
		c.psi0[side] = s->servo_rad[MANTA_P1 + side];
		c.psid[side] = s->servo_radps[MANTA_P1 + side];
	}
	c.tail_rad = s->servo_rad[MANTA_T];
	for (int j = 0; j < MANTA_N_MOTORS; j++)
		if (s->p.ext.locked[j] >= 0.5)
			s->x.crank_radps[j] = 0;   /* held at rest: no back-EMF, the stall current */
	motors(s, u, dt, &c);
	double r[9], v_w0[3];
	quat_to_dcm(s->x.q_wb, r);
	m3_mul(r, s->x.v_b_mps, v_w0);
	rk4(&c, &s->x, dt);
	for (int k = 0; k < MANTA_N_SERVOS; k++)
		s->servo_rad[k] += s->servo_radps[k] * dt;
	s->t_s += dt;
	memcpy(s->y.fin_f_b_n, c.f_fin, sizeof c.f_fin);
	memcpy(s->y.fin_m_b_nm, c.m_fin, sizeof c.m_fin);
	memcpy(s->y.crank_load_nm, c.q_crank, sizeof c.q_crank);
	s->y.mass_kg = c.mass.m_kg;
	sensors(s, v_w0, dt);
	return 0;
}

/* One sample of sensor channel k's noise of stationary SD sd: white, or AR(1)
 * with the configured lag-1 correlation. */
static double noise(manta_state *s, plant_rng *g, int k, double sd)
{
	if (!(sd > 0))
		return 0;
	double a = s->p.sensor.ar1, w = plant_rng_normal(g);
	if (!(a > 0))
		return sd * w;
	s->nz[k] = a * s->nz[k] + sqrt(1 - a * a) * w;
	return sd * s->nz[k];
}

/* Encoders, IMU and pressure sensor, then the truth fields. */
static void sensors(manta_state *s, const double v_w0[3], double dt)
{
	const manta_params *p = &s->p;
	const manta_sensor_params *sp = &p->sensor;
	manta_outputs *y = &s->y;
	double r[9], v_w[3], a_w[3], ps[3];
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		int64_t n = (int64_t)floor(s->x.crank_rad[j] / TWO_PI * p->motor.enc_cpr);
		y->enc_counts[j] = n;
		y->enc_vel_radps[j] = (double)(n - s->enc_prev[j]) * TWO_PI / p->motor.enc_cpr / dt;
		if (sp->ideal) {   /* the mean crank rate over the tick, unquantized */
			y->enc_counts[j] = (int64_t)llround(s->x.crank_rad[j] / TWO_PI * p->motor.enc_cpr);
			y->enc_vel_radps[j] = (s->x.crank_rad[j] - s->crank_prev[j]) / dt;
		}
		s->enc_prev[j] = n;
		s->crank_prev[j] = s->x.crank_rad[j];
		y->motor_i_a[j] = s->motor_i_a[j] + noise(s, &s->baro_rng, 10 + j, sp->i_noise_a);
		y->crank_rad[j] = s->x.crank_rad[j];
		y->crank_radps[j] = s->x.crank_radps[j];
	}
	memcpy(y->servo_pos_rad, s->servo_rad, sizeof s->servo_rad);
	quat_to_dcm(s->x.q_wb, r);
	m3_mul(r, s->x.v_b_mps, v_w);
	for (int j = 0; j < 3; j++)
		a_w[j] = (v_w[j] - v_w0[j]) / dt - (j == 2) * p->body.g_mps2 * p->gravity_on;
	m3_tmul(r, a_w, y->imu_f_b_mps2);
	for (int j = 0; j < 3; j++) {
		y->imu_f_b_mps2[j] += s->acc_bias[j] + p->ext.acc_bias[j] +
				      noise(s, &s->imu_rng, j, sp->acc_noise_mps2);
		y->imu_w_b_radps[j] = s->x.w_b_radps[j] + s->gyro_bias[j] + p->ext.gyro_bias[j] +
				      noise(s, &s->imu_rng, 3 + j, sp->gyro_noise_radps);
	}
	m3_mul(r, sp->p_sensor_b_m, ps);
	double depth = s->x.p_w_m[2] + ps[2];
	double rg = p->body.rho_kgpm3 * p->body.g_mps2;
	y->pressure_pa = sp->p_atm_pa + rg * (depth + p->ext.depth_bias_m) +
			 noise(s, &s->baro_rng, 9, sp->p_noise_pa);
	y->depth_m = (y->pressure_pa - sp->p_atm_pa) / rg;
	y->t_s = s->t_s;
	memcpy(y->p_w_m, s->x.p_w_m, sizeof y->p_w_m);
	memcpy(y->q_wb, s->x.q_wb, sizeof y->q_wb);
	memcpy(y->v_b_mps, s->x.v_b_mps, sizeof y->v_b_mps);
	memcpy(y->w_b_radps, s->x.w_b_radps, sizeof y->w_b_radps);
	y->rpy_rad[0] = atan2(r[7], r[8]);
	y->rpy_rad[1] = asin(fmax(-1.0, fmin(1.0, -r[6])));
	y->rpy_rad[2] = atan2(r[3], r[0]);
	for (int j = 0; j < 3; j++)   /* the AHRS estimate: truth + its noise */
		y->att_rad[j] = y->rpy_rad[j] + noise(s, &s->imu_rng, 6 + j, sp->att_noise_rad);
}

/* Does the four-bar close over a whole crank turn? */
static int linkage_ok(const manta_linkage *lk)
{
	manta_linkage_rot r;
	manta_linkage_vec v;
	manta_linkage_prepare(lk, &r);
	for (int k = 0; k < 360; k++)
		if (manta_linkage_eval(lk, &r, k * TWO_PI / 360, &v))
			return 0;
	return 1;
}

int manta_init(manta_state *s, const manta_params *p, double depth_m)
{
	if (p->fin.n_strips < 1 || p->fin.n_strips > MANTA_N_STRIPS_MAX || !linkage_ok(&p->link) ||
	    !linkage_ok(&p->link2))
		return -EINVAL;
	memset(s, 0, sizeof *s);
	s->p = *p;
	s->x.q_wb[0] = 1.0;
	s->x.p_w_m[2] = depth_m;
	for (int k = 0; k < MANTA_N_SERVOS; k++) {
		const manta_servo_params *sp = &p->servo[k];
		s->servo_rad[k] = (k == MANTA_B1 || k == MANTA_B2)
					  ? sp->lo_rad + p->body.res_fill0 * (sp->hi_rad - sp->lo_rad)
					  : 0.0;
	}
	plant_rng_seed(&s->imu_rng, p->sensor.seed ^ 0x494d55ULL);
	plant_rng_seed(&s->baro_rng, p->sensor.seed ^ 0x4241524fULL);
	for (int j = 0; j < 3; j++) {
		s->acc_bias[j] = p->sensor.acc_bias_sd_mps2 * plant_rng_normal(&s->imu_rng);
		s->gyro_bias[j] = p->sensor.gyro_bias_sd_radps * plant_rng_normal(&s->imu_rng);
	}
	double v_w0[3] = {0, 0, 0};
	sensors(s, v_w0, 1.0);
	s->y.mass_kg = p->body.mass_kg;
	return 0;
}

void manta_momenta(const manta_state *s, double p_w[3], double l_w[3], double *ke_j)
{
	const manta_params *p = &s->p;
	double fill[2] = {fill_of(&p->servo[MANTA_B1], s->servo_rad[MANTA_B1]),
			  fill_of(&p->servo[MANTA_B2], s->servo_rad[MANTA_B2])};
	manta_mass mp;
	manta_mass_props(p, fill, &mp);
	const double *v = s->x.v_b_mps, *w = s->x.w_b_radps;
	double r[9], pb[3], lb[3], wr[3], t[3], lo[3];
	quat_to_dcm(s->x.q_wb, r);
	v3_cross(w, mp.r_g_m, wr);
	for (int j = 0; j < 3; j++)
		pb[j] = mp.m_kg * (v[j] + wr[j]);
	m3_mul(mp.i_o, w, lb);
	v3_cross(mp.r_g_m, v, t);
	v3_axpy(lb, mp.m_kg, t, lb);     /* angular momentum about the body origin */
	m3_mul(r, pb, p_w);
	m3_mul(r, lb, lo);
	v3_cross(s->x.p_w_m, p_w, t);
	v3_axpy(lo, 1.0, t, l_w);        /* about the world origin */
	*ke_j = 0.5 * (v3_dot(v, pb) + v3_dot(w, lb));
}

void manta_refresh(manta_state *s)
{
	double n = sqrt(s->x.q_wb[0] * s->x.q_wb[0] + s->x.q_wb[1] * s->x.q_wb[1] +
			s->x.q_wb[2] * s->x.q_wb[2] + s->x.q_wb[3] * s->x.q_wb[3]);
	for (int i = 0; i < 4; i++)
		s->x.q_wb[i] = n > 0 ? s->x.q_wb[i] / n : (i == 0);
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		s->enc_prev[j] = (int64_t)floor(s->x.crank_rad[j] / TWO_PI * s->p.motor.enc_cpr);
		s->crank_prev[j] = s->x.crank_rad[j];
	}
	double r[9], v_w[3];
	quat_to_dcm(s->x.q_wb, r);
	m3_mul(r, s->x.v_b_mps, v_w);
	sensors(s, v_w, 1.0);
}

void manta_set_rpy(manta_state *s, const double rpy[3])
{
	double cr = cos(rpy[0] / 2), sr = sin(rpy[0] / 2), cp = cos(rpy[1] / 2), sp = sin(rpy[1] / 2);
	double cy = cos(rpy[2] / 2), sy = sin(rpy[2] / 2);
	s->x.q_wb[0] = cr * cp * cy + sr * sp * sy;   /* ZYX: yaw, then pitch, then roll */
	s->x.q_wb[1] = sr * cp * cy - cr * sp * sy;
	s->x.q_wb[2] = cr * sp * cy + sr * cp * sy;
	s->x.q_wb[3] = cr * cp * sy - sr * sp * cy;
}
