/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_sensors.c - the boundary of the plant: seeded sensor noise, IMU
 * specific force with gravity, pressure depth, encoder counts, servo slew and
 * deadband, motor current limit, reservoir mass and trim.
 */
#include "manta/manta.h"
#include "manta_check.h"

#include <math.h>
#include <string.h>

static manta_state S, T;

static void hold(const manta_state *s, manta_inputs *u)
{
	memset(u, 0, sizeof *u);
	for (int k = 0; k < MANTA_N_SERVOS; k++)
		u->servo_cmd_rad[k] = s->servo_rad[k];
}

static void test_seeded(void)
{
	manta_params p;
	manta_inputs u = {0};
	manta_params_default(&p);
	manta_init(&S, &p, 0.75);
	manta_init(&T, &p, 0.75);
	hold(&S, &u);
	int same = 1;
	for (int k = 0; k < 200; k++) {
		manta_step(&S, &u, 1e-3);
		manta_step(&T, &u, 1e-3);
		same &= !memcmp(S.y.imu_f_b_mps2, T.y.imu_f_b_mps2, sizeof S.y.imu_f_b_mps2) &&
			S.y.pressure_pa == T.y.pressure_pa;
	}
	CHECK(same, "same seed must give the same sensor stream");
	p.sensor.seed = 2;
	manta_init(&T, &p, 0.75);
	manta_step(&T, &u, 1e-3);
	manta_init(&S, &S.p, 0.75);
	manta_step(&S, &u, 1e-3);
	CHECK(S.y.imu_f_b_mps2[0] != T.y.imu_f_b_mps2[0], "another seed must give another stream");
}

static void test_at_rest(void)
{
	manta_params p;
	manta_inputs u = {0};
	manta_params_default(&p);
	manta_init(&S, &p, 0.75);
	hold(&S, &u);
	double f[3] = {0, 0, 0}, w[3] = {0, 0, 0}, d = 0;
	int n = 2000;
	for (int k = 0; k < n; k++) {
		manta_step(&S, &u, 1e-3);
		for (int j = 0; j < 3; j++)
			f[j] += S.y.imu_f_b_mps2[j] / n, w[j] += S.y.imu_w_b_radps[j] / n;
		d += S.y.depth_m / n;
	}
	CHECK(fabs(f[2] - S.acc_bias[2] + p.body.g_mps2) < 0.005, "at rest f_z %.4f, want -g + bias %.4f",
	      f[2], S.acc_bias[2] - p.body.g_mps2);
	CHECK(fabs(f[0] - S.acc_bias[0]) < 0.005, "at rest f_x %.4f, want bias %.4f", f[0], S.acc_bias[0]);
	CHECK(fabs(w[1] - S.gyro_bias[1]) < 0.0005, "at rest q %.5f, want bias %.5f", w[1], S.gyro_bias[1]);
	double z = S.x.p_w_m[2] + 0;   /* level: the port is at the CM depth */
	CHECK(fabs(d - z) < 0.002, "pressure depth %.4f m, true %.4f m", d, z);
}

static void test_motor_and_encoder(void)
{
	manta_params p;
	manta_inputs u = {0};
	manta_params_default(&p);
	p.hydro_on = 0;   /* so that no fluid load back-drives the idle cranks */
	manta_init(&S, &p, 0.75);
	hold(&S, &u);
	double imax = 0;
	for (int k = 0; k < 1000; k++) {
		u.motor_v[MANTA_L1] = 50.0;   /* clamped to the supply */
		manta_step(&S, &u, 1e-3);
		imax = fmax(imax, fabs(S.motor_i_a[MANTA_L1]));   /* the armature, not its noisy reading */
		double enc = S.y.enc_counts[MANTA_L1] * 6.283185307179586 / p.motor.enc_cpr;
		double lsb = 6.283185307179586 / p.motor.enc_cpr;
		if (!(enc <= S.y.crank_rad[MANTA_L1] + 1e-12 && S.y.crank_rad[MANTA_L1] < enc + lsb)) {
			CHECK(0, "encoder %.6f vs crank %.6f rad at tick %d", enc, S.y.crank_rad[MANTA_L1], k);
			break;
		}
	}
	CHECK(imax <= p.motor.i_max_a + 1e-12, "current %.3f A beyond the limit", imax);
	double w_free = p.motor.v_max_v / (p.motor.kt_nm_per_a * p.motor.gear_ratio);
	CHECK(S.y.crank_radps[MANTA_L1] > 0.5 * w_free && S.y.crank_radps[MANTA_L1] < w_free,
	      "crank rate %.2f rad/s, no-load %.2f", S.y.crank_radps[MANTA_L1], w_free);
	CHECK(S.y.crank_rad[MANTA_R1] == 0.0, "an idle crank moved");
}

static void test_servo(void)
{
	manta_params p;
	manta_inputs u = {0};
	manta_params_default(&p);
	manta_init(&S, &p, 0.75);
	hold(&S, &u);
	const manta_servo_params *sp = &p.servo[MANTA_P1];
	u.servo_cmd_rad[MANTA_P1] = 1.0;
	double prev = 0, rmax = 0;
	for (int k = 0; k < 500; k++) {
		manta_step(&S, &u, 1e-3);
		rmax = fmax(rmax, (S.y.servo_pos_rad[MANTA_P1] - prev) / 1e-3);
		prev = S.y.servo_pos_rad[MANTA_P1];
	}
	CHECK(rmax <= sp->rate_max_radps + 1e-9, "slew %.3f rad/s beyond %.3f", rmax, sp->rate_max_radps);
	CHECK(rmax > 0.99 * sp->rate_max_radps, "a 1 rad step must slew at the limit (%.3f)", rmax);
	CHECK(fabs(prev - 1.0) <= sp->deadband_rad, "servo settles at %.4f rad", prev);
	u.servo_cmd_rad[MANTA_P1] = prev + 0.5 * sp->deadband_rad;
	manta_step(&S, &u, 1e-3);
	CHECK(S.y.servo_pos_rad[MANTA_P1] == prev, "a command inside the deadband moved the servo");
}

static void test_reservoir(void)
{
	manta_params p;
	manta_inputs u = {0};
	manta_params_default(&p);
	manta_init(&S, &p, 0.75);
	hold(&S, &u);
	double m0 = S.y.mass_kg;
	u.servo_cmd_rad[MANTA_B1] = p.servo[MANTA_B1].hi_rad;   /* left reservoir full */
	for (int k = 0; k < 3000; k++)
		manta_step(&S, &u, 1e-3);
	double dm = p.body.rho_kgpm3 * p.body.res_vmax_m3 * (1 - p.body.res_fill0);
	const manta_servo_params *sb = &p.servo[MANTA_B1];
	double tol = p.body.rho_kgpm3 * p.body.res_vmax_m3 * sb->deadband_rad / (sb->hi_rad - sb->lo_rad);
	CHECK(fabs(S.y.mass_kg - m0 - dm) <= tol + 1e-12, "mass %.5f kg, want %.5f +- %.5f", S.y.mass_kg,
	      m0 + dm, tol);
	CHECK(S.y.rpy_rad[1] < -0.02, "a full head reservoir must trim nose down (pitch %.3f rad)",
	      S.y.rpy_rad[1]);
	CHECK(S.y.rpy_rad[0] < -0.005, "a full left reservoir must roll left (roll %.3f rad)",
	      S.y.rpy_rad[0]);
	CHECK(S.y.p_w_m[2] > 0.76, "heavier must sink (z %.3f m)", S.y.p_w_m[2]);
}

int main(void)
{
	test_seeded();
	test_at_rest();
	test_motor_and_encoder();
	test_servo();
	test_reservoir();
	return CHECK_DONE();
}
