/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * plants.c - the plants as the bridge sees them: named input and output
 * ports with units, over the manta and fish models of plant/.  The ports
 * are the only place where a plant's structs meet the bridge.
 */
#include "hil.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fish/fish.h"
#include "manta/manta.h"

#define PI 3.14159265358979323846

int hil_port_index(const hil_port *ports, size_t n, const char *name)
{
	for (size_t i = 0; i < n; i++)
		if (!strcmp(ports[i].name, name))
			return (int)i;
	return -1;
}

int hil_unit_convert(const char *from, const char *to, double *scale, double *offset)
{
	static const struct {
		const char *a, *b;
		double scale;
	} conv[] = {
		{"deg", "rad", PI / 180}, {"deg/s", "rad/s", PI / 180}, {"mm", "m", 1e-3},
		{"cm/s", "m/s", 1e-2}, {"mV", "V", 1e-3}, {"mA", "A", 1e-3}, {"ms", "s", 1e-3},
		{"us", "s", 1e-6}, {"hPa", "Pa", 100}, {"kPa", "Pa", 1000}, {"rpm", "rad/s", PI / 30},
	};
	*offset = 0;
	if (!strcmp(from, to)) {
		*scale = 1;
		return 0;
	}
	for (size_t i = 0; i < sizeof conv / sizeof conv[0]; i++) {
		if (!strcmp(from, conv[i].a) && !strcmp(to, conv[i].b)) {
			*scale = conv[i].scale;
			return 0;
		}
		if (!strcmp(from, conv[i].b) && !strcmp(to, conv[i].a)) {
			*scale = 1 / conv[i].scale;
			return 0;
		}
	}
	return -EINVAL;
}

/* ---------------------------------------------------------------- manta */

static const hil_port manta_in[] = {
	{"motor_v.L1", "V"}, {"motor_v.L2", "V"}, {"motor_v.R1", "V"}, {"motor_v.R2", "V"},
	{"servo.P1", "rad"}, {"servo.P2", "rad"}, {"servo.B1", "rad"}, {"servo.B2", "rad"},
	{"servo.T", "rad"},
	/* each motor driver's mode, as the command frames' Mode signal carries it
	 * (0 COAST: open circuit, 1 VOLTAGE, 2 BRAKE: shorted); 1 at rest */
	{"motor_mode.L1", ""}, {"motor_mode.L2", ""}, {"motor_mode.R1", ""}, {"motor_mode.R2", ""},
};

#define MI_MODE (MANTA_N_MOTORS + MANTA_N_SERVOS)

/* A Mode signal's value as the plant's mode: 0 coast, 2 brake, else voltage. */
static int drive_mode(double v)
{
	long m = lround(v);
	return isfinite(v) && m == 0 ? 0 : isfinite(v) && m == 2 ? 2 : 1;
}

enum { MO_ENC = 0, MO_VEL = 4, MO_CUR = 8, MO_SERVO = 12, MO_ACC = 17, MO_GYRO = 20, MO_ATT = 23,
       MO_PRESS = 26, MO_DEPTH, MO_T, MO_POS, MO_VB = MO_POS + 3, MO_WB = MO_VB + 3,
       MO_CRANK = MO_WB + 3, MO_N = MO_CRANK + 4 };

static const hil_port manta_out[] = {
	{"enc_counts.L1", "counts"}, {"enc_counts.L2", "counts"}, {"enc_counts.R1", "counts"},
	{"enc_counts.R2", "counts"},
	{"enc_vel.L1", "rad/s"}, {"enc_vel.L2", "rad/s"}, {"enc_vel.R1", "rad/s"}, {"enc_vel.R2", "rad/s"},
	{"motor_i.L1", "A"}, {"motor_i.L2", "A"}, {"motor_i.R1", "A"}, {"motor_i.R2", "A"},
	{"servo_pos.P1", "rad"}, {"servo_pos.P2", "rad"}, {"servo_pos.B1", "rad"},
	{"servo_pos.B2", "rad"}, {"servo_pos.T", "rad"},
	{"imu_f.x", "m/s^2"}, {"imu_f.y", "m/s^2"}, {"imu_f.z", "m/s^2"},
	{"imu_w.x", "rad/s"}, {"imu_w.y", "rad/s"}, {"imu_w.z", "rad/s"},
	{"att.roll", "rad"}, {"att.pitch", "rad"}, {"att.yaw", "rad"},
	{"pressure", "Pa"}, {"depth", "m"}, {"t", "s"},
	{"pos.n", "m"}, {"pos.e", "m"}, {"pos.d", "m"},
	{"vel.u", "m/s"}, {"vel.v", "m/s"}, {"vel.w", "m/s"},
	{"rate.p", "rad/s"}, {"rate.q", "rad/s"}, {"rate.r", "rad/s"},
	{"crank.L1", "rad"}, {"crank.L2", "rad"}, {"crank.R1", "rad"}, {"crank.R2", "rad"},
};

_Static_assert(sizeof manta_out / sizeof manta_out[0] == MO_N, "manta ports");

/* roll and yaw come from atan2 (pitch from asin does not wrap, but its
 * reading joins roll and yaw when the robot rolls over the top) */
static const double manta_wrap[MO_N] = {
	[MO_ATT] = 6.283185307179586, [MO_ATT + 1] = 6.283185307179586,
	[MO_ATT + 2] = 6.283185307179586,
};

static int manta_create(void **plant, const char *variant, uint64_t seed, size_t n,
			const char *const *names, const double *values, char *err, size_t errn)
{
	(void)variant;
	manta_params p;
	manta_params_default(&p);
	p.sensor.seed = seed;
	for (size_t i = 0; i < n; i++) {
		if (manta_ext_set(&p, names[i], values[i])) {
			snprintf(err, errn, "plant.params: the manta has no parameter '%s' or %g is out of "
				 "its range (`hil run --ports manta` lists them)", names[i], values[i]);
			return -EINVAL;
		}
	}
	manta_state *s = malloc(sizeof *s);
	if (!s)
		return -ENOMEM;
	int rc = manta_init(s, &p, 0.5);
	if (rc) {
		free(s);
		snprintf(err, errn, "manta_init failed (%d)", rc);
		return rc;
	}
	*plant = s;
	return 0;
}

static int manta_check_param(const char *name, double value)
{
	manta_params p;
	manta_params_default(&p);
	if (!strncmp(name, "sensor.", 7) && !(value >= 0 && (strcmp(name, "sensor.ar1") || value < 1)))
		return -EINVAL;   /* a noise figure is >= 0; a correlation below 1 */
	return manta_ext_set(&p, name, value) ? -EINVAL : 0;
}

static void manta_destroy(void *plant)
{
	free(plant);
}

static int manta_set_param(void *plant, const char *name, double value)
{
	manta_state *s = plant;
	manta_params p = s->p;   /* only a value it takes changes the plant */
	if (manta_ext_set(&p, name, value))
		return -EINVAL;
	s->p = p;
	return 0;
}

static int manta_step_port(void *plant, const double *in, double dt_s)
{
	manta_inputs u = {0};
	memcpy(u.motor_v, in, sizeof u.motor_v);
	memcpy(u.servo_cmd_rad, in + MANTA_N_MOTORS, sizeof u.servo_cmd_rad);
	for (int j = 0; j < MANTA_N_MOTORS; j++) {
		int m = drive_mode(in[MI_MODE + j]);
		u.motor_mode[j] = m == 0 ? MANTA_MOTOR_COAST : m == 2 ? MANTA_MOTOR_BRAKE : MANTA_MOTOR_VOLTAGE;
	}
	return manta_step(plant, &u, dt_s);
}

static void manta_outputs_port(void *plant, double *o)
{
	const manta_outputs *y = &((const manta_state *)plant)->y;
	for (int i = 0; i < MANTA_N_MOTORS; i++) {
		o[MO_ENC + i] = (double)y->enc_counts[i];
		o[MO_VEL + i] = y->enc_vel_radps[i];
		o[MO_CUR + i] = y->motor_i_a[i];
		o[MO_CRANK + i] = y->crank_rad[i];
	}
	for (int i = 0; i < MANTA_N_SERVOS; i++)
		o[MO_SERVO + i] = y->servo_pos_rad[i];
	for (int i = 0; i < 3; i++) {
		o[MO_ACC + i] = y->imu_f_b_mps2[i];
		o[MO_GYRO + i] = y->imu_w_b_radps[i];
		o[MO_ATT + i] = y->att_rad[i];
		o[MO_POS + i] = y->p_w_m[i];
		o[MO_VB + i] = y->v_b_mps[i];
		o[MO_WB + i] = y->w_b_radps[i];
	}
	o[MO_PRESS] = y->pressure_pa;
	o[MO_DEPTH] = y->depth_m;
	o[MO_T] = y->t_s;
}

static void manta_inputs0(void *plant, double *in)
{
	const manta_state *s = plant;
	for (int i = 0; i < MANTA_N_MOTORS; i++)
		in[i] = 0;
	for (int i = 0; i < MANTA_N_SERVOS; i++)
		in[MANTA_N_MOTORS + i] = s->servo_rad[i];
	for (int i = 0; i < MANTA_N_MOTORS; i++)
		in[MI_MODE + i] = 1; /* VOLTAGE */
}

static double manta_noise_sd(const void *plant, size_t k, double dt)
{
	const manta_params *p = &((const manta_state *)plant)->p;
	const manta_sensor_params *sp = &p->sensor;
	if (k >= MO_VEL && k < MO_VEL + MANTA_N_MOTORS)   /* count difference over a tick: */
		return 2 * PI / p->motor.enc_cpr / dt * 0.5;   /* p(1-p) <= 1/4 counts^2 */
	if (k >= MO_CUR && k < MO_CUR + MANTA_N_MOTORS)
		return sp->i_noise_a;
	if (k >= MO_ACC && k < MO_ACC + 3)
		return sp->acc_noise_mps2;
	if (k >= MO_GYRO && k < MO_GYRO + 3)
		return sp->gyro_noise_radps;
	if (k >= MO_ATT && k < MO_ATT + 3)
		return sp->att_noise_rad;
	if (k == MO_DEPTH)   /* pressure is the same reading: weighed once, as depth */
		return sp->p_noise_pa / (p->body.rho_kgpm3 * p->body.g_mps2);
	return 0;   /* encoder counts (integrated: weighed as velocity), servos, truth */
}

static void manta_noise_off(void *plant)
{
	manta_state *s = plant;
	manta_sensor_params *sp = &s->p.sensor;
	sp->acc_noise_mps2 = sp->gyro_noise_radps = sp->p_noise_pa = 0;
	sp->att_noise_rad = sp->i_noise_a = 0;
	sp->ideal = 1;
	memset(s->acc_bias, 0, sizeof s->acc_bias);
	memset(s->gyro_bias, 0, sizeof s->gyro_bias);
	manta_refresh(s);   /* the readings as they now are: no noise drawn at create */
}

static int manta_set_output(void *plant, size_t k, double v)
{
	manta_state *s = plant;
	if (!isfinite(v))
		return -EINVAL;
	if (k >= MO_ATT && k < MO_ATT + 3) {
		double rpy[3];
		memcpy(rpy, s->y.rpy_rad, sizeof rpy);
		rpy[k - MO_ATT] = v;
		manta_set_rpy(s, rpy);
	} else if (k == MO_DEPTH) {   /* the pressure port sits off the origin */
		double r[9], ps[3] = {0, 0, 0};
		const double *q = s->x.q_wb, *b = s->p.sensor.p_sensor_b_m;
		r[6] = 2 * (q[1] * q[3] - q[0] * q[2]), r[7] = 2 * (q[2] * q[3] + q[0] * q[1]);
		r[8] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
		ps[2] = r[6] * b[0] + r[7] * b[1] + r[8] * b[2];
		s->x.p_w_m[2] = v - ps[2];
	} else if (k >= MO_POS && k < MO_POS + 3) {
		s->x.p_w_m[k - MO_POS] = v;
	} else if (k >= MO_VB && k < MO_VB + 3) {
		s->x.v_b_mps[k - MO_VB] = v;
	} else if (k >= MO_WB && k < MO_WB + 3) {
		s->x.w_b_radps[k - MO_WB] = v;
	} else if (k >= MO_CRANK && k < MO_CRANK + MANTA_N_MOTORS) {
		s->x.crank_rad[k - MO_CRANK] = v;
	} else if (k < MO_ENC + MANTA_N_MOTORS) {   /* encoder counts (MO_ENC = 0): mid-count */
		s->x.crank_rad[k - MO_ENC] = (v + 0.5) * 2 * PI / s->p.motor.enc_cpr;
	} else if (k >= MO_VEL && k < MO_VEL + MANTA_N_MOTORS) {
		s->x.crank_radps[k - MO_VEL] = v;
	} else if (k >= MO_SERVO && k < MO_SERVO + MANTA_N_SERVOS) {
		s->servo_rad[k - MO_SERVO] = v;
	} else if (k >= MO_CUR && k < MO_CUR + MANTA_N_MOTORS) {
		s->motor_i_a[k - MO_CUR] = v;
	} else {
		return -ENOTSUP;
	}
	manta_refresh(s);
	return 0;
}

/* The attitude's start on a record that starts mid-run, as offsets from
 * where the readings' first samples put it.  An attitude reading with
 * 3-6 mrad of noise says its start to about a noise SD over the 64 ms a
 * line through its first samples may take; the heading, which no force
 * depends on, then stays off by that for the whole replay (a mid-run manta
 * record with no effect in it left its heading 1.2-1.34 x its noise, over
 * the 1.18 limit: `unexplained` or a term made up for it), so the engine
 * fits the start over the whole record, with each model, as it does the
 * fish's wake. */
static const plant_ext_param manta_hidden_p[] = {
	{"roll_rad", "rad", 0.0, -0.05, 0.05, 1, 0, 0},
	{"pitch_rad", "rad", 0.0, -0.05, 0.05, 1, 0, 0},
	{"yaw_rad", "rad", 0.0, -0.05, 0.05, 1, 0, 0},
};
static const plant_ext_desc manta_hidden = {
	"initial", "the attitude at the record's start, beyond what the readings' first samples say of it: "
	"roll, pitch and yaw offsets",
	3, manta_hidden_p, 0};

static int manta_set_hidden(void *plant, size_t k, double v)
{
	manta_state *s = plant;
	if (k > 2 || !isfinite(v))
		return -EINVAL;
	double rpy[3];
	memcpy(rpy, s->y.rpy_rad, sizeof rpy);
	rpy[k] += v;
	manta_set_rpy(s, rpy);
	manta_refresh(s);
	return 0;
}

/* A crank's rate: the slope of its angle (a record's truth), else of its
 * encoder's counts (hil.h). */
static int manta_rate_source(const void *plant, size_t k, size_t i, double *scale)
{
	const manta_state *s = plant;
	if (k < MO_VEL || k >= MO_VEL + MANTA_N_MOTORS || i > 1)
		return -1;
	*scale = i == 0 ? 1.0 : 2 * PI / s->p.motor.enc_cpr;
	return (int)(i == 0 ? MO_CRANK + (k - MO_VEL) : MO_ENC + (k - MO_VEL));
}

/* Each offset judged on its own attitude reading (hil.h). */
static int manta_hidden_port(const void *plant, size_t k)
{
	(void)plant;
	return k > 2 ? -1 : (int)(MO_ATT + k);
}

static int manta_get_param(const void *plant, const char *name, double *v)
{
	return manta_ext_get(&((const manta_state *)plant)->p, name, v);
}

static double manta_effort(const void *plant, size_t k)
{
	const manta_motor_params *m = &((const manta_state *)plant)->p.motor;
	return k >= MO_CUR && k < MO_CUR + MANTA_N_MOTORS ? m->eta * m->gear_ratio * m->kt_nm_per_a : 0;
}

static const hil_plant_ops manta_ops = {
	.name = "manta",
	.n_in = sizeof manta_in / sizeof manta_in[0],
	.n_out = MO_N,
	.in = manta_in,
	.out = manta_out,
	.out_wrap = manta_wrap,
	.create = manta_create,
	.destroy = manta_destroy,
	.check_param = manta_check_param,
	.extensions = manta_extensions,
	.step = manta_step_port,
	.outputs = manta_outputs_port,
	.inputs0 = manta_inputs0,
	.noise_sd = manta_noise_sd,
	.get_param = manta_get_param,
	.effort = manta_effort,
	.set_param = manta_set_param,
	.set_output = manta_set_output,
	.hidden_state = &manta_hidden,
	.set_hidden = manta_set_hidden,
	.hidden_port = manta_hidden_port,
	.rate_source = manta_rate_source,
	.noise_off = manta_noise_off,
	.coast_prefix = "motor_v.",
	.mode_prefix = "motor_mode.",
};

/* ----------------------------------------------------------------- fish */

#define FISH_CPR 4096.0

static const hil_port fish_in[] = {{"motor_v.Wheel", "V"},
	/* the wheel driver's mode, as MotorCmd_Wheel's Mode carries it (0 COAST:
	 * open circuit, 1 VOLTAGE, 2 BRAKE: shorted); 1 at rest */
	{"motor_mode.Wheel", ""}};

enum { FO_ENC = 0, FO_VEL, FO_CUR, FO_GYRO, FO_TAIL1, FO_TAIL2, FO_BETA1, FO_BETA2, FO_T, FO_X,
       FO_Y, FO_THETA, FO_U, FO_V, FO_R, FO_N };

static const hil_port fish_out[] = {
	{"enc_counts.Wheel", "counts"}, {"enc_vel.Wheel", "rad/s"}, {"motor_i.Wheel", "A"},
	{"gyro.body", "rad/s"}, {"gyro.tail1", "rad/s"}, {"gyro.tail2", "rad/s"},
	{"hinge.tail1", "rad"}, {"hinge.tail2", "rad"}, {"t", "s"},
	{"pos.x", "m"}, {"pos.y", "m"}, {"heading", "rad"},
	{"vel.u", "m/s"}, {"vel.v", "m/s"}, {"rate.r", "rad/s"},
};

_Static_assert(sizeof fish_out / sizeof fish_out[0] == FO_N, "fish ports");

typedef struct fish_plant {
	fish_state s;
	fish_outputs y;
	fish_panel *fp; /* the panel fidelity, NULL for the reduced model */
	double fp_dt;
} fish_plant;

static int fish_create(void **plant, const char *variant, uint64_t seed, size_t n,
		       const char *const *names, const double *values, char *err, size_t errn)
{
	char robot[2] = "D";
	int panel = 0;
	if (variant && *variant) {
		const char *sl = strchr(variant, '/');
		size_t n0 = sl ? (size_t)(sl - variant) : strlen(variant);
		if (n0 != 1 || (sl && strcmp(sl + 1, "panel") && strcmp(sl + 1, "reduced"))) {
			snprintf(err, errn, "plant.variant: no fish robot '%s' (A, B, C, D)", variant);
			return -EINVAL;
		}
		robot[0] = variant[0];
		panel = sl && !strcmp(sl + 1, "panel");
	}
	int r = fish_robot_from_name(robot);
	if (r < 0) {
		snprintf(err, errn, "plant.variant: no fish robot '%s' (A, B, C, D)", variant);
		return -EINVAL;
	}
	fish_params p;
	fish_params_default(&p, (fish_robot)r);
	for (size_t i = 0; i < n; i++) {
		char ext[64];
		const char *dot = strchr(names[i], '.');
		if (!dot || (size_t)(dot - names[i]) >= sizeof ext) {
			snprintf(err, errn, "plant.params: '%s' is not TERM.PARAM", names[i]);
			return -EINVAL;
		}
		snprintf(ext, sizeof ext, "%.*s", (int)(dot - names[i]), names[i]);
		if (fish_ext_set(&p, ext, dot + 1, values[i])) {
			snprintf(err, errn, "plant.params: the fish has no parameter '%s' or %g is out of "
				 "its range", names[i], values[i]);
			return -EINVAL;
		}
	}
	fish_plant *f = calloc(1, sizeof *f);
	if (!f)
		return -ENOMEM;
	int rc = fish_init(&f->s, &p, seed);
	if (rc) {
		free(f);
		snprintf(err, errn, "fish_init failed (%d)", rc);
		return rc;
	}
	if (panel) {
		/* the panel steps with the plant's 1 ms and holds its loads for
		 * panel_dt_s; a loop at another rate gets its own at the first step */
		f->fp = malloc(sizeof *f->fp);
		rc = f->fp ? fish_panel_init(f->fp, &p, 1e-3) : -ENOMEM;
		if (rc) {
			snprintf(err, errn, "plant.fidelity: panel: setup failed (%d)", rc);
			free(f->fp);
			free(f);
			return rc;
		}
		f->fp_dt = 1e-3;
	}
	fish_outputs_get(&f->s, &f->y);
	*plant = f;
	return 0;
}

static int fish_check_param(const char *name, double value)
{
	fish_params p;
	char ext[64];
	const char *dot = strchr(name, '.');
	if (!dot || (size_t)(dot - name) >= sizeof ext)
		return -EINVAL;
	snprintf(ext, sizeof ext, "%.*s", (int)(dot - name), name);
	fish_params_default(&p, FISH_D);
	return fish_ext_set(&p, ext, dot + 1, value) ? -EINVAL : 0;
}

static int fish_set_param(void *plant, const char *name, double value)
{
	fish_plant *f = plant;
	char ext[64];
	const char *dot = strchr(name, '.');
	if (!dot || (size_t)(dot - name) >= sizeof ext)
		return -EINVAL;
	snprintf(ext, sizeof ext, "%.*s", (int)(dot - name), name);
	fish_params p = f->s.p;
	if (fish_ext_set(&p, ext, dot + 1, value))
		return -EINVAL;
	if (f->fp && !strncmp(name, "fault.current.", 14) && value != 0)
		return -EINVAL;   /* the panel method's free stream is still water */
	return fish_set_params_live(&f->s, &p);
}

static void fish_destroy(void *plant)
{
	fish_plant *f = plant;
	if (f)
		free(f->fp);
	free(plant);
}

static int fish_step_port(void *plant, const double *in, double dt_s)
{
	fish_plant *f = plant;
	fish_inputs u = {.mode = FISH_DRIVE_DUTY};
	double vbat = f->s.p.motor_vbat_v;
	u.duty = vbat > 0 ? in[0] / vbat : 0;
	u.duty = u.duty > 1 ? 1 : u.duty < -1 ? -1 : u.duty;
	int m = drive_mode(in[1]);
	if (m == 0)
		u.mode = FISH_DRIVE_COAST;
	else if (m == 2)
		u.duty = 0; /* braking: the armature shorted */
	int rc;
	if (f->fp) {
		if (dt_s != f->fp_dt) { /* a loop rate other than 1 kHz: a fresh panel for it */
			if ((rc = fish_panel_init(f->fp, &f->s.p, dt_s)))
				return rc;
			f->fp_dt = dt_s;
		}
		rc = fish_step_panel(&f->s, f->fp, &u, dt_s);
	} else {
		rc = fish_step(&f->s, &u, dt_s);
	}
	fish_outputs_get(&f->s, &f->y);
	return rc;
}

static void fish_outputs_port(void *plant, double *o)
{
	fish_plant *f = plant;
	const fish_outputs *y = &f->y;
	o[FO_ENC] = floor(y->wheel_angle_rad * FISH_CPR / (2 * PI));
	o[FO_VEL] = y->wheel_rate_radps;
	o[FO_CUR] = y->motor_current_a;
	o[FO_GYRO] = y->gyro_body_radps;
	o[FO_TAIL1] = f->s.p.n_seg > 0 ? y->gyro_tail_radps[0] : 0;
	o[FO_TAIL2] = f->s.p.n_seg > 1 ? y->gyro_tail_radps[1] : 0;
	o[FO_BETA1] = f->s.p.n_seg > 0 ? y->beta_rad[0] : 0;
	o[FO_BETA2] = f->s.p.n_seg > 1 ? y->beta_rad[1] : 0;
	o[FO_T] = f->s.t_s;
	o[FO_X] = y->x_m;
	o[FO_Y] = y->y_m;
	o[FO_THETA] = y->theta_rad;
	o[FO_U] = y->u_mps;
	o[FO_V] = y->v_mps;
	o[FO_R] = y->r_radps;
}

static void fish_inputs0(void *plant, double *in)
{
	(void)plant;
	in[0] = 0;
	in[1] = 1; /* VOLTAGE */
}

static double fish_noise_sd(const void *plant, size_t k, double dt)
{
	const fish_plant *f = plant;
	(void)dt;   /* the fish's wheel rate is its driver's own estimate: not weighed */
	if (k == FO_GYRO || (k == FO_TAIL1 && f->s.p.n_seg > 0) || (k == FO_TAIL2 && f->s.p.n_seg > 1))
		return f->s.p.ext.gyro_noise_radps;
	if (k == FO_CUR)
		return f->s.p.ext.i_noise_a;
	return 0;
}

static void fish_noise_off(void *plant)
{
	fish_plant *f = plant;
	f->s.p.ext.gyro_noise_radps = 0;
	f->s.p.ext.i_noise_a = 0;
	memset(f->s.nz, 0, sizeof f->s.nz);   /* no coloured noise left over */
	fish_outputs_get(&f->s, &f->y);       /* the readings as they now are */
}

/* The measured initial state: positions set with the velocities kept,
 * velocities through the momenta (fish_set_qdot), the current through the
 * duty it implies (until the first command).  The clock is not state; a
 * reading's configured bias is taken off. */
static int fish_set_output(void *plant, size_t k, double v)
{
	fish_plant *f = plant;
	fish_state *s = &f->s;
	const fish_ext *e = &s->p.ext;
	double qd[FISH_NQ];
	if (!isfinite(v))
		return -EINVAL;
	fish_qdot(s, qd);
	double c = cos(s->q[2]), sn = sin(s->q[2]);
	double u = qd[0] * c + qd[1] * sn, w = -qd[0] * sn + qd[1] * c;
	switch (k) {
	case FO_X: s->q[0] = v; break;
	case FO_Y: s->q[1] = v; break;
	case FO_THETA: s->q[2] = v; break;
	case FO_ENC: s->q[5] = (v + 0.5) * 2 * PI / FISH_CPR; break;   /* mid-count */
	case FO_VEL: qd[5] = v; break;
	case FO_CUR:   /* the current follows the duty in force: that duty, until the first step */
		if (!(s->p.motor_vbat_v > 0))
			return -ENOTSUP;
		s->duty = (v * s->p.motor_r_ohm + s->p.motor_ke_vs * qd[5]) / s->p.motor_vbat_v;
		fish_outputs_get(s, &f->y);
		return 0;
	case FO_GYRO: qd[2] = v - e->gyro_bias_body_radps; break;
	case FO_R: qd[2] = v; break;
	case FO_U: u = v; break;
	case FO_V: w = v; break;
	case FO_BETA1:
	case FO_BETA2:
		if ((int)(k - FO_BETA1) >= s->p.n_seg)
			return -ENOTSUP;
		s->q[3 + (k - FO_BETA1)] = v;
		break;
	case FO_TAIL1:
	case FO_TAIL2: {   /* absolute segment rate = r + the hinge rates up to it */
		int j = (int)(k - FO_TAIL1);
		if (j >= s->p.n_seg)
			return -ENOTSUP;
		double inner = qd[2];
		for (int i = 0; i < j; i++)
			inner += qd[3 + i];
		qd[3 + j] = v - e->gyro_bias_tail_radps - inner;
		break;
	}
	default:
		return -ENOTSUP;
	}
	if (k == FO_U || k == FO_V || k == FO_THETA) {   /* body-frame velocity kept */
		c = cos(s->q[2]), sn = sin(s->q[2]);
		qd[0] = u * c - w * sn, qd[1] = u * sn + w * c;
	}
	fish_set_qdot(s, qd);
	fish_outputs_get(s, &f->y);
	return 0;
}

/* A free tail meets its stops at times a 0.1 % change of the added mass
 * moves, and the hinge rates after a contact differ wholly: a replay
 * follows the record for about 10 ms (hil/explain/README.md, "Robots with
 * tails").  Locked or absent, the plant is smooth. */
static double fish_horizon(const void *plant)
{
	const fish_plant *f = plant;
	return f->s.p.n_seg > 0 && f->s.p.ext.tail_free >= 0.5 ? 0.01 : 0;
}

/* The wheel's encoder reading differs from the model's when the wheel's
 * drive differs (the controller answered other readings) or when the body's
 * rate does (the motor turns the wheel against the body): the reading alone
 * cannot say whether the wheel or the body should take the correction.
 * Restarted from a CAN log's wheel rate with the body's rate kept, a
 * closed-loop replay made angular momentum from nothing and left 11 x the
 * noise; so the wheel is restarted only where the body's rate is read
 * exactly too (a data.csv's state columns), and otherwise left to the model:
 * on CAN logs of robots B-D (hidden_effect --can-log) 28 of 30 and 49 of 50
 * right, against 27 and 48 with the wheel's correction shared with the body
 * through the angular momentum; on data.csv, without the wheel, 29 of 30
 * instead of 30. */
static int fish_restart_port(const void *plant, size_t k, const unsigned char *avail)
{
	(void)plant;
	return (k != FO_ENC && k != FO_VEL) || avail[FO_R];
}

/* The states no port measures: the near wake's lateral velocity at the
 * trailing edge (wake memory) and the yaw rate of the fluid the body has
 * entrained: the fluid's share of the momentum. */
static const plant_ext_param fish_hidden_p[] = {
	{"wake_v_mps", "m/s", 0.0, -0.3, 0.3, 1, 0, 0},
	{"spin_f_radps", "rad/s", 0.0, -3, 3, 1, 0, 0},
};
static const plant_ext_desc fish_hidden = {
	"initial", "the states no port measures at the record's start: the near wake's velocity "
	"and the yaw rate of the fluid entrained around the body",
	2, fish_hidden_p, 0};

static int fish_set_hidden(void *plant, size_t k, double v)
{
	fish_plant *f = plant;
	if (k > 1 || !isfinite(v))
		return -EINVAL;
	if (k == 0)
		f->s.wake_v = v;
	else
		f->s.spin_f = v;
	fish_outputs_get(&f->s, &f->y);
	return 0;
}

static int fish_get_param(const void *plant, const char *name, double *v)
{
	const fish_plant *f = plant;
	char ext[64];
	const char *dot = strchr(name, '.');
	if (!dot || (size_t)(dot - name) >= sizeof ext)
		return -ENOENT;
	snprintf(ext, sizeof ext, "%.*s", (int)(dot - name), name);
	return fish_ext_get(&f->s.p, ext, dot + 1, v);
}

static unsigned long fish_events(const void *plant)
{
	return ((const fish_plant *)plant)->s.impacts;
}

/* The wheel's motor: its back-EMF constant at the wheel is its torque constant there. */
static double fish_effort(const void *plant, size_t k)
{
	return k == FO_CUR ? ((const fish_plant *)plant)->s.p.motor_ke_vs : 0;
}

static const hil_plant_ops fish_ops = {
	.name = "fish",
	.n_in = sizeof fish_in / sizeof fish_in[0],
	.n_out = FO_N,
	.in = fish_in,
	.out = fish_out,
	.create = fish_create,
	.destroy = fish_destroy,
	.check_param = fish_check_param,
	.extensions = fish_extensions,
	.step = fish_step_port,
	.outputs = fish_outputs_port,
	.inputs0 = fish_inputs0,
	.noise_sd = fish_noise_sd,
	.get_param = fish_get_param,
	.effort = fish_effort,
	.set_param = fish_set_param,
	.set_output = fish_set_output,
	.restart_port = fish_restart_port,
	.horizon_s = fish_horizon,
	.hidden_state = &fish_hidden,
	.set_hidden = fish_set_hidden,
	.events = fish_events,
	.noise_off = fish_noise_off,
	.coast_prefix = "motor_v.",
	.mode_prefix = "motor_mode.",
};

const hil_plant_ops *hil_plant_find(const char *name)
{
	if (!strcmp(name, "manta"))
		return &manta_ops;
	if (!strcmp(name, "fish"))
		return &fish_ops;
	return NULL;
}
