/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * manta_params.c - the default prototype.  The paper's Tables I and II are not
 * in its text: dimensions follow its figures and reported ratios (body length
 * 0.39 m from 0.42 m/s = 1.07 BL/s), the rest are stated assumptions, and the
 * hydrodynamic coefficients are the calibration of MODEL.md.
 */
#include "manta/manta.h"

#include <string.h>

static void body_default(manta_body_params *b)
{
	*b = (manta_body_params){
		.mass_kg = 2.2,
		.j_kgm2 = {0.018, 0.070, 0.044},   /* J_y with the entrained water, MODEL.md */
		.rho_kgpm3 = 1000.0,
		.g_mps2 = 9.81,
		.area_m2 = {0.021, 0.027, 0.090},
		.cd_axis = {1.0, 1.0, 3.0},   /* heave: a flat plate broadside, MODEL.md */
		.cb = 0.1793,
		.cm_nms = {0.05, 0.025, 0.05773},   /* C_M,y: the body alone, MODEL.md */
		.rb_up_m = 0.0032,
		.res_vmax_m3 = 50e-6,
		.res_fill0 = 0.5,
		.res_b_m = {{0.12, -0.04, 0.0}, {0.12, 0.04, 0.0}},
		.tail_area_m2 = 0.004,
		.tail_x_m = -0.22,
		.tail_cl_per_rad = 3.0,
	};
}

static void fin_default(manta_fin_params *f)
{
	*f = (manta_fin_params){
		.w_m = 0.12,
		.l1_m = 0.060,
		.l2_m = 0.140,
		.k_per_m = 4.1667,   /* l2(W) = 0.08 m */
		.pivot_b_m = {0.0, 0.08, -0.04},  /* hinge plane 40 mm above the CM */
		.n_strips = 4,       /* convergence study, MODEL.md */
		.cn = {8.256, 8.256},  /* fitted: Cn,i Cp,i^2 with Cp,i = 1 (MODEL.md) */
		.cp = {1.0, 1.0},
		.ce = {0.8, 0.5},  /* fitted, with CR,i = 1 - CE,i */
		.cr = {0.2, 0.5},
	};
}

static void motor_default(manta_motor_params *m)
{
	*m = (manta_motor_params){
		.r_ohm = 2.0,
		.l_h = 0.4e-3,
		.kt_nm_per_a = 0.0105,
		.j_rotor_kgm2 = 1.0e-6,
		.gear_ratio = 90.0,
		.eta = 0.8,
		.j_crank_kgm2 = 2.0e-4,
		.b_nms = 0.002,
		.tau_c_nm = 0.02,
		.i_max_a = 2.0,
		.v_max_v = 8.4,
		.enc_cpr = 4680,    /* 13-line Hall, x4 quadrature, x90 gearbox */
	};
}

static void servo_default(manta_servo_params s[MANTA_N_SERVOS])
{
	const double pi = 3.141592653589793;
	manta_servo_params fast = {10.5, 0.02, 0.0087, -pi / 2, pi / 2};
	s[MANTA_P1] = s[MANTA_P2] = fast;
	s[MANTA_B1] = s[MANTA_B2] = (manta_servo_params){5.2, 0.03, 0.0087, 0.0, pi};
	s[MANTA_T] = (manta_servo_params){10.5, 0.02, 0.0087, -pi / 4, pi / 4};
}

static void sensor_default(manta_sensor_params *s)
{
	*s = (manta_sensor_params){
		.acc_noise_mps2 = 0.02,
		.acc_bias_sd_mps2 = 0.05,
		.gyro_noise_radps = 0.002,
		.gyro_bias_sd_radps = 0.005,
		.p_atm_pa = 101325.0,
		.p_noise_pa = 20.0,
		.p_sensor_b_m = {-0.15, 0.0, 0.0},
		.att_noise_rad = 0.003,
		.i_noise_a = 0.01,
		.seed = 1,
	};
}

void manta_params_default(manta_params *p)
{
	memset(p, 0, sizeof *p);
	body_default(&p->body);
	fin_default(&p->fin);
	p->link = manta_linkage_default();
	p->link.phase0_rad = 2.2689;   /* 130 deg: stroke timing against Eq. (4), MODEL.md */
	p->link2 = manta_linkage_default_g2();
	p->link2.phase0_rad = p->link.phase0_rad;
	motor_default(&p->motor);
	servo_default(p->servo);
	sensor_default(&p->sensor);
	manta_ext_neutral(p);
	p->hydro_on = 1;
	p->gravity_on = 1;
}
