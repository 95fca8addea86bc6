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

static mlaw_board g_manta;

/* The actuators' plausibility (the node's, not the law's: the tools' own
 * closed loops run the law without it). */
static struct {
	ctrl_motor_check motor[MLAW_N_MOTORS];
	int i_idx[MLAW_N_MOTORS];
	ctrl_msg fb[MLAW_N_SERVOS];
	int have_fb[MLAW_N_SERVOS];
	ctrl_msg imu[3];   /* watched only: a lost or frozen IMU is lost feedback */
	ctrl_servo_check servo[MLAW_N_SERVOS];
} g_chk;
static const char *const servo_name[MLAW_N_SERVOS] = {"P1", "P2", "B1", "B2", "T"};

static int bind(void *ctx, ctrl_node *n, const double *g, char *err, size_t errn)
{
	mlaw_board *m = ctx;
	int rc = mlaw_board_bind(m, n->dbc, g, n->o.cpr, err, errn);
	char pre[8];
	for (int j = 0; rc == 0 && j < MLAW_N_MOTORS; j++) {
		rc = ctrl_node_rx(n, &m->enc[j]);
		snprintf(pre, sizeof pre, "%s_", motor_name[j]);
		g_chk.i_idx[j] = ctrl_msg_sig(&m->enc[j], pre, "Current");   /* optional */
	}
	if (rc == 0)
		rc = ctrl_node_rx(n, &m->depth);
	/* the IMU's frames, where the catalog has them: the law does not use
	 * them, but a board that flies without attitude is not safe */
	static const char *const imu_msg[] = {"Imu_Accel", "Imu_Gyro", "Imu_Attitude"};
	static const char *const imu_pre[] = {"Imu_Acc", "Imu_Gyro", "Imu_Att"};   /* + "Alive" */
	for (int j = 0; rc == 0 && j < 3; j++) {
		char e2[128];
		if (ctrl_msg_bind(&g_chk.imu[j], n->dbc, imu_msg[j], imu_pre[j], NULL, 0, e2, sizeof e2) == 0)
			rc = ctrl_node_rx(n, &g_chk.imu[j]);
	}
	/* the servos' feedback, where the catalog has it (optional) */
	static const char *const fb_f[] = {"Angle"};
	for (int j = 0; rc == 0 && j < MLAW_N_SERVOS; j++) {
		char name[32], e2[128];
		snprintf(pre, sizeof pre, "%s_", servo_name[j]);
		snprintf(name, sizeof name, "ServoFb_%s", servo_name[j]);
		g_chk.have_fb[j] = ctrl_msg_bind(&g_chk.fb[j], n->dbc, name, pre, fb_f, 1, e2, sizeof e2) == 0;
		if (g_chk.have_fb[j])
			rc = ctrl_node_rx(n, &g_chk.fb[j]);
	}
	return rc;
}

static int send(void *arg, ctrl_msg *b, uint32_t tick)
{
	return ctrl_node_send(arg, b, tick);
}

static void step(void *ctx, ctrl_node *n, const ctrl_cycle *c)
{
	int run = c->state == CTRL_ST_RUN;
	((mlaw_board *)ctx)->safe = c->state == CTRL_ST_SAFE;
	int have = mlaw_board_step(ctx, c->sp, run, c->dt_s, n->t_now_s, n->o.period_s, c->tick, send, n);
	if (run && !have)
		n->faults |= CTRL_FAULT_NO_FB;
	else if (run)
		n->faults &= ~CTRL_FAULT_NO_FB;
	mlaw_board *m = ctx;
	if (!run || !have || !m->out.motors_on || !(c->dt_s > 0))
		return;
	unsigned f = 0;
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		double i = g_chk.i_idx[j] >= 0 ? m->enc[j].phys[g_chk.i_idx[j]] : NAN;
		f |= ctrl_motor_check_step(&g_chk.motor[j], &n->o.checks, m->out.v[j], ctrl_msg_get(&m->enc[j], 1),
					   i, c->plant_dt_s);
	}
	for (int j = 0; j < MLAW_N_SERVOS; j++)
		if (g_chk.have_fb[j] && g_chk.fb[j].n_rx)
			f |= ctrl_servo_check_step(&g_chk.servo[j], &n->o.checks, m->out.servo_rad[j],
						   ctrl_msg_get(&g_chk.fb[j], 0) * CTRL_DEG, c->plant_dt_s);
	if (f & ~n->faults)
		fprintf(stderr, "manta-ctrl: t=%.3f s: actuator fault%s%s%s: SAFE until restarted\n", c->t_s,
			f & CTRL_FAULT_STALL ? " stall" : "", f & CTRL_FAULT_OVERCURRENT ? " over-current" : "",
			f & CTRL_FAULT_SERVO ? " servo" : "");
	n->faults |= f;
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
	const mlaw_board *m = ctx;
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
		.i_trip_default = 1.5, /* the driver limits at 2 A; a crank under its fin draws < 1 */
		.ctx = &g_manta,
		.bind = bind, .step = step,
		.log_header = log_header, .log_row = log_row,
	};
	return ctrl_main(argc, argv, &r);
}
