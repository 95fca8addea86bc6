/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_bench_can.c - benchmarks of the CAN layer that print figures:
 *   hil bench codec  - encode+decode rate over a catalog's messages;
 *   hil bench vcan   - sustained paced send/receive on one interface, each
 *                      frame numbered so that every loss is seen.
 */
#include "can.h"
#include "hil_cmd.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int has_flag(int argc, char **argv, const char *flag)
{
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], flag))
			return 1;
	return 0;
}

static const char *opt_value(int argc, char **argv, const char *opt)
{
	for (int i = 1; i + 1 < argc; i++)
		if (!strcmp(argv[i], opt))
			return argv[i + 1];
	return NULL;
}

/* ---------------------------------------------------------------- codec */

static const char codec_help[] =
	"usage: hil bench codec [FILE.dbc] [--seconds S] [--json]\n"
	"\n"
	"Encodes and decodes every message of the catalog (default\n"
	"configs/manta.dbc) with in-range values for S seconds (default 2) and\n"
	"prints frames per second (one frame = one encode plus one decode) and\n"
	"signals per second.\n";

int cmd_bench_codec(int argc, char **argv)
{
	if (has_flag(argc, argv, "--help")) {
		fputs(codec_help, stdout);
		return HIL_EXIT_OK;
	}
	const char *path = argc > 1 && argv[1][0] != '-' ? argv[1] : "configs/manta.dbc";
	const char *sec = opt_value(argc, argv, "--seconds");
	double seconds = sec ? strtod(sec, NULL) : 2.0;
	can_dbc *dbc;
	can_diag d;
	if (can_dbc_load(path, &dbc, &d)) {
		can_diag_print(&d, stderr);
		return HIL_EXIT_BADINPUT;
	}
	size_t nm = can_dbc_n_msgs(dbc);
	double vals[CAN_MAX_SIGS], out[CAN_MAX_SIGS];
	uint8_t act[CAN_MAX_SIGS];
	uint64_t frames = 0, sigs = 0, check = 0;
	int64_t t0 = mono_ns(), t1 = t0;
	while ((double)(t1 - t0) * 1e-9 < seconds) {
		for (int rep = 0; rep < 1000; rep++) {
			for (size_t i = 0; i < nm; i++) {
				const can_msgdef *m = can_dbc_msg(dbc, i);
				for (size_t j = 0; j < m->n_sigs; j++) {
					const can_sigdef *s = &m->sigs[j];
					double lo = s->min, hi = s->max;
					vals[j] = lo + (hi - lo) * (double)((frames + j) % 7) / 6.0;
				}
				can_msg f;
				can_msg_encode(m, vals, CAN_RANGE_CLAMP, &f, NULL);
				can_msg_decode(m, &f, out, act);
				check += f.data[0];
				frames++;
				sigs += m->n_sigs;
			}
		}
		t1 = mono_ns();
	}
	double dt = (double)(t1 - t0) * 1e-9;
	if (has_flag(argc, argv, "--json"))
		printf("{\"catalog\":\"%s\",\"seconds\":%.3f,\"frames_per_s\":%.0f,\"signals_per_s\":%.0f,"
		       "\"ns_per_frame\":%.1f}\n", path, dt, frames / dt, sigs / dt, dt * 1e9 / frames);
	else
		printf("codec %s: %.0f frames/s encode+decode (%.0f signals/s, %.1f ns per frame) over "
		       "%.2f s [checksum %llu]\n", path, frames / dt, sigs / dt, dt * 1e9 / frames, dt,
		       (unsigned long long)(check & 0xff));
	can_dbc_free(dbc);
	return HIL_EXIT_OK;
}

/* ----------------------------------------------------------------- vcan */

static const char vcan_help[] =
	"usage: hil bench vcan IFACE [--seconds S] [--rate R] [--json]\n"
	"\n"
	"Sends numbered 8-byte frames on IFACE at R frames per second (default\n"
	"20000), paced in 1 ms bursts, for S seconds (default 10), while a second\n"
	"socket on the same interface receives them in another thread.  Prints\n"
	"frames sent, received, lost (numbers never seen), out of order, the\n"
	"sender's full-queue events (kept and retried, never dropped) and the\n"
	"kernel's receive-queue drops.  Zero lost is the pass mark.\n"
	"\n"
	"example:  tools/vcan-sandbox -- build/tools/hil bench vcan vcan0\n";

typedef struct rx_ctx {
	can_sock sock;
	atomic_int done;
	uint64_t received, out_of_order, dup;
	uint32_t expect;
	uint8_t *seen;
	uint64_t seen_n;
} rx_ctx;

static void *rx_thread(void *arg)
{
	rx_ctx *c = arg;
	can_msg f;
	int idle = 0;
	while (idle < 50) {
		int r = can_sock_wait(&c->sock, 20);
		if (r <= 0) {
			idle += atomic_load(&c->done) ? 1 : 0;
			continue;
		}
		while (can_sock_recv(&c->sock, &f) == 1) {
			uint32_t seq;
			memcpy(&seq, f.data, sizeof seq);
			if (seq < c->seen_n) {
				if (c->seen[seq])
					c->dup++;
				c->seen[seq] = 1;
			}
			if (seq != c->expect)
				c->out_of_order++;
			c->expect = seq + 1;
			c->received++;
		}
	}
	return NULL;
}

static int open_bench(can_sock *s, const char *iface, can_tx_policy pol)
{
	can_sock_opts o;
	can_sock_opts_default(&o);
	o.errors = 0;
	o.tx_policy = pol;
	o.rcvbuf = 8 << 20;
	o.n_filters = 1;
	o.filters[0] = (can_idfilter){.id = 0x7A5, .mask = 0x7FF, .ext = 0};
	return can_sock_open(s, iface, &o);
}

/* Send frames [seq, seq+n) now, retrying a full queue; returns retries. */
static uint64_t send_burst(can_sock *s, uint32_t seq, unsigned n)
{
	uint64_t retries = 0;
	for (unsigned i = 0; i < n; i++) {
		can_msg f = {.id = 0x7A5, .len = 8};
		uint32_t v = seq + i;
		memcpy(f.data, &v, sizeof v);
		memcpy(f.data + 4, &v, sizeof v);
		int rc = can_sock_send(s, &f);
		while (can_sock_flush(s) > 0 || rc < 0) {
			struct timespec ts = {0, 20000};
			nanosleep(&ts, NULL);
			retries++;
			rc = 0;
			if (!s->link_up)
				return retries;
		}
	}
	return retries;
}

int cmd_bench_vcan(int argc, char **argv)
{
	if (has_flag(argc, argv, "--help") || argc < 2 || argv[1][0] == '-') {
		fputs(vcan_help, argc < 2 ? stderr : stdout);
		return has_flag(argc, argv, "--help") ? HIL_EXIT_OK : HIL_EXIT_BADINPUT;
	}
	const char *iface = argv[1];
	const char *sv = opt_value(argc, argv, "--seconds"), *rv = opt_value(argc, argv, "--rate");
	double seconds = sv ? strtod(sv, NULL) : 10.0, rate = rv ? strtod(rv, NULL) : 20000.0;
	if (!(seconds > 0) || !(rate > 0) || rate > 1e7) {
		fprintf(stderr, "%s: --seconds and --rate must be positive\n", argv[0]);
		return HIL_EXIT_BADINPUT;
	}
	static rx_ctx rx;
	can_sock tx;
	memset(&rx, 0, sizeof rx);
	uint64_t total = (uint64_t)llround(seconds * rate);
	rx.seen_n = total;
	rx.seen = calloc(total + 1, 1);
	int rc = open_bench(&rx.sock, iface, CAN_TX_DROP);
	if (!rc)
		rc = open_bench(&tx, iface, CAN_TX_QUEUE);
	if (rc || !rx.seen) {
		fprintf(stderr, "%s: cannot open %s: %s\n", argv[0], iface, strerror(rc ? -rc : ENOMEM));
		free(rx.seen);
		return HIL_EXIT_RUNTIME;
	}
	pthread_t th;
	pthread_create(&th, NULL, rx_thread, &rx);
	uint64_t sent = 0, retries = 0;
	int64_t t0 = mono_ns(), period = 1000000;
	for (int64_t k = 1; sent < total; k++) {
		/* what is due by now, not by the k-th wake-up: a late wake-up catches up */
		uint64_t due = (uint64_t)llround(rate * (double)(mono_ns() - t0) * 1e-9);
		if (due > total)
			due = total;
		retries += send_burst(&tx, (uint32_t)sent, (unsigned)(due - sent));
		sent = due;
		int64_t next = t0 + k * period;
		struct timespec ts = {.tv_sec = next / 1000000000, .tv_nsec = next % 1000000000};
		while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
			;
	}
	double dt = (double)(mono_ns() - t0) * 1e-9;
	atomic_store(&rx.done, 1);
	pthread_join(th, NULL);
	uint64_t lost = 0;
	for (uint64_t i = 0; i < total; i++)
		lost += !rx.seen[i];
	if (has_flag(argc, argv, "--json"))
		printf("{\"iface\":\"%s\",\"seconds\":%.3f,\"rate_target\":%.0f,\"rate\":%.0f,\"sent\":%llu,"
		       "\"received\":%llu,\"lost\":%llu,\"out_of_order\":%llu,\"tx_full\":%llu,"
		       "\"kernel_rx_drops\":%llu}\n", iface, dt, rate, (double)tx.st.tx_frames / dt,
		       (unsigned long long)tx.st.tx_frames, (unsigned long long)rx.received,
		       (unsigned long long)lost, (unsigned long long)rx.out_of_order,
		       (unsigned long long)tx.st.tx_enobufs, (unsigned long long)rx.sock.st.rx_dropped);
	else
		printf("vcan %s: %.0f frames/s for %.2f s: sent %llu, received %llu, lost %llu, out of "
		       "order %llu, tx queue full %llu times (retried), kernel rx drops %llu\n", iface,
		       (double)tx.st.tx_frames / dt, dt, (unsigned long long)tx.st.tx_frames,
		       (unsigned long long)rx.received, (unsigned long long)lost,
		       (unsigned long long)rx.out_of_order, (unsigned long long)tx.st.tx_enobufs,
		       (unsigned long long)rx.sock.st.rx_dropped);
	can_sock_close(&tx);
	can_sock_close(&rx.sock);
	free(rx.seen);
	(void)retries;
	return lost ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
