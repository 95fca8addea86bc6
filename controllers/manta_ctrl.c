/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_ctrl.c - the manta's reference controller board: per-motor PID crank
 * phase loops holding the G1/G2 phase beta on each side (pivot turns by
 * beta asymmetry), the horizontal DOF psi = psi_m sin(2 pi f t + psi_b) on
 * P1/P2 (pitch through psi_b), depth hold with the buoyancy servos B1/B2,
 * and the tail servo T.
 */
#include "ctrl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const motor_name[MLAW_N_MOTORS] = {"L1", "L2", "R1", "R2"};
static const char *const servo_name[MLAW_N_SERVOS] = {"P1", "P2", "B1", "B2", "T"};

typedef struct manta {
	ctrl_msg enc[MLAW_N_MOTORS], cmd[MLAW_N_MOTORS], servo[MLAW_N_SERVOS], depth;
	ctrl_unwrap unwrap[MLAW_N_MOTORS];
	double v_voltage, v_coast, v_position;
	mlaw law;
	mlaw_fb fb;
	mlaw_sp sp;
	mlaw_out out;
} manta;

static manta g_manta;

static int bind(void *ctx, ctrl_node *n, const double *g, char *err, size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	static const char *const servo_f[] = {"AngleCmd", "Mode"};
	static const char *const depth_f[] = {"Depth"};
	manta *m = ctx;
	char pre[8];
	int rc = 0;
	for (int j = 0; rc == 0 && j < MLAW_N_MOTORS; j++) {
		char name[32];
		snprintf(pre, sizeof pre, "%s_", motor_name[j]);
		snprintf(name, sizeof name, "MotorCmd_%s", motor_name[j]);
		rc = ctrl_msg_bind(&m->cmd[j], n->dbc, name, pre, cmd_f, 2, err, errn);
		snprintf(name, sizeof name, "Encoder_%s", motor_name[j]);
		if (rc == 0)
			rc = ctrl_msg_bind(&m->enc[j], n->dbc, name, pre, enc_f, 2, err, errn);
		if (rc == 0)
			rc = ctrl_node_rx(n, &m->enc[j]);
	}
	for (int j = 0; rc == 0 && j < MLAW_N_SERVOS; j++) {
		char name[32];
		snprintf(pre, sizeof pre, "%s_", servo_name[j]);
		snprintf(name, sizeof name, "ServoCmd_%s", servo_name[j]);
		rc = ctrl_msg_bind(&m->servo[j], n->dbc, name, pre, servo_f, 2, err, errn);
	}
	if (rc == 0)
		rc = ctrl_msg_bind(&m->depth, n->dbc, "Depth", "Depth_", depth_f, 1, err, errn);
	if (rc == 0)
		rc = ctrl_node_rx(n, &m->depth);
	if (rc == 0)
		rc = ctrl_msg_enum(&m->cmd[0], 1, "VOLTAGE", &m->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&m->cmd[0], 1, "COAST", &m->v_coast, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&m->servo[0], 1, "POSITION", &m->v_position, err, errn);
	if (rc)
		return rc;
	mlaw_gains lg;
	double lo, hi;
	ctrl_msg_range(&m->cmd[0], 0, &lo, &hi);
	mlaw_gains_from(g, fmin(hi, -lo), &lg);
	mlaw_init(&m->law, &lg);
	m->fb.cpr = n->o.cpr;
	m->out.servo_rad[MLAW_B1] = m->out.servo_rad[MLAW_B2] = lg.b0_deg * CTRL_DEG;
	return 0;
}

static void feedback(manta *m)
{
	m->fb.have_enc = 1;
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		if (!m->enc[j].n_rx) {
			m->fb.have_enc = 0;
			continue;
		}
		m->fb.counts[j] = ctrl_unwrap_step(&m->unwrap[j], (int32_t)ctrl_msg_get(&m->enc[j], 0));
	}
	m->fb.have_depth = m->depth.n_rx > 0;
	m->fb.depth_m = m->fb.have_depth ? ctrl_msg_get(&m->depth, 0) : NAN;
}

static void step(void *ctx, ctrl_node *n, const ctrl_cycle *c)
{
	manta *m = ctx;
	mlaw_setpoint(c->sp, &m->sp);
	feedback(m);
	int run = c->state == CTRL_ST_RUN;
	if (run) {
		mlaw_step(&m->law, &m->sp, &m->fb, c->dt_s, &m->out);
		if (!m->fb.have_enc)
			n->faults |= CTRL_FAULT_NO_FB;
		else
			n->faults &= ~CTRL_FAULT_NO_FB;
	} else {
		mlaw_reset(&m->law);   /* re-anchor when the plant comes back */
		m->out.motors_on = 0;
	}
	for (int j = 0; j < MLAW_N_SERVOS; j++) {
		if (!ctrl_msg_due(&m->servo[j], n->t_now_s, n->o.period_s))
			continue;
		ctrl_msg_set(&m->servo[j], 0, m->out.servo_rad[j] / CTRL_DEG);
		ctrl_msg_set(&m->servo[j], 1, m->v_position);
		ctrl_node_send(n, &m->servo[j], c->tick);
	}
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		int on = m->out.motors_on;
		ctrl_msg_set(&m->cmd[j], 0, on ? m->out.v[j] : 0.0);
		ctrl_msg_set(&m->cmd[j], 1, on ? m->v_voltage : m->v_coast);
		ctrl_node_send(n, &m->cmd[j], c->tick);
	}
}

static void log_header(void *ctx, FILE *f)
{
	(void)ctx;
	fprintf(f, ",f_hz,beta_l_deg,beta_r_deg");
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		fprintf(f, ",%s_ref_rad,%s_pos_rad,%s_v", motor_name[j], motor_name[j], motor_name[j]);
	fprintf(f, ",beta_l_meas_deg,beta_r_meas_deg,psi_deg,b_deg,depth_ref_m,depth_m,tail_deg\n");
}

static void log_row(void *ctx, FILE *f, const ctrl_cycle *c)
{
	manta *m = ctx;
	const mlaw_out *o = &m->out;
	(void)c;
	fprintf(f, ",%g,%g,%g", m->sp.f_hz, m->sp.beta_rad[0] / CTRL_DEG, m->sp.beta_rad[1] / CTRL_DEG);
	for (int j = 0; j < MLAW_N_MOTORS; j++)
		fprintf(f, ",%.6f,%.6f,%.3f", o->ref_rad[j], o->pos_rad[j], o->motors_on ? o->v[j] : 0);
	fprintf(f, ",%.3f,%.3f,%.3f,%.3f,%g,%g,%.3f\n", o->beta_meas_rad[0] / CTRL_DEG,
		o->beta_meas_rad[1] / CTRL_DEG, o->servo_rad[MLAW_P1] / CTRL_DEG,
		o->servo_rad[MLAW_B1] / CTRL_DEG, m->sp.depth_m, m->fb.depth_m,
		o->servo_rad[MLAW_T] / CTRL_DEG);
}

static const char help[] =
	"Per motor a PID on the crank angle: references theta_G2 = integral of 2 pi f dt\n"
	"(started at L2's measured angle) and theta_G1 = theta_G2 + beta per side, so\n"
	"the plant's beta = theta_G1 - theta_G2 equals the command; a pivot turn is\n"
	"beta_l = -beta_r.  V = kff 2 pi f + kp e + ki int e (+ kd de), clamped to\n"
	"+-vmax and the DBC range, integrating only while unsaturated.  P1 = psi,\n"
	"P2 = -psi with psi = psi_m sin(phase + psi_b).  With depth set, B1 = B2 =\n"
	"b0 + PID(depth error) from the Depth frame.  Without encoder feedback the\n"
	"motors are commanded COAST.\n";

int main(int argc, char **argv)
{
	static ctrl_key gkeys[MLAW_G_N];
	mlaw_gkeys(gkeys);
	ctrl_robot r = {
		.prog = "manta-ctrl",
		.what = "The robotic manta's reference controller: crank phase loops for L1, L2,\n"
			"R1, R2, horizontal DOF P1/P2, depth hold with B1/B2, tail T.",
		.help = help,
		.keys = mlaw_keys, .n_keys = MLAW_K_N,
		.gkeys = gkeys, .n_gkeys = MLAW_G_N,
		.cpr_default = 4680, /* configs/manta.dbc: 13-line Hall x4, 90:1 gearbox */
		.ctx = &g_manta,
		.bind = bind, .step = step,
		.log_header = log_header, .log_row = log_row,
	};
	return ctrl_main(argc, argv, &r);
}
