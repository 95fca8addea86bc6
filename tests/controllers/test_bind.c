/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_bind.c - the controllers' frames found by name in the robots'
 * catalogs, value-table names resolved, and a command frame built through a
 * binding decoding to what was set (Tick, Alive, voltage).
 *
 * usage: test_bind MANTA.dbc FISH.dbc
 */
#include "ctrl.h"
#include "../check.h"

#include <string.h>

static void test_manta(const char *path)
{
	can_dbc *dbc = NULL;
	can_diag d;
	char err[256];
	int rc = can_dbc_load(path, &dbc, &d);
	CHECK(rc == 0, "load %s", path);
	if (rc)
		return;
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	static const char *const servo_f[] = {"AngleCmd", "Mode"};
	static const char *const mot[] = {"L1", "L2", "R1", "R2"};
	static const char *const srv[] = {"P1", "P2", "B1", "B2", "T"};
	for (int j = 0; j < 4; j++) {
		ctrl_msg b;
		char name[32], pre[8];
		snprintf(pre, sizeof pre, "%s_", mot[j]);
		snprintf(name, sizeof name, "MotorCmd_%s", mot[j]);
		CHECK(ctrl_msg_bind(&b, dbc, name, pre, cmd_f, 2, err, sizeof err) == 0, "%s", err);
		CHECK(b.alive_idx >= 0 && b.tick_idx >= 0, "%s has Alive and Tick", name);
		snprintf(name, sizeof name, "Encoder_%s", mot[j]);
		CHECK(ctrl_msg_bind(&b, dbc, name, pre, enc_f, 2, err, sizeof err) == 0, "%s", err);
	}
	for (int j = 0; j < 5; j++) {
		ctrl_msg b;
		char name[32], pre[8];
		snprintf(pre, sizeof pre, "%s_", srv[j]);
		snprintf(name, sizeof name, "ServoCmd_%s", srv[j]);
		CHECK(ctrl_msg_bind(&b, dbc, name, pre, servo_f, 2, err, sizeof err) == 0, "%s", err);
	}

	/* a command through the binding, encoded and decoded back */
	ctrl_msg b;
	double volt, coast, lo, hi;
	ctrl_msg_bind(&b, dbc, "MotorCmd_R2", "R2_", cmd_f, 2, err, sizeof err);
	CHECK(ctrl_msg_enum(&b, 1, "VOLTAGE", &volt, err, sizeof err) == 0, "%s", err);
	CHECK(ctrl_msg_enum(&b, 1, "COAST", &coast, err, sizeof err) == 0, "%s", err);
	CHECK(volt != coast, "VOLTAGE and COAST differ");
	CHECK(ctrl_msg_enum(&b, 1, "TURBO", &volt, err, sizeof err) < 0 && strstr(err, "TURBO"),
	      "unknown value named: %s", err);
	ctrl_msg_range(&b, 0, &lo, &hi);
	CHECK(lo == -24 && hi == 24, "voltage range from the DBC: [%g, %g]", lo, hi);
	ctrl_msg_set(&b, 0, -7.25);
	ctrl_msg_set(&b, 1, volt);
	b.phys[b.alive_idx] = 9;
	b.phys[b.tick_idx] = 123456;
	can_msg f;
	CHECK(can_msg_encode(b.m, b.phys, CAN_RANGE_REJECT, &f, NULL) == 0, "encode");
	double phys[CTRL_MAX_SIGS];
	uint8_t act[CTRL_MAX_SIGS];
	CHECK(can_msg_decode(b.m, &f, phys, act) == 0, "decode");
	CHECK_NEAR(phys[b.idx[0]], -7.25, 1e-9, "voltage");
	CHECK_NEAR(phys[b.tick_idx], 123456, 0, "tick");
	CHECK_NEAR(phys[b.alive_idx], 9, 0, "alive");

	/* what is not there is named */
	static const char *const none_f[] = {"Nope"};
	CHECK(ctrl_msg_bind(&b, dbc, "MotorCmd_X9", "X9_", cmd_f, 2, err, sizeof err) < 0 &&
	      strstr(err, "MotorCmd_X9"), "missing message named: %s", err);
	CHECK(ctrl_msg_bind(&b, dbc, "PlantSync", "Sync_", none_f, 1, err, sizeof err) < 0 &&
	      strstr(err, "Sync_Nope"), "missing signal named: %s", err);
	can_dbc_free(dbc);
}

static void test_fish(const char *path)
{
	can_dbc *dbc = NULL;
	can_diag d;
	char err[256];
	int rc = can_dbc_load(path, &dbc, &d);
	CHECK(rc == 0, "load %s", path);
	if (rc)
		return;
	static const char *const cmd_f[] = {"VoltageCmd", "Mode"};
	static const char *const enc_f[] = {"Position", "Velocity"};
	static const char *const sync_f[] = {"Tick", "Period"};
	static const char *const hb_f[] = {"State", "Faults", "Uptime"};
	ctrl_msg b;
	CHECK(ctrl_msg_bind(&b, dbc, "MotorCmd_Wheel", "Wheel_", cmd_f, 2, err, sizeof err) == 0, "%s", err);
	CHECK(ctrl_msg_bind(&b, dbc, "Encoder_Wheel", "Wheel_", enc_f, 2, err, sizeof err) == 0, "%s", err);
	CHECK(ctrl_msg_bind(&b, dbc, "PlantSync", "Sync_", sync_f, 2, err, sizeof err) == 0, "%s", err);
	CHECK(ctrl_msg_bind(&b, dbc, "CtrlHeartbeat", "Ctrl_", hb_f, 3, err, sizeof err) == 0, "%s", err);
	double v;
	CHECK(ctrl_msg_enum(&b, 0, "SAFE", &v, err, sizeof err) == 0, "%s", err);
	can_dbc_free(dbc);
}

int main(int argc, char **argv)
{
	if (argc != 3) {
		fprintf(stderr, "usage: test_bind MANTA.dbc FISH.dbc\n");
		return 2;
	}
	test_manta(argv[1]);
	test_fish(argv[2]);
	return check_done("test_bind");
}
