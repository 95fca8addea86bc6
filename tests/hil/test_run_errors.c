/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_run_errors.c - what goes wrong in a run is not lost (on a socket pair
 * for the bus, so on any host):
 *  - a plant step that fails: the bridge counts the ticks it failed on,
 *    records the first as a plant_error event (events.csv), reports it in
 *    manifest.json and goes on ticking (the controller keeps its frames);
 *  - frames the socket refuses: counted as tx_errors, not in can.log;
 *  - a recording that cannot be written whole (a file-size limit): the run
 *    fails with the file named, in manifest.json too;
 *  - a replayed recording that is not one (malformed line, ticks going
 *    backwards, a line past the end of can.log): the replay stops with the
 *    file and line and the run fails (-EBADMSG); a good one replays whole;
 *    --out the replayed directory is refused before anything is written;
 *  - a command message as wide as the catalog allows (512 signals in a
 *    64-byte FD frame) is decoded on a live bus without writing past the
 *    bridge's buffers; a catalog with a wider message is refused, named.
 */
#include "hil.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <linux/can.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "../check.h"

#define FAIL_AT 50

static hil_plant_ops wrapped;
static const hil_plant_ops *real;
static long calls;

static int failing_step(void *plant, const double *in, double dt_s)
{
	if (calls++ >= FAIL_AT)
		return -EDOM; /* as a model leaving its valid range: the state held */
	return real->step(plant, in, dt_s);
}

/* A synthetic CPU load in the loop's own thread: 1.5 ms of work a step
 * at 1 kHz, so that every tick misses its deadline. */
static int slow_step(void *plant, const double *in, double dt_s)
{
	struct timespec t0, t1;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do
		clock_gettime(CLOCK_MONOTONIC, &t1);
	while ((t1.tv_sec - t0.tv_sec) * 1000000000L + (t1.tv_nsec - t0.tv_nsec) < 1500000);
	return real->step(plant, in, dt_s);
}

/* On the last step, a board's frames that will arrive after the last tick:
 * more than one tick's pending list holds. */
static int late_fd = -1, late_n = 5000;
static long late_at, late_calls;
static int late_step(void *plant, const double *in, double dt_s)
{
	if (++late_calls == late_at)
		for (int i = 0; i < late_n; i++) {
			struct can_frame k = {.can_id = 256, .len = 8};
			if (write(late_fd, &k, CAN_MTU) != CAN_MTU)
				break;
		}
	return real->step(plant, in, dt_s);
}

static int out_mode; /* 1: every output far past any signal's range, 2: NaN */

static void bad_outputs(void *plant, double *out)
{
	real->outputs(plant, out);
	for (size_t k = 0; k < real->n_out; k++)
		out[k] = out_mode == 1 ? 1e12 : NAN;
}

static int file_has(const char *dir, const char *name, const char *what)
{
	char p[600], line[512];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	FILE *f = fopen(p, "r");
	int hit = 0;
	while (f && !hit && fgets(line, sizeof line, f))
		hit = strstr(line, what) != NULL;
	if (f)
		fclose(f);
	return hit;
}

static hil_config c;
static hil_stats st;

static int run(const char *cfg, hil_mode mode, double dur, int bus, const char *out,
	       const char *replay)
{
	hil_cdiag d;
	if (hil_config_load(cfg, &c, &d)) {
		CHECK(0, "%s:%d: %s", d.file, d.line, d.msg);
		return -EINVAL;
	}
	hil_run_opts o = {.out_dir = out, .duration_s = dur, .mode_set = 1, .mode = mode,
			  .bus_fd = bus, .replay_dir = replay, .quiet = 1};
	int rc = hil_run(&c, &o, &st);
	hil_config_free(&c);
	return rc;
}

static void write_file(const char *dir, const char *name, const char *text)
{
	char p[600];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	FILE *f = fopen(p, "w");
	if (f) {
		fputs(text, f);
		fclose(f);
	}
}

static char cfg[400];

static void test_plant_error(void)
{
	char p[600];
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	char dir[] = "/tmp/hil-run-errors-XXXXXX";
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	hil_cdiag d;
	CHECK(hil_config_load(cfg, &c, &d) == 0, "load");
	wrapped = *c.ops;
	real = c.ops;
	wrapped.step = failing_step;
	c.ops = &wrapped;
	hil_run_opts o = {.out_dir = dir, .duration_s = 0.2, .mode_set = 1, .mode = HIL_REALTIME,
			  .bus_fd = sv[0], .quiet = 1};
	CHECK(hil_run(&c, &o, &st) == 0, "the run itself failed");
	hil_config_free(&c);
	CHECK(st.ticks > FAIL_AT, "only %llu ticks", (unsigned long long)st.ticks);
	CHECK(st.plant_errors == st.ticks - FAIL_AT, "%llu plant errors in %llu ticks",
	      (unsigned long long)st.plant_errors, (unsigned long long)st.ticks);
	CHECK(st.plant_error_tick == FAIL_AT, "first plant error at tick %lld",
	      (long long)st.plant_error_tick);
	CHECK(st.plant_error_code == EDOM, "plant error code %d", st.plant_error_code);
	CHECK(st.tx_frames > 0 && st.tx_errors == 0, "sent %llu, refused %llu",
	      (unsigned long long)st.tx_frames, (unsigned long long)st.tx_errors);
	char want[160];
	snprintf(want, sizeof want, ",%d,plant_error,%s", FAIL_AT, strerror(EDOM));
	CHECK(file_has(dir, "events.csv", want), "events.csv has no '%s'", want);
	snprintf(want, sizeof want, "\"plant_errors\": %llu,", (unsigned long long)st.plant_errors);
	CHECK(file_has(dir, "manifest.json", want), "manifest.json has no '%s'", want);
	snprintf(want, sizeof want, "\"plant_error_tick\": %d,", FAIL_AT);
	CHECK(file_has(dir, "manifest.json", want), "manifest.json has no '%s'", want);
	printf("plant error: %llu ticks, the step failed on %llu from tick %lld (%s); %llu frames sent\n",
	       (unsigned long long)st.ticks, (unsigned long long)st.plant_errors,
	       (long long)st.plant_error_tick, strerror(st.plant_error_code),
	       (unsigned long long)st.tx_frames);
	close(sv[0]);
	close(sv[1]);

	/* the bus's far end gone: every send refused (EPIPE), counted, not recorded */
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	close(sv[1]);
	signal(SIGPIPE, SIG_IGN);
	CHECK(run(cfg, HIL_REALTIME, 0.1, sv[0], dir, NULL) == 0, "run with the peer gone");
	CHECK(st.tx_frames == 0 && st.tx_errors > 0 && st.tx_error_code == EPIPE,
	      "peer gone: sent %llu, refused %llu (%s)", (unsigned long long)st.tx_frames,
	      (unsigned long long)st.tx_errors, strerror(st.tx_error_code));
	snprintf(want, sizeof want, "\"tx_errors\": %llu,", (unsigned long long)st.tx_errors);
	CHECK(file_has(dir, "manifest.json", want), "manifest.json has no '%s'", want);
	snprintf(p, sizeof p, "%s/can.log", dir);
	FILE *f = fopen(p, "r");
	CHECK(f && fgetc(f) == EOF, "can.log holds frames that were never sent");
	if (f)
		fclose(f);
	printf("peer gone: %llu frames refused (%s), none in can.log\n",
	       (unsigned long long)st.tx_errors, strerror(st.tx_error_code));
	close(sv[0]);

	/* outputs past their signals' ranges: sent clamped, counted, one event a
	 * message; NaN outputs: not sent, counted */
	for (out_mode = 1; out_mode <= 2; out_mode++) {
		CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
		CHECK(hil_config_load(cfg, &c, &d) == 0, "load");
		wrapped = *c.ops;
		real = c.ops;
		wrapped.outputs = bad_outputs;
		c.ops = &wrapped;
		size_t ntx = c.n_tx;
		char first[64];
		snprintf(first, sizeof first, ",clamped,%s\n", c.tx[0].msg->name);
		hil_run_opts o2 = {.out_dir = dir, .duration_s = 0.1, .mode_set = 1,
				   .mode = HIL_REALTIME, .bus_fd = sv[0], .quiet = 1};
		CHECK(hil_run(&c, &o2, &st) == 0, "run with bad outputs");
		hil_config_free(&c);
		if (out_mode == 1) {
			CHECK(st.tx_clamped > 0 && st.tx_encode_errors == 0, "clamped %llu, not sent %llu",
			      (unsigned long long)st.tx_clamped, (unsigned long long)st.tx_encode_errors);
			CHECK(file_has(dir, "events.csv", first), "events.csv has no '%s'", first);
			snprintf(p, sizeof p, "%s/events.csv", dir);
			FILE *ev = fopen(p, "r");
			size_t n = 0;
			char line[256];
			while (ev && fgets(line, sizeof line, ev))
				n += strstr(line, ",clamped,") != NULL;
			if (ev)
				fclose(ev);
			CHECK(n >= 1 && n <= ntx, "%zu clamped events for %zu feedback messages", n, ntx);
			printf("outputs past range: %llu signals sent clamped, %zu events\n",
			       (unsigned long long)st.tx_clamped, n);
		} else {
			CHECK(st.tx_encode_errors > 0, "NaN outputs: none counted as not sent");
			printf("NaN outputs: %llu feedback frames not sent, %llu sent (no plant output in them)\n",
			       (unsigned long long)st.tx_encode_errors, (unsigned long long)st.tx_frames);
		}
		close(sv[0]);
		close(sv[1]);
	}

	/* a file-size limit: the recording cannot be written whole */
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	signal(SIGXFSZ, SIG_IGN);
	struct rlimit old, lim;
	getrlimit(RLIMIT_FSIZE, &old);
	lim = old;
	lim.rlim_cur = 4096;
	setrlimit(RLIMIT_FSIZE, &lim);
	int rc = run(cfg, HIL_REALTIME, 0.5, sv[0], dir, NULL);
	setrlimit(RLIMIT_FSIZE, &old);
	CHECK(rc == -EIO, "a recording cut at 4 KiB: rc %d", rc);
	CHECK(file_has(dir, "manifest.json", "\"recording_error\": \"/tmp/hil-run-errors-"),
	      "manifest.json does not say the recording is incomplete");
	printf("file-size limit: the run failed (rc %d), manifest names the file\n", rc);
	close(sv[0]);
	close(sv[1]);
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

/* A hand-made recording: three frames (ids the catalog does not know, so
 * rejected as unknown, as a replay must reject them again). */
static const char *const can_log = "(0.000100) vcan0 7A1#01\n(0.000200) vcan0 7A2#02\n"
				   "(0.000300) vcan0 7A3#03\n";

static void test_replay(void)
{
	char rec[] = "/tmp/hil-replay-XXXXXX", out[700], p[800];
	CHECK(mkdtemp(rec) != NULL, "mkdtemp");
	snprintf(out, sizeof out, "%s/out", rec);
	write_file(rec, "can.log", can_log);
	write_file(rec, "manifest.json", "{\n  \"ticks\": 20,\n}\n");
	static const struct {
		const char *applied, *why;
		int rc;
	} cases[] = {
		{"can_log_line,tick,result\n1,2,rejected\n2,5,rejected\n3,5,rejected\n", "", 0},
		{"can_log_line,tick,result\n1,2,rejected\n2;5;rejected\n", "applied.csv:3: want", -EBADMSG},
		{"can_log_line,tick,result\n1,5,rejected\n2,4,rejected\n", "applied.csv:3: tick goes back",
		 -EBADMSG},
		{"can_log_line,tick,result\n2,5,rejected\n1,6,rejected\n", "applied.csv:3: can_log_line does",
		 -EBADMSG},
		{"can_log_line,tick,result\n1,2,rejected\n9,5,rejected\n", "applied.csv:3: can_log_line past",
		 -EBADMSG},
		{"can_log_line,tick,result\n1,2,maybe\n", "applied.csv:2: want", -EBADMSG},
	};
	for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
		write_file(rec, "applied.csv", cases[k].applied);
		int rc = run(cfg, HIL_REPLAY, 0, -1, out, rec);
		CHECK(rc == cases[k].rc, "replay case %zu: rc %d, want %d", k, rc, cases[k].rc);
		if (cases[k].rc == 0)
			CHECK(st.rx_frames == 3 && st.rejects[HIL_REJ_UNKNOWN_ID] == 3 && st.ticks == 20,
			      "good recording: %llu frames replayed, %llu unknown, %llu ticks",
			      (unsigned long long)st.rx_frames,
			      (unsigned long long)st.rejects[HIL_REJ_UNKNOWN_ID],
			      (unsigned long long)st.ticks);
		else
			CHECK(file_has(out, "manifest.json", cases[k].why),
			      "replay case %zu: manifest has no '%s'", k, cases[k].why);
	}
	/* a frame an rx fault dropped in the run is dropped again, not applied */
	write_file(rec, "applied.csv",
		   "can_log_line,tick,result\n1,2,rejected\n2,5,fault_dropped\n3,5,rejected\n");
	CHECK(run(cfg, HIL_REPLAY, 0, -1, out, rec) == 0, "replay with a fault_dropped frame");
	CHECK(st.rx_frames == 3 && st.rx_fault_dropped == 1 && st.rejects[HIL_REJ_UNKNOWN_ID] == 2,
	      "fault_dropped replayed: %llu frames, %llu dropped, %llu unknown",
	      (unsigned long long)st.rx_frames, (unsigned long long)st.rx_fault_dropped,
	      (unsigned long long)st.rejects[HIL_REJ_UNKNOWN_ID]);
	CHECK(file_has(out, "applied.csv", "2,5,fault_dropped"), "the replay's applied.csv lost it");
	/* --out the directory being replayed: refused, the recording untouched */
	write_file(rec, "applied.csv", cases[0].applied);
	CHECK(run(cfg, HIL_REPLAY, 0, -1, rec, rec) == -EINVAL, "--out the replayed directory");
	CHECK(file_has(rec, "can.log", "7A3#03") && file_has(rec, "applied.csv", "3,5,rejected"),
	      "the replayed recording was overwritten");
	snprintf(p, sizeof p, "rm -rf '%s'", rec);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", rec);
	printf("replay: a good recording replays whole, 5 broken ones stop with file and line, "
	       "--out = --replay refused\n");
}

/* A catalog with a 64-byte feedback frame: the bridge's socket takes CAN FD
 * (before, every FD frame was refused as not sendable), and the far end of
 * the bus gets it as a CAN FD frame of 64 bytes. */
static void test_fd(const char *fd_cfg)
{
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	int big = 1 << 22;
	setsockopt(sv[0], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	char dir[] = "/tmp/hil-fd-XXXXXX", p[600];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	CHECK(run(fd_cfg, HIL_REALTIME, 0.1, sv[0], dir, NULL) == 0, "FD run");
	CHECK(st.tx_errors == 0, "%llu frames refused (%s)", (unsigned long long)st.tx_errors,
	      strerror(st.tx_error_code));
	struct canfd_frame k;
	int fd64 = 0, classic = 0;
	ssize_t n;
	while ((n = read(sv[1], &k, sizeof k)) > 0) {
		if (n == CANFD_MTU && k.can_id == 272 && k.len == 64)
			fd64++;
		else if (n == CAN_MTU)
			classic++;
	}
	CHECK(fd64 >= 5 && classic >= 10, "the far end got %d FD frames of 64 bytes, %d classic",
	      fd64, classic);
	printf("CAN FD catalog: %d feedback frames of 64 bytes and %d classic ones reached the far "
	       "end, none refused\n", fd64, classic);
	close(sv[0]);
	close(sv[1]);
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

/* A catalog whose command message has n one-bit signals in 64 bytes. */
static void wide_catalog(const char *dir, int n)
{
	char p[600];
	snprintf(p, sizeof p, "%s/wide.dbc", dir);
	FILE *f = fopen(p, "w");
	if (!f)
		return;
	fprintf(f, "VERSION \"\"\nBU_: Ctrl Plant\n\nBO_ 32 PlantSync: 8 Plant\n"
		   " SG_ Sync_Tick : 0|32@1+ (1,0) [0|4294967295] \"\" Ctrl\n\n"
		   "BO_ 272 Encoder_L1: 8 Plant\n SG_ L1_Position : 0|32@1- (1,0) [-2147483648|2147483647] "
		   "\"counts\" Ctrl\n\nBO_ 256 MotorCmd_Wide: 64 Ctrl\n");
	for (int i = 0; i < n; i++)
		fprintf(f, " SG_ W%d : %d|1@1+ (1,0) [0|1] \"V\" Plant\n", i, i % 512);
	fprintf(f, "\nBA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\nBA_ \"GenMsgCycleTime\" BO_ 32 5;\n"
		   "BA_ \"GenMsgCycleTime\" BO_ 256 5;\nBA_ \"GenMsgCycleTime\" BO_ 272 5;\n");
	fclose(f);
	write_file(dir, "wide.yaml",
		   "robot: manta\nplant: {model: manta}\nbus: {iface: vcan0, dbc: wide.dbc}\n"
		   "loop: {duration_s: 1}\nsync: {message: PlantSync, tick: Sync_Tick}\n"
		   "commands:\n  MotorCmd_Wide: {signals: {W0: motor_v.L1}}\n"
		   "feedback:\n  Encoder_L1: {signals: {L1_Position: enc_counts.L1}}\n");
}

static void test_wide(void)
{
	char dir[] = "/tmp/hil-wide-XXXXXX", p[600];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	wide_catalog(dir, 512);
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	int big = 1 << 22;
	setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	setsockopt(sv[0], SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
	/* the frames a controller sends, waiting on the bus for the run */
	int sent = 0;
	for (int i = 0; i < 200; i++) {
		struct canfd_frame k = {.can_id = 256, .len = 64, .flags = 0};
		memset(k.data, i & 1 ? 0xff : 0x55, sizeof k.data);
		sent += write(sv[1], &k, CANFD_MTU) == (ssize_t)CANFD_MTU;
	}
	snprintf(p, sizeof p, "%s/wide.yaml", dir);
	char out[700];
	snprintf(out, sizeof out, "%s/rec", dir);
	CHECK(run(p, HIL_REALTIME, 0.05, sv[0], out, NULL) == 0, "the run with a 512-signal command");
	CHECK(sent == 200 && st.rx_applied == 200, "applied %llu of %d wide frames",
	      (unsigned long long)st.rx_applied, sent);
	printf("a command of 512 signals (64 bytes): %llu of %d frames applied, nothing written past a "
	       "buffer\n", (unsigned long long)st.rx_applied, sent);
	close(sv[0]);
	close(sv[1]);
	/* one more signal: the catalog is refused, the message named */
	wide_catalog(dir, 513);
	hil_cdiag d;
	int rc = hil_config_load(p, &c, &d);
	CHECK(rc != 0 && strstr(d.msg, "MotorCmd_Wide has 513 signals, more than 512"),
	      "a 513-signal message: rc %d, '%s'", rc, d.msg);
	if (!rc)
		hil_config_free(&c);
	printf("a message of 513 signals: refused (%s:%d: %s)\n", d.file, d.line, d.msg);
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

/* A realtime run whose ticks miss their deadlines past the budget says it
 * is not a valid real-time run (manifest, hil_realtime_valid); a run within
 * it, or one in lockstep, is valid. */
static void test_deadlines(void)
{
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	char dir[] = "/tmp/hil-deadline-XXXXXX";
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	hil_cdiag d;
	CHECK(hil_config_load(cfg, &c, &d) == 0, "load");
	wrapped = *c.ops;
	real = c.ops;
	wrapped.step = slow_step;
	c.ops = &wrapped;
	hil_run_opts o = {.out_dir = dir, .duration_s = 0.1, .mode_set = 1, .mode = HIL_REALTIME,
			  .bus_fd = sv[0], .quiet = 1};
	CHECK(hil_run(&c, &o, &st) == 0, "the run itself failed");
	char why[400];
	int valid = hil_realtime_valid(&c, &st, why, sizeof why);
	CHECK(!valid && strstr(why, "missed their deadline"), "a starved loop: valid %d (%s), %llu overruns "
	      "of %llu", valid, why, (unsigned long long)st.overruns, (unsigned long long)st.ticks);
	CHECK(file_has(dir, "manifest.json", "\"realtime_valid\": false"), "manifest.json: realtime_valid");
	char want[80];
	snprintf(want, sizeof want, "\"skipped_ticks\": %llu,", (unsigned long long)st.skipped_ticks);
	CHECK(st.skipped_ticks > 0 && file_has(dir, "manifest.json", want), "manifest.json: %s", want);
	printf("a loop starved by 1.5 ms a tick: not a valid real-time run (%s)\n", why);
	/* the budget's edge, and lockstep */
	hil_stats s2 = {.ticks = 1000, .overruns = 50};
	CHECK(hil_realtime_valid(&c, &s2, NULL, 0), "50 of 1000 ticks (the 5 %% budget) is valid");
	s2.overruns = 51;
	CHECK(!hil_realtime_valid(&c, &s2, NULL, 0), "51 of 1000 ticks is not");
	c.mode = HIL_LOCKSTEP;
	CHECK(hil_realtime_valid(&c, &s2, NULL, 0), "lockstep has no deadline");
	hil_config_free(&c);
	close(sv[0]);
	close(sv[1]);
	char p[600];
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

/* Frames that arrive after the last tick are counted and recorded as
 * after_end, however many: none lost while the recording closes. */
static void test_after_end(void)
{
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	int big = 1 << 23;
	setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	setsockopt(sv[0], SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
	char dir[] = "/tmp/hil-afterend-XXXXXX";
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	hil_cdiag d;
	CHECK(hil_config_load(cfg, &c, &d) == 0, "load");
	wrapped = *c.ops;
	real = c.ops;
	wrapped.step = late_step;
	c.ops = &wrapped;
	late_fd = sv[1], late_calls = 0, late_at = 50;
	hil_run_opts o = {.out_dir = dir, .duration_s = 0.05, .mode_set = 1, .mode = HIL_REALTIME,
			  .bus_fd = sv[0], .quiet = 1};
	CHECK(hil_run(&c, &o, &st) == 0, "the run itself failed");
	hil_config_free(&c);
	CHECK(st.ticks == 50, "%llu ticks", (unsigned long long)st.ticks);
	CHECK(st.rx_after_end == (uint64_t)late_n && st.rx_overflow == 0,
	      "%llu of %d frames after the last tick counted, %llu dropped", (unsigned long long)st.rx_after_end,
	      late_n, (unsigned long long)st.rx_overflow);
	char p[600], line[256];
	snprintf(p, sizeof p, "%s/applied.csv", dir);
	FILE *f = fopen(p, "r");
	long n = 0;
	while (f && fgets(line, sizeof line, f))
		n += strstr(line, ",after_end") != NULL;
	if (f)
		fclose(f);
	CHECK(n == late_n, "applied.csv lists %ld after_end, want %d", n, late_n);
	printf("after the last tick: %llu frames counted and recorded as after_end (more than a tick's list "
	       "of %d), none lost\n", (unsigned long long)st.rx_after_end, HIL_PEND_MAX);
	close(sv[0]);
	close(sv[1]);
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

/* A feedback frame carries the bridge's own figures where the config binds
 * them: PlantStatus.Plant_Rejects counts the frames the bridge rejected. */
static void test_bridge_ports(void)
{
	char dir[] = "/tmp/hil-bports-XXXXXX", p[700], line[512];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	/* the fish's config with Plant_Rejects bound, its catalog named absolutely */
	char cdir[PATH_MAX];
	if (!realpath(cfg, cdir))
		snprintf(cdir, sizeof cdir, "%s", cfg);
	char *slash = strrchr(cdir, '/');
	if (slash)
		*slash = 0;
	snprintf(p, sizeof p, "%s/robot.yaml", dir);
	FILE *in = fopen(cfg, "r"), *out = fopen(p, "w");
	int bound = 0;
	while (in && out && fgets(line, sizeof line, in)) {
		char *d = strstr(line, "dbc: ");
		if (d && !strchr(d + 5, '/')) {
			fprintf(out, "%.*sdbc: %s/%s", (int)(d - line), line, cdir, d + 5);
			continue;
		}
		if (strstr(line, "PlantStatus:")) {
			fputs("  PlantStatus: {alive: Plant_Alive, signals: {Plant_SimTime: t, Plant_Rejects: "
			      "bridge.rejects}, const: {Plant_State: 1, Plant_Faults: 0}}\n", out);
			bound = 1;
			continue;
		}
		fputs(line, out);
	}
	if (in)
		fclose(in);
	if (out)
		fclose(out);
	CHECK(bound, "%s has no PlantStatus line", cfg);
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	for (int i = 0; i < 7; i++) { /* an id the catalog does not hold: rejected */
		struct can_frame k = {.can_id = 0x7ee, .len = 8};
		CHECK(write(sv[1], &k, CAN_MTU) == CAN_MTU, "write");
	}
	char rec[720];
	snprintf(rec, sizeof rec, "%s/rec", dir);
	CHECK(run(p, HIL_REALTIME, 0.25, sv[0], rec, NULL) == 0, "the run");
	CHECK(st.rejects[HIL_REJ_UNKNOWN_ID] == 7, "%llu unknown ids rejected",
	      (unsigned long long)st.rejects[HIL_REJ_UNKNOWN_ID]);
	struct canfd_frame k;
	ssize_t n;
	int status = 0, last = -1;
	while ((n = read(sv[1], &k, sizeof k)) > 0)
		if (k.can_id == 0x011 && n == CAN_MTU) { /* PlantStatus: Plant_Rejects in byte 7 */
			status++;
			last = k.data[7];
		}
	CHECK(status >= 2 && last == 7, "%d PlantStatus frames, the last says %d rejects (want 7)", status, last);
	printf("PlantStatus.Plant_Rejects bound to bridge.rejects: %d frames, the last says %d\n", status, last);
	close(sv[0]);
	close(sv[1]);
	snprintf(p, sizeof p, "rm -rf '%s'", dir);
	if (system(p) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
}

int main(int argc, char **argv)
{
	CHECK(argc == 3, "usage: test_run_errors configs/fish.yaml tests/hil/fd.yaml");
	if (argc != 3)
		return check_done("test_run_errors");
	snprintf(cfg, sizeof cfg, "%s", argv[1]);
	test_plant_error();
	test_replay();
	test_fd(argv[2]);
	test_wide();
	test_deadlines();
	test_after_end();
	test_bridge_ports();
	return check_done("test_run_errors");
}
