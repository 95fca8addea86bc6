/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * ctrl_board.c - the manta's and the fish's controller boards as the law
 * sees them: their messages bound by name in the catalog, the feedback
 * decoded, one cycle of the law and the command frames it sends (ctrl.h).
 * The nodes (manta-ctrl, fish-ctrl) and the in-process loops of the tools
 * run the same code; only how a frame goes out differs.
 */
#include "ctrl.h"

#include <math.h>
#include <stdio.h>

static const char *const motor_name[MLAW_N_MOTORS] = {"L1", "L2", "R1", "R2"};
static const char *const servo_name[MLAW_N_SERVOS] = {"P1", "P2", "B1", "B2", "T"};

int mlaw_board_bind(mlaw_board *b, const can_dbc *dbc, const double *g, double cpr, char *err,
		    size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	static const char *const servo_f[] = {"AngleCmd", "Mode"};
	static const char *const depth_f[] = {"Depth"};
	char pre[8], name[32];
	int rc = 0;
	for (int j = 0; rc == 0 && j < MLAW_N_MOTORS; j++) {
		snprintf(pre, sizeof pre, "%s_", motor_name[j]);
		snprintf(name, sizeof name, "MotorCmd_%s", motor_name[j]);
		rc = ctrl_msg_bind(&b->cmd[j], dbc, name, pre, cmd_f, 2, err, errn);
		snprintf(name, sizeof name, "Encoder_%s", motor_name[j]);
		if (rc == 0)
			rc = ctrl_msg_bind(&b->enc[j], dbc, name, pre, enc_f, 2, err, errn);
	}
	for (int j = 0; rc == 0 && j < MLAW_N_SERVOS; j++) {
		snprintf(pre, sizeof pre, "%s_", servo_name[j]);
		snprintf(name, sizeof name, "ServoCmd_%s", servo_name[j]);
		rc = ctrl_msg_bind(&b->servo[j], dbc, name, pre, servo_f, 2, err, errn);
	}
	if (rc == 0)
		rc = ctrl_msg_bind(&b->depth, dbc, "Depth", "Depth_", depth_f, 1, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&b->cmd[0], 1, "VOLTAGE", &b->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&b->cmd[0], 1, "COAST", &b->v_coast, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&b->servo[0], 1, "POSITION", &b->v_position, err, errn);
	if (rc)
		return rc;
	mlaw_gains lg;
	double lo, hi;
	ctrl_msg_range(&b->cmd[0], 0, &lo, &hi);
	mlaw_gains_from(g, fmin(hi, -lo), &lg);
	mlaw_init(&b->law, &lg);
	b->fb.cpr = cpr;
	b->out.servo_rad[MLAW_B1] = b->out.servo_rad[MLAW_B2] = lg.b0_deg * CTRL_DEG;
	b->b_lo_rad = lg.b_lo_deg * CTRL_DEG;
	return 0;
}

int mlaw_board_step(mlaw_board *b, const ctrl_sched_line *l, int run, double dt_s, double t_now_s,
		    double period_s, uint32_t tick, ctrl_send_fn send, void *arg)
{
	mlaw_setpoint(l, &b->sp);
	b->fb.have_enc = 1;
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		if (!b->enc[j].n_rx) {
			b->fb.have_enc = 0;
			continue;
		}
		b->fb.counts[j] = ctrl_unwrap_step(&b->unwrap[j], (int32_t)ctrl_msg_get(&b->enc[j], 0));
	}
	b->fb.have_depth = b->depth.n_rx > 0;
	b->fb.depth_m = b->fb.have_depth ? ctrl_msg_get(&b->depth, 0) : NAN;
	if (run) {
		mlaw_step(&b->law, &b->sp, &b->fb, dt_s, &b->out);
	} else {
		mlaw_reset(&b->law);   /* re-anchor when the plant comes back */
		b->out.motors_on = 0;
		/* SAFE: water out of the buoyancy tanks, the robot rises (INIT, before
		 * the plant's first frames, leaves them where they are) */
		if (b->safe)
			b->out.servo_rad[MLAW_B1] = b->out.servo_rad[MLAW_B2] = b->b_lo_rad;
	}
	for (int j = 0; j < MLAW_N_SERVOS; j++) {
		if (!ctrl_msg_due(&b->servo[j], t_now_s, period_s))
			continue;
		ctrl_msg_set(&b->servo[j], 0, b->out.servo_rad[j] / CTRL_DEG);
		ctrl_msg_set(&b->servo[j], 1, b->v_position);
		send(arg, &b->servo[j], tick);
	}
	for (int j = 0; j < MLAW_N_MOTORS; j++) {
		int on = b->out.motors_on;
		ctrl_msg_set(&b->cmd[j], 0, on ? b->out.v[j] : 0.0);
		ctrl_msg_set(&b->cmd[j], 1, on ? b->v_voltage : b->v_coast);
		send(arg, &b->cmd[j], tick);
	}
	return b->fb.have_enc;
}

int flaw_board_bind(flaw_board *b, const can_dbc *dbc, const double *g, double cpr, char *err,
		    size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	int rc = ctrl_msg_bind(&b->cmd, dbc, "MotorCmd_Wheel", "Wheel_", cmd_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_msg_bind(&b->enc, dbc, "Encoder_Wheel", "Wheel_", enc_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&b->cmd, 1, "VOLTAGE", &b->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&b->cmd, 1, "COAST", &b->v_coast, err, errn);
	if (rc)
		return rc;
	double lo, hi;
	ctrl_msg_range(&b->cmd, 0, &lo, &hi);
	flaw_gains_from(g, fmin(hi, -lo), &b->g);
	ctrl_pid_init(&b->pid, b->g.kp_v_per_radps, b->g.ki_v_per_rad, 0, -b->g.v_max_v, b->g.v_max_v);
	b->cpr = cpr;
	return 0;
}

int flaw_board_step(flaw_board *b, const ctrl_sched_line *l, double sp_t0_s, double t_s, int run,
		    double dt_s, uint32_t tick, ctrl_send_fn send, void *arg)
{
	flaw_setpoint(l, sp_t0_s, &b->sp);
	b->w_ref = flaw_ref(&b->sp, t_s);
	b->on = run && b->enc.n_rx > 0;
	if (b->enc.n_rx) {
		int64_t cnt = ctrl_unwrap_step(&b->unwrap, (int32_t)ctrl_msg_get(&b->enc, 0));
		b->pos_rad = ctrl_counts_to_rad(cnt, b->cpr);
		b->w_meas = ctrl_msg_get(&b->enc, 1);
	}
	if (b->on) {
		double e = b->w_ref - b->w_meas;
		b->v = ctrl_pid_step(&b->pid, e, 0, b->g.kff_vs_per_rad * b->w_ref, dt_s);
	} else {
		ctrl_pid_reset(&b->pid);
		b->v = 0;
	}
	ctrl_msg_set(&b->cmd, 0, b->v);
	ctrl_msg_set(&b->cmd, 1, b->on ? b->v_voltage : b->v_coast);
	send(arg, &b->cmd, tick);
	return b->on;
}

unsigned ctrl_motor_check_step(ctrl_motor_check *m, const ctrl_checks *k, double v_cmd, double w_radps,
			       double i_a, double dt_s)
{
	unsigned f = 0;
	/* driven and not turning: a back-EMF of nearly nothing at a voltage
	 * that turns a healthy motor within a few tens of ms */
	if (k->stall_v > 0 && fabs(v_cmd) >= k->stall_v && fabs(w_radps) < k->stall_radps)
		m->stalled_s += dt_s;
	else
		m->stalled_s = 0;
	if (k->stall_v > 0 && m->stalled_s >= k->stall_s)
		f |= CTRL_FAULT_STALL;
	if (k->i_trip_a > 0 && isfinite(i_a) && fabs(i_a) > k->i_trip_a)
		m->over_s += dt_s;
	else
		m->over_s = 0;
	if (k->i_trip_a > 0 && m->over_s >= k->i_trip_s)
		f |= CTRL_FAULT_OVERCURRENT;
	return f;
}

unsigned ctrl_servo_check_step(ctrl_servo_check *m, const ctrl_checks *k, double cmd_rad, double fb_rad,
			       double dt_s)
{
	if (!(k->servo_err_rad > 0) || !isfinite(fb_rad))
		return 0;
	/* standing still: within a tenth of the allowed error of where it was */
	if (!m->have || fabs(fb_rad - m->ref_rad) > 0.1 * k->servo_err_rad) {
		m->ref_rad = fb_rad, m->still_s = 0, m->have = 1;
		return 0;
	}
	if (fabs(cmd_rad - fb_rad) > k->servo_err_rad)
		m->still_s += dt_s;
	else
		m->still_s = 0;
	return m->still_s >= k->servo_s ? CTRL_FAULT_SERVO : 0;
}
