/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_bench_can.c - benchmarks of the CAN layer that print figures:
 *   hil bench codec  - encode+decode rate over a catalog's messages;
 *   hil bench vcan   - sustained paced send/receive on one interface, each
 *                      frame numbered so that every loss is seen;
 *   hil bench calls  - what the bus's system calls cost, one at a time: an
 *                      empty receive, a poll, frames sent and received, a
 *                      round trip between two threads (lockstep's unit).
 */
#include "can.h"
#include "hil_cmd.h"

#include <errno.h>
#include <sys/socket.h>
#include <unistd.h>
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

/* ---------------------------------------------------------------- calls */

static const char calls_help[] =
	"usage: hil bench calls [--iface IF] [--n N] [--spin-us U] [--json]\n"
	"\n"
	"What the bus costs a tick, one call at a time, through the same can_sock\n"
	"calls the bridge makes: on a socket pair of the bridge's kind (SOCK_SEQPACKET,\n"
	"as `hil test` and `hil bench loop` give a board; no CAN needed), or with\n"
	"--iface IF on a CAN interface (two sockets on it; vcan0 in the sandbox).\n"
	"Each figure is the median of 5 rounds of N calls (default 20000), in us:\n"
	"  recv, empty    a receive with nothing waiting (the bridge's every tick)\n"
	"  poll(0)        a readiness check that does not sleep (a spin's step)\n"
	"  send+recv K    K frames sent in one call and received, per frame (K 1, 3, 8)\n"
	"  round trip     one frame to a second thread and one back, the sender\n"
	"                 sleeping in poll for the answer, and polling for up to\n"
	"                 --spin-us first (default 50: loop.lockstep_spin_us), as a\n"
	"                 lockstep sync and its answer are\n"
	"A lockstep tick of a config costs at least its plant step, its frames\n"
	"(send+recv each), and a round trip a sync period on top.\n";

typedef struct echo_ctx {
	can_sock s;
	atomic_long spin_ns;   /* the echo's own polling before it sleeps */
	atomic_int stop;
} echo_ctx;

static void *echo_thread(void *arg)
{
	echo_ctx *e = arg;
	can_msg f;
	while (!atomic_load(&e->stop)) {
		if (can_sock_wait_spin(&e->s, 50, atomic_load(&e->spin_ns)) <= 0)
			continue;
		while (can_sock_recv(&e->s, &f) == 1)
			can_sock_send(&e->s, &f);
	}
	return NULL;
}

static int cmp_d(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static void pair_sock(can_sock *s, int fd)
{
	memset(s, 0, sizeof *s);
	s->fd = fd;
	s->link_up = 1;
	snprintf(s->ifname, sizeof s->ifname, "pair");
	can_sock_opts_default(&s->opts);
	s->opts.tx_policy = CAN_TX_QUEUE;
}

enum { C_RECV, C_POLL, C_SR1, C_SR3, C_SR8, C_RT_SLEEP, C_RT_SPIN, C_N };

/* One round of n calls of kind k: us a call (a frame for send+recv). */
static double calls_round(int k, can_sock *a, can_sock *b, echo_ctx *e, long spin_ns, int n,
			  uint64_t *lost)
{
	can_msg f[8], g;
	int rc[8];
	for (int i = 0; i < 8; i++)
		f[i] = (can_msg){.id = 0x7A5, .len = 8};
	int per = k == C_SR3 ? 3 : k == C_SR8 ? 8 : 1;
	int64_t t0 = mono_ns();
	for (int i = 0; i < n; i++) {
		switch (k) {
		case C_RECV:
			can_sock_recv(b, &g);
			break;
		case C_POLL:
			can_sock_wait(b, 0);
			break;
		case C_SR1:
		case C_SR3:
		case C_SR8:
			memcpy(f[0].data, &i, sizeof i);
			can_sock_send_many(a, f, (size_t)per, rc);
			{
				int got = 0;
				for (int tries = 0; got < per && tries < 100000; tries++)
					got += can_sock_recv(b, &g) == 1;
				*lost += (uint64_t)(per - got);
			}
			break;
		default: /* a round trip through the echo thread */
			memcpy(f[0].data, &i, sizeof i);
			can_sock_send(a, &f[0]);
			for (;;) {
				if (can_sock_recv(a, &g) == 1)
					break;
				if (can_sock_wait_spin(a, 1000, k == C_RT_SPIN ? spin_ns : 0) <= 0) {
					(*lost)++;   /* no answer within a second */
					break;
				}
			}
			break;
		}
	}
	(void)e;
	return (double)(mono_ns() - t0) * 1e-3 / n / per;
}

int cmd_bench_calls(int argc, char **argv)
{
	if (has_flag(argc, argv, "--help")) {
		fputs(calls_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		int val = !strcmp(a, "--iface") || !strcmp(a, "--n") || !strcmp(a, "--spin-us");
		if (val && i + 1 < argc) {
			i++;
			continue;
		}
		if (!strcmp(a, "--json"))
			continue;
		fprintf(stderr, "%s: %s: %s (see --help)\n", argv[0], a,
			val ? "needs a value" : "unknown option");
		return HIL_EXIT_BADINPUT;
	}
	const char *iface = opt_value(argc, argv, "--iface");
	const char *nv = opt_value(argc, argv, "--n"), *sv = opt_value(argc, argv, "--spin-us");
	char *end = NULL;
	long n = nv ? strtol(nv, &end, 10) : 20000;
	if (nv && (*end || n < 100 || n > 100000000)) {
		fprintf(stderr, "%s: --n %s: a whole number of calls from 100 to 100000000\n", argv[0], nv);
		return HIL_EXIT_BADINPUT;
	}
	double spin_us = sv ? strtod(sv, &end) : 50;
	if (sv && (*end || !(spin_us >= 0 && spin_us <= 100000))) {
		fprintf(stderr, "%s: --spin-us %s: from 0 to 100000 us\n", argv[0], sv);
		return HIL_EXIT_BADINPUT;
	}
	long spin_ns = (long)(spin_us * 1e3);
	/* a: the sender (the bridge's side); b: its peer for the one-thread
	 * figures; the echo thread answers a's frames for the round trips */
	static can_sock a, b;
	static echo_ctx e;
	memset(&e, 0, sizeof e);
	int rc = 0;
	if (iface) {
		rc = open_bench(&a, iface, CAN_TX_QUEUE);
		if (!rc)
			rc = open_bench(&b, iface, CAN_TX_QUEUE);
		if (rc) {
			fprintf(stderr, "%s: cannot open %s: %s\n", argv[0], iface, strerror(-rc));
			return HIL_EXIT_RUNTIME;
		}
	} else {
		int sv2[2];
		if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv2)) {
			fprintf(stderr, "%s: socketpair: %s\n", argv[0], strerror(errno));
			return HIL_EXIT_RUNTIME;
		}
		pair_sock(&a, sv2[0]);
		pair_sock(&b, sv2[1]);
	}
	static const char *names[C_N] = {"recv, empty", "poll(0)", "send+recv 1", "send+recv 3",
					 "send+recv 8", "round trip, sleeping", "round trip, polling first"};
	double med[C_N], lo[C_N], hi[C_N];
	pthread_t th;
	int echo = 0;
	uint64_t lost = 0;   /* frames sent and never received: the figures are void */
	for (int k = 0; k < C_N; k++) {
		if (k == C_RT_SLEEP) {   /* from here b belongs to the echo thread */
			e.s = b;
			pthread_create(&th, NULL, echo_thread, &e);
			echo = 1;
		}
		atomic_store(&e.spin_ns, k == C_RT_SPIN ? spin_ns : 0);   /* both sides alike */
		double r[5];
		int nk = k >= C_RT_SLEEP ? (int)(n / 4 > 100 ? n / 4 : 100) : (int)n;
		for (int j = 0; j < 5; j++)
			r[j] = calls_round(k, &a, &b, &e, spin_ns, nk, &lost);
		qsort(r, 5, sizeof r[0], cmp_d);
		med[k] = r[2], lo[k] = r[0], hi[k] = r[4];
	}
	if (echo) {
		atomic_store(&e.stop, 1);
		pthread_join(th, NULL);
	}
	const char *bus = iface ? iface : "socket pair";
	if (has_flag(argc, argv, "--json")) {
		printf("{\"bus\":\"%s\",\"n\":%ld,\"spin_us\":%g", bus, n, spin_us);
		static const char *keys[C_N] = {"recv_empty_us", "poll0_us", "send_recv_1_us", "send_recv_3_us",
						"send_recv_8_us", "round_trip_sleep_us", "round_trip_spin_us"};
		for (int k = 0; k < C_N; k++)
			printf(",\"%s\":%.3f", keys[k], med[k]);
		printf("}\n");
	} else {
		printf("bus calls on %s, the median of 5 rounds (min-max), us:\n", bus);
		for (int k = 0; k < C_N; k++)
			printf("  %-28s %8.3f  (%.3f-%.3f)%s\n", names[k], med[k], lo[k], hi[k],
			       k >= C_SR1 && k <= C_SR8 ? "  a frame" : "");
		printf("(round trip, polling first: up to %g us on each side)\n", spin_us);
	}
	if (lost)
		fprintf(stderr, "%s: %llu frames sent were never received: the figures above do not hold\n",
			argv[0], (unsigned long long)lost);
	if (iface) {
		can_sock_close(&a);
		if (!echo)
			can_sock_close(&b);
		else
			can_sock_close(&e.s);
	} else {
		close(a.fd);
		close(echo ? e.s.fd : b.fd);
	}
	return lost ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
}
