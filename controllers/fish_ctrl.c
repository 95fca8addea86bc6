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

static flaw_board g_fish;
static ctrl_motor_check g_motor;   /* the wheel's plausibility (the node's) */
static int g_i_idx = -1;

static int bind(void *ctx, ctrl_node *n, const double *g, char *err, size_t errn)
{
	flaw_board *f = ctx;
	int rc = flaw_board_bind(f, n->dbc, g, n->o.cpr, err, errn);
	if (rc == 0)
		rc = ctrl_node_rx(n, &f->enc);
	g_i_idx = ctrl_msg_sig(&f->enc, "Wheel_", "Current");
	return rc;
}

static int send(void *arg, ctrl_msg *b, uint32_t tick)
{
	return ctrl_node_send(arg, b, tick);
}

static void step(void *ctx, ctrl_node *n, const ctrl_cycle *c)
{
	int run = c->state == CTRL_ST_RUN;
	int on = flaw_board_step(ctx, c->sp, c->sp_t0_s, c->t_s, run, c->dt_s, c->tick, send, n);
	if (on)
		n->faults &= ~CTRL_FAULT_NO_FB;
	else if (run)
		n->faults |= CTRL_FAULT_NO_FB;
	flaw_board *b = ctx;
	if (!on || !(c->dt_s > 0))
		return;
	double i = g_i_idx >= 0 ? b->enc.phys[g_i_idx] : NAN;
	unsigned f = ctrl_motor_check_step(&g_motor, &n->o.checks, b->v, b->w_meas, i, c->plant_dt_s);
	if (f & ~n->faults)
		fprintf(stderr, "fish-ctrl: t=%.3f s: wheel fault%s%s: SAFE until restarted\n", c->t_s,
			f & CTRL_FAULT_STALL ? " stall" : "", f & CTRL_FAULT_OVERCURRENT ? " over-current" : "");
	n->faults |= f;
}

static void log_header(void *ctx, FILE *f)
{
	(void)ctx;
	fprintf(f, ",mode,w_ref_radps,w_meas_radps,pos_rad,v\n");
}

static void log_row(void *ctx, FILE *out, const ctrl_cycle *c)
{
	const flaw_board *f = ctx;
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
