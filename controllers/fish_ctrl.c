/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fish_ctrl.c - the momentum-wheel fish's reference controller board: a
 * wheel-speed PI from Encoder_Wheel's velocity to the wheel's armature
 * voltage, following the paper's strategies: constant spin (turns), the
 * sinusoidal wheel omega(t) = A sin(nu t) (straight swimming), bursts of
 * spin and rest, and rest (wheel held at zero speed).
 */
#include "ctrl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct fish {
	ctrl_msg enc, cmd;
	ctrl_unwrap unwrap;
	double v_voltage, v_coast;
	flaw_gains g;
	ctrl_pid pid;
	flaw_sp sp;
	double w_ref, w_meas, v;
	double pos_rad;
	int on;
} fish;

static fish g_fish;

static int bind(void *ctx, ctrl_node *n, const double *g, char *err, size_t errn)
{
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	fish *f = ctx;
	int rc = ctrl_msg_bind(&f->cmd, n->dbc, "MotorCmd_Wheel", "Wheel_", cmd_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_msg_bind(&f->enc, n->dbc, "Encoder_Wheel", "Wheel_", enc_f, 2, err, errn);
	if (rc == 0)
		rc = ctrl_node_rx(n, &f->enc);
	if (rc == 0)
		rc = ctrl_msg_enum(&f->cmd, 1, "VOLTAGE", &f->v_voltage, err, errn);
	if (rc == 0)
		rc = ctrl_msg_enum(&f->cmd, 1, "COAST", &f->v_coast, err, errn);
	if (rc)
		return rc;
	double lo, hi;
	ctrl_msg_range(&f->cmd, 0, &lo, &hi);
	flaw_gains_from(g, fmin(hi, -lo), &f->g);
	ctrl_pid_init(&f->pid, f->g.kp_v_per_radps, f->g.ki_v_per_rad, 0, -f->g.v_max_v, f->g.v_max_v);
	return 0;
}

static void step(void *ctx, ctrl_node *n, const ctrl_cycle *c)
{
	fish *f = ctx;
	flaw_setpoint(c->sp, c->sp_t0_s, &f->sp);
	f->w_ref = flaw_ref(&f->sp, c->t_s);
	f->on = c->state == CTRL_ST_RUN && f->enc.n_rx > 0;
	if (f->enc.n_rx) {
		int64_t cnt = ctrl_unwrap_step(&f->unwrap, (int32_t)ctrl_msg_get(&f->enc, 0));
		f->pos_rad = ctrl_counts_to_rad(cnt, n->o.cpr);
		f->w_meas = ctrl_msg_get(&f->enc, 1);
	}
	if (f->on) {
		double e = f->w_ref - f->w_meas;
		f->v = ctrl_pid_step(&f->pid, e, 0, f->g.kff_vs_per_rad * f->w_ref, c->dt_s);
		n->faults &= ~CTRL_FAULT_NO_FB;
	} else {
		ctrl_pid_reset(&f->pid);
		f->v = 0;
		if (c->state == CTRL_ST_RUN)
			n->faults |= CTRL_FAULT_NO_FB;
	}
	ctrl_msg_set(&f->cmd, 0, f->v);
	ctrl_msg_set(&f->cmd, 1, f->on ? f->v_voltage : f->v_coast);
	ctrl_node_send(n, &f->cmd, c->tick);
}

static void log_header(void *ctx, FILE *f)
{
	(void)ctx;
	fprintf(f, ",mode,w_ref_radps,w_meas_radps,pos_rad,v\n");
}

static void log_row(void *ctx, FILE *out, const ctrl_cycle *c)
{
	fish *f = ctx;
	(void)c;
	fprintf(out, ",%s,%.5f,%.5f,%.5f,%.4f\n", flaw_mode_names[f->sp.mode], f->w_ref, f->w_meas,
		f->pos_rad, f->v);
}

static const char help[] =
	"Wheel speed PI: V = kff omega_ref + kp (omega_ref - omega) + ki int(...),\n"
	"omega from Encoder_Wheel's Velocity, clamped to +-vmax and the DBC range,\n"
	"integrating only while unsaturated.  Strategies (key mode): spin holds omega;\n"
	"sine follows omega(t) = amp sin(nu (t - t0)), t0 the line's time; burst spins\n"
	"at omega for t_on, rests (omega 0) for t_off, repeated from t0; rest holds the\n"
	"wheel at zero speed.  Without encoder feedback the motor is commanded COAST.\n";

int main(int argc, char **argv)
{
	static ctrl_key gkeys[FLAW_G_N];
	flaw_gkeys(gkeys);
	ctrl_robot r = {
		.prog = "fish-ctrl",
		.what = "The momentum-wheel fish's reference controller: wheel speed PI with the\n"
			"spin, sine and burst strategies.",
		.help = help,
		.keys = flaw_keys, .n_keys = FLAW_K_N,
		.gkeys = gkeys, .n_gkeys = FLAW_G_N,
		.cpr_default = 4096,
		.ctx = &g_fish,
		.bind = bind, .step = step,
		.log_header = log_header, .log_row = log_row,
	};
	return ctrl_main(argc, argv, &r);
}
