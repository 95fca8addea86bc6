/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_ext.c - the extension terms of the manta plant: the table tools
 * enumerate, and access to each parameter by "term.param".
 */
#include "manta/manta.h"

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

static const plant_ext_param added_mass_p[] = {
	{"X_udot_kg", "kg", 0, 0, 5, 1, 0, 0},
	{"Y_vdot_kg", "kg", 0, 0, 10, 1, 0, 0},
	{"Z_wdot_kg", "kg", 0, 0, 20, 1, 0, 0},
	{"K_pdot_kgm2", "kg m^2", 0, 0, 0.1, 1, 0, 0},
	{"M_qdot_kgm2", "kg m^2", 0, 0, 0.1, 1, 0, 0},
	{"N_rdot_kgm2", "kg m^2", 0, 0, 0.1, 1, 0, 0},
};
static const plant_ext_param buoyancy_p[] = {
	{"cb_x_m", "m", 0, -0.03, 0.03, 1, 0, 0},
	{"cb_y_m", "m", 0, -0.03, 0.03, 1, 0, 0},
	{"cb_z_m", "m", 0, -0.03, 0.03, 1, 0, 0},
	{"excess", "1", 0, -0.05, 0.05, 1, 0, 0},
};
static const plant_ext_param delay_p[] = {
	{"delay_s", "s", 0, 0, 0.2, PLANT_EXT_DELAY, 0, 0},
};
static const plant_ext_param torque_sat_p[] = {
	{"tau_max_Nm", "N m", 1e3, 0.05, 5, 0, 0, 0},
};
static const plant_ext_param slack_p[] = {
	{"gain", "1", 0, 0, 1, 1, 0, 0},
	{"beta_rad", "rad", 0.26, 0.05, 1.0, 1, 0, 0},
};

static const plant_ext_param drag_p[] = {
	{"scale", "1", 1, 0.3, 3, 1, 0, 0},
};
static const plant_ext_param bias_p[] = {
	{"acc_x_mps2", "m/s^2", 0, -0.5, 0.5, 1, 0, 0},
	{"acc_y_mps2", "m/s^2", 0, -0.5, 0.5, 1, 0, 0},
	{"acc_z_mps2", "m/s^2", 0, -0.5, 0.5, 1, 0, 0},
	{"gyro_x_radps", "rad/s", 0, -0.05, 0.05, 1, 0, 0},
	{"gyro_y_radps", "rad/s", 0, -0.05, 0.05, 1, 0, 0},
	{"gyro_z_radps", "rad/s", 0, -0.05, 0.05, 1, 0, 0},
	{"depth_m", "m", 0, -0.2, 0.2, 1, 0, 0},
};

static const plant_ext_desc table[] = {
	{"added_mass", "Fossen's diagonal added mass of the body, in the mass matrix with its Coriolis terms",
	 6, added_mass_p, 0},
	{"buoyancy", "centre-of-buoyancy offset beyond the base arm and non-neutral buoyancy (restoring moment)",
	 4, buoyancy_p, 0},
	{"delay", "transport delay of every actuator command (motors and servos)", 1, delay_p, 0},
	{"torque_sat", "saturation of each gearbox output torque", 1, torque_sat_p, 0},
	{"film_slack", "loose film at small phase difference beta: normal force lost as gain*exp(-(beta/beta_rad)^2)",
	 2, slack_p, 0},
	{"body_drag", "body drag force and moment coefficients (C_B, C_M of Eq. (25)) scaled", 1, drag_p, 0},
	{"sensor_bias", "constant offsets of the accelerometer, the gyro and the depth reading", 7, bias_p, 0},
};
#define N_EXT (sizeof table / sizeof table[0])

const plant_ext_desc *manta_extensions(size_t *n)
{
	*n = N_EXT;
	return table;
}

/* Where "term.param" (or "sensor.FIELD", "disturbance.yaw_Nm") lives in the
 * parameter struct, or NULL. */
static double *ext_field(manta_params *p, const char *name)
{
#define E(f) offsetof(manta_params, ext.f)
#define S(f) offsetof(manta_params, sensor.f)
	static const struct {
		const char *name;
		size_t off;
	} map[] = {
		{"added_mass.X_udot_kg", E(added_mass[0])},
		{"added_mass.Y_vdot_kg", E(added_mass[1])},
		{"added_mass.Z_wdot_kg", E(added_mass[2])},
		{"added_mass.K_pdot_kgm2", E(added_mass[3])},
		{"added_mass.M_qdot_kgm2", E(added_mass[4])},
		{"added_mass.N_rdot_kgm2", E(added_mass[5])},
		{"buoyancy.cb_x_m", E(cb_off_m[0])},
		{"buoyancy.cb_y_m", E(cb_off_m[1])},
		{"buoyancy.cb_z_m", E(cb_off_m[2])},
		{"buoyancy.excess", E(buoy_excess)},
		{"delay.delay_s", E(delay_s)},
		{"torque_sat.tau_max_Nm", E(tau_max_nm)},
		{"film_slack.gain", E(slack_gain)},
		{"film_slack.beta_rad", E(slack_beta_rad)},
		{"body_drag.scale", E(drag_scale)},
		{"sensor_bias.acc_x_mps2", E(acc_bias[0])},
		{"sensor_bias.acc_y_mps2", E(acc_bias[1])},
		{"sensor_bias.acc_z_mps2", E(acc_bias[2])},
		{"sensor_bias.gyro_x_radps", E(gyro_bias[0])},
		{"sensor_bias.gyro_y_radps", E(gyro_bias[1])},
		{"sensor_bias.gyro_z_radps", E(gyro_bias[2])},
		{"sensor_bias.depth_m", E(depth_bias_m)},
		{"disturbance.yaw_Nm", E(dist_yaw_nm)},
		{"fault.fin_lost.L", E(fin_lost[0])},
		{"fault.fin_lost.R", E(fin_lost[1])},
		{"fault.locked.L1", E(locked[0])},
		{"fault.locked.L2", E(locked[1])},
		{"fault.locked.R1", E(locked[2])},
		{"fault.locked.R2", E(locked[3])},
		{"fault.current.n_mps", E(current_w_mps[0])},
		{"fault.current.e_mps", E(current_w_mps[1])},
		{"fault.current.d_mps", E(current_w_mps[2])},
		{"sensor.acc_noise_mps2", S(acc_noise_mps2)},
		{"sensor.acc_bias_sd_mps2", S(acc_bias_sd_mps2)},
		{"sensor.gyro_noise_radps", S(gyro_noise_radps)},
		{"sensor.gyro_bias_sd_radps", S(gyro_bias_sd_radps)},
		{"sensor.p_noise_pa", S(p_noise_pa)},
		{"sensor.att_noise_rad", S(att_noise_rad)},
		{"sensor.i_noise_a", S(i_noise_a)},
		{"sensor.ar1", S(ar1)},
	};
#undef E
#undef S
	for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
		if (!strcmp(map[i].name, name))
			return (double *)((char *)p + map[i].off);
	return NULL;
}

int manta_ext_set(manta_params *p, const char *name, double value)
{
	double *f = ext_field(p, name);
	if (!f)
		return -ENOENT;
	if (!strncmp(name, "fault.", 6)) {   /* a share or a flag in 0..1; a current to 5 m/s */
		double hi = strncmp(name, "fault.current.", 14) ? 1 : 5, lo = hi > 1 ? -5 : 0;
		if (!(value >= lo && value <= hi))
			return -ERANGE;
	}
	*f = value;
	return 0;
}

int manta_ext_get(const manta_params *p, const char *name, double *value)
{
	double *f = ext_field((manta_params *)p, name);
	if (!f)
		return -ENOENT;
	*value = *f;
	return 0;
}

void manta_ext_neutral(manta_params *p)
{
	char name[96];
	for (size_t i = 0; i < N_EXT; i++)
		for (size_t j = 0; j < table[i].n_params; j++) {
			snprintf(name, sizeof name, "%s.%s", table[i].name, table[i].params[j].name);
			manta_ext_set(p, name, table[i].params[j].neutral);
		}
	p->ext.dist_yaw_nm = 0;
	memset(p->ext.fin_lost, 0, sizeof p->ext.fin_lost);
	memset(p->ext.locked, 0, sizeof p->ext.locked);
	memset(p->ext.current_w_mps, 0, sizeof p->ext.current_w_mps);
}
