/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * ctrl_keys.c - the manta's and the fish's schedule keys and gains keys, and
 * their mapping onto the laws' setpoints and gains (ctrl.h).
 */
#include "ctrl.h"

#include <math.h>
#include <string.h>

const ctrl_key mlaw_keys[MLAW_K_N] = {
	[MLAW_K_F] = {"f", "Hz", 0, 5, NULL, 0, 0, "flapping frequency (crank turns per second)"},
	[MLAW_K_BETA_L] = {"beta_l", "deg", -180, 180, NULL, 0, 0, "left fin: phase of G1 (L1) over G2 (L2)"},
	[MLAW_K_BETA_R] = {"beta_r", "deg", -180, 180, NULL, 0, 0, "right fin: phase of G1 (R1) over G2 (R2)"},
	[MLAW_K_PSI_M] = {"psi_m", "deg", 0, 90, NULL, 0, 0, "horizontal DOF amplitude (P1 = psi, P2 = -psi)"},
	[MLAW_K_PSI_B] = {"psi_b", "deg", -360, 360, NULL, 0, 0, "horizontal DOF bias phase (pitch)"},
	[MLAW_K_DEPTH] = {"depth", "m", 0, 16, NULL, 1, NAN, "depth hold by B1/B2 ('off': reservoirs at b0)"},
	[MLAW_K_TAIL] = {"tail", "deg", -90, 90, NULL, 0, 0, "tail servo angle"},
};

void mlaw_gkeys(ctrl_key g[MLAW_G_N])
{
	static const ctrl_key k[MLAW_G_N] = {
		[MLAW_G_KP] = {"kp", "V/rad", 0, 1e4, NULL, 0, 0, "crank phase proportional gain"},
		[MLAW_G_KI] = {"ki", "V/(rad s)", 0, 1e5, NULL, 0, 0, "crank phase integral gain"},
		[MLAW_G_KD] = {"kd", "V s/rad", 0, 1e3, NULL, 0, 0, "crank rate-error gain"},
		[MLAW_G_KFF] = {"kff", "V s/rad", 0, 100, NULL, 0, 0,
				"feed-forward: back-EMF constant at the crank (k N)"},
		[MLAW_G_VMAX] = {"vmax", "V", 0, 1e3, NULL, 0, 0, "armature voltage clamp (and the DBC range)"},
		[MLAW_G_DKP] = {"depth_kp", "deg/m", 0, 1e5, NULL, 0, 0, "depth hold proportional gain"},
		[MLAW_G_DKI] = {"depth_ki", "deg/(m s)", 0, 1e5, NULL, 0, 0, "depth hold integral gain"},
		[MLAW_G_DKD] = {"depth_kd", "deg s/m", 0, 1e5, NULL, 0, 0, "depth hold rate gain"},
		[MLAW_G_B0] = {"b0", "deg", 0, 180, NULL, 0, 0, "buoyancy servo angle at neutral fill"},
		[MLAW_G_PSI_RAMP] = {"psi_ramp", "s", 0, 100, NULL, 0, 0, "a psi_b change is spread over this long"},
	};
	mlaw_gains d;
	mlaw_gains_default(&d);
	const double def[MLAW_G_N] = {d.kp_v_per_rad, d.ki_v_per_rads, d.kd_vs_per_rad, d.kff_vs_per_rad,
				      d.v_max_v, d.depth_kp_deg_per_m, d.depth_ki_deg_per_ms,
				      d.depth_kd_degs_per_m, d.b0_deg, d.psi_ramp_s};
	memcpy(g, k, sizeof k);
	for (int i = 0; i < MLAW_G_N; i++)
		g[i].def = def[i];
}

void mlaw_gains_from(const double *g, double v_lim, mlaw_gains *o)
{
	mlaw_gains_default(o);
	o->kp_v_per_rad = g[MLAW_G_KP], o->ki_v_per_rads = g[MLAW_G_KI];
	o->kd_vs_per_rad = g[MLAW_G_KD], o->kff_vs_per_rad = g[MLAW_G_KFF];
	o->v_max_v = fmin(g[MLAW_G_VMAX], v_lim);
	o->depth_kp_deg_per_m = g[MLAW_G_DKP], o->depth_ki_deg_per_ms = g[MLAW_G_DKI];
	o->depth_kd_degs_per_m = g[MLAW_G_DKD], o->b0_deg = g[MLAW_G_B0];
	o->psi_ramp_s = g[MLAW_G_PSI_RAMP];
}

void mlaw_setpoint(const ctrl_sched_line *l, mlaw_sp *sp)
{
	double v[MLAW_K_N];
	for (int i = 0; i < MLAW_K_N; i++)
		v[i] = l ? l->v[i] : mlaw_keys[i].def;
	sp->f_hz = v[MLAW_K_F];
	sp->beta_rad[0] = v[MLAW_K_BETA_L] * CTRL_DEG;
	sp->beta_rad[1] = v[MLAW_K_BETA_R] * CTRL_DEG;
	sp->psi_m_rad = v[MLAW_K_PSI_M] * CTRL_DEG;
	sp->psi_b_rad = v[MLAW_K_PSI_B] * CTRL_DEG;
	sp->depth_m = v[MLAW_K_DEPTH];
	sp->tail_rad = v[MLAW_K_TAIL] * CTRL_DEG;
}

const char *const flaw_mode_names[] = {"spin", "sine", "burst", "rest", NULL};

const ctrl_key flaw_keys[FLAW_K_N] = {
	[FLAW_K_MODE] = {"mode", "", 0, 3, flaw_mode_names, 0, FLAW_REST, "spin | sine | burst | rest"},
	[FLAW_K_OMEGA] = {"omega", "deg/s", -1800, 1800, NULL, 0, 825,
			  "wheel speed of spin and of a burst's on phase"},
	[FLAW_K_AMP] = {"amp", "deg/s", 0, 1800, NULL, 0, 825, "sine: amplitude A of omega(t) = A sin(nu t)"},
	[FLAW_K_NU] = {"nu", "rad/s", 0, 200, NULL, 0, 6.283185307179586, "sine: angular frequency nu"},
	[FLAW_K_T_ON] = {"t_on", "s", 0, 1e5, NULL, 0, 3.5, "burst: spin this long ..."},
	[FLAW_K_T_OFF] = {"t_off", "s", 0, 1e5, NULL, 0, 1.5, "burst: ... then rest this long, repeated"},
};

void flaw_gkeys(ctrl_key g[FLAW_G_N])
{
	static const ctrl_key k[FLAW_G_N] = {
		[FLAW_G_KP] = {"kp", "V/(rad/s)", 0, 1e4, NULL, 0, 0, "wheel speed proportional gain"},
		[FLAW_G_KI] = {"ki", "V/rad", 0, 1e5, NULL, 0, 0, "wheel speed integral gain"},
		[FLAW_G_KFF] = {"kff", "V s/rad", 0, 100, NULL, 0, 0, "feed-forward: back-EMF constant k_e"},
		[FLAW_G_VMAX] = {"vmax", "V", 0, 1e3, NULL, 0, 0,
				 "armature voltage clamp (battery; also the DBC range)"},
	};
	flaw_gains d;
	flaw_gains_default(&d);
	memcpy(g, k, sizeof k);
	g[FLAW_G_KP].def = d.kp_v_per_radps;
	g[FLAW_G_KI].def = d.ki_v_per_rad;
	g[FLAW_G_KFF].def = d.kff_vs_per_rad;
	g[FLAW_G_VMAX].def = d.v_max_v;
}

void flaw_gains_from(const double *g, double v_lim, flaw_gains *o)
{
	*o = (flaw_gains){g[FLAW_G_KP], g[FLAW_G_KI], g[FLAW_G_KFF], fmin(g[FLAW_G_VMAX], v_lim)};
}

void flaw_setpoint(const ctrl_sched_line *l, double t0_s, flaw_sp *sp)
{
	double v[FLAW_K_N];
	for (int i = 0; i < FLAW_K_N; i++)
		v[i] = l ? l->v[i] : flaw_keys[i].def;
	*sp = (flaw_sp){
		.mode = (flaw_mode)(int)v[FLAW_K_MODE],
		.omega_radps = v[FLAW_K_OMEGA] * CTRL_DEG,
		.amp_radps = v[FLAW_K_AMP] * CTRL_DEG,
		.nu_radps = v[FLAW_K_NU],
		.t_on_s = v[FLAW_K_T_ON],
		.t_off_s = v[FLAW_K_T_OFF],
		.t0_s = t0_s,
	};
}
