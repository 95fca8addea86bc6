/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * fuzz_rx.c - the bridge's receive path as a live bus drives it: whatever
 * the input says, as datagrams on the bridge's bus (CAN and CAN FD frames
 * of any id, length and flags, error and remote frames, and reads that are
 * no frame at all), taken by can_sock_recv, validated, decoded and bound to
 * the plant's inputs, tick by tick, in a lockstep run on a socket pair.  The
 * catalog holds a command of 512 signals in a 64-byte FD frame (as wide as
 * a catalog may be) beside the manta's motor command.  Every frame is
 * accounted for: applied, rejected by reason, or after the end.
 *
 * Input: records of [kind][id: 4 bytes][len][len bytes]; kind & 3 picks a
 * classic frame, an FD frame or a raw datagram of len bytes; kind & 4 sets
 * the error flag, kind & 8 the remote flag.
 */
#include "hil.h"

#include <linux/can.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

static char dir[256], out[300];
static hil_config cfg;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc, (void)argv;
	snprintf(dir, sizeof dir, "/tmp/fuzz-rx-%d", (int)getpid());
	mkdir(dir, 0700);
	char p[400];
	snprintf(p, sizeof p, "%s/wide.dbc", dir);
	FILE *f = fopen(p, "w");
	if (!f)
		exit(1);
	fprintf(f, "VERSION \"\"\nBU_: Ctrl Plant\n\nBO_ 32 PlantSync: 8 Plant\n"
		   " SG_ Sync_Tick : 0|32@1+ (1,0) [0|4294967295] \"\" Ctrl\n\n"
		   "BO_ 272 Encoder_L1: 8 Plant\n SG_ L1_Position : 0|32@1- (1,0) [-2147483648|2147483647] "
		   "\"counts\" Ctrl\n\nBO_ 257 MotorCmd_L2: 8 Ctrl\n"
		   " SG_ L2_VoltageCmd : 0|16@1- (0.001,0) [-24|24] \"V\" Plant\n"
		   " SG_ L2_Alive : 16|4@1+ (1,0) [0|15] \"\" Plant\n"
		   " SG_ L2_F : 32|32@1- (1,0) [-1000|1000] \"V\" Plant\n"
		   "SIG_VALTYPE_ 257 L2_F : 1;\n\nBO_ 256 MotorCmd_Wide: 64 Ctrl\n");
	for (int i = 0; i < 512; i++)
		fprintf(f, " SG_ W%d : %d|1@1+ (1,0) [0|1] \"V\" Plant\n", i, i);
	fprintf(f, "\nBA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\nBA_ \"GenMsgCycleTime\" BO_ 32 5;\n"
		   "BA_ \"GenMsgCycleTime\" BO_ 256 5;\nBA_ \"GenMsgCycleTime\" BO_ 257 5;\n"
		   "BA_ \"GenMsgCycleTime\" BO_ 272 5;\n");
	fclose(f);
	snprintf(p, sizeof p, "%s/wide.yaml", dir);
	f = fopen(p, "w");
	if (!f)
		exit(1);
	/* no tick echoed: lockstep does not wait, each tick takes what came */
	fprintf(f, "robot: manta\nplant: {model: manta}\nbus: {iface: vcan0, dbc: wide.dbc}\n"
		   "loop: {mode: lockstep, duration_s: 0.02}\nstale: {window_ms: 5, alive_frames: 2, "
		   "response: zero}\nsync: {message: PlantSync, tick: Sync_Tick}\n"
		   "commands:\n  MotorCmd_Wide: {signals: {W0: motor_v.L1}}\n"
		   "  MotorCmd_L2: {alive: L2_Alive, signals: {L2_VoltageCmd: motor_v.L2, L2_F: motor_v.R1}}\n"
		   "feedback:\n  Encoder_L1: {signals: {L1_Position: enc_counts.L1}}\n");
	fclose(f);
	hil_cdiag d;
	if (hil_config_load(p, &cfg, &d)) {
		fprintf(stderr, "fuzz_rx: %s:%d:%d: %s\n", d.file, d.line, d.col, d.msg);
		exit(1);
	}
	snprintf(out, sizeof out, "%s/rec", dir);
	return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	int sv[2];
	if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv))
		return 0;
	int big = 1 << 22;
	setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	uint64_t sent = 0;
	for (size_t i = 0; i + 6 <= size;) {
		uint8_t kind = data[i];
		uint32_t id;
		memcpy(&id, data + i + 1, 4);
		size_t len = data[i + 5];
		i += 6;
		if (len > size - i)
			len = size - i;
		struct canfd_frame k;
		memset(&k, 0, sizeof k);
		k.can_id = id & (CAN_EFF_FLAG | CAN_EFF_MASK);
		if (kind & 4)
			k.can_id |= CAN_ERR_FLAG;
		if (kind & 8)
			k.can_id |= CAN_RTR_FLAG;
		ssize_t w;
		switch (kind & 3) {
		case 0: /* classic */
			k.len = (uint8_t)(len > 8 ? 8 : len);
			memcpy(k.data, data + i, k.len);
			w = write(sv[1], &k, CAN_MTU);
			break;
		case 1: /* FD */
			k.len = (uint8_t)(len > 64 ? 64 : len);
			memcpy(k.data, data + i, k.len);
			w = write(sv[1], &k, CANFD_MTU);
			break;
		default: /* no frame at all */
			w = write(sv[1], data + i, len);
			break;
		}
		sent += w > 0;
		i += len;
	}
	hil_run_opts o = {.out_dir = out, .mode_set = 1, .mode = HIL_LOCKSTEP, .bus_fd = sv[0], .quiet = 1};
	hil_stats st;
	int rc = hil_run(&cfg, &o, &st);
	close(sv[0]);
	close(sv[1]);
	if (rc)
		abort();
	uint64_t rej = 0;
	for (int r = 0; r < HIL_REJ_N; r++)
		rej += st.rejects[r];
	/* every frame taken is applied, rejected or came after the end */
	if (st.rx_frames != st.rx_applied + rej + st.rx_after_end + st.rx_fault_dropped + st.rx_overflow)
		abort();
	(void)sent;
	return 0;
}
