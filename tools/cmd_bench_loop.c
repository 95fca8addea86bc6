/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_bench_loop.c - `hil bench loop`: the bridge's loop at its rate on the
 * host with the full workload (plant, codec, socket I/O, recording), its
 * wake-up latency beside cyclictest's over the same period, compute time
 * per tick, and the lockstep real-time factor of each plant.
 *
 * Hosts without CAN get the frames over a datagram socket pair: the same
 * can_sock calls and system calls as on a CAN interface, with a responder
 * thread in the controller's place that answers every PlantSync.
 */
#include "hil.h"
#include "hil_cmd.h"
#include "hil_dds.h"

#include <errno.h>
#include <sched.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static const char help[] =
	"usage: hil bench loop [--seconds S] [--configs A.yaml,B.yaml] [--no-cyclictest] [--dds]\n"
	"                      [--rounds N] [--isolate] [--json]\n"
	"\n"
	"Runs the bridge in realtime mode at its configured rate (1 kHz) for S\n"
	"seconds (default 30) on the first config (default configs/manta.yaml),\n"
	"with a responder thread answering each PlantSync with the command frames\n"
	"(over a socket pair: no CAN needed), while cyclictest -m -p80 -i1000 runs\n"
	"over the same period.  Prints wake-up latency p50, p99 and max of both,\n"
	"compute time per tick, and for each config (default manta and fish) the\n"
	"lockstep real-time factor: simulated over wall time, as fast as the\n"
	"responder allows.  Run as root for SCHED_FIFO and mlockall.\n"
	"\n"
	"  --dds   then run the realtime case in N rounds (--rounds, default 10) of\n"
	"          S/N seconds without and with DDS (state, IMU and joints published\n"
	"          at the loop's rate; the configuration in CYCLONEDDS_URI; `hil\n"
	"          monitor` subscribed), the order alternating\n"
	"          (ABBA), so a shared host's slow drifts fall on both alike; prints\n"
	"          both wake-up p99s pooled and their ratio, and the median and range\n"
	"          of the rounds' own ratios\n"
	"  --isolate  the loop alone on CPU 1, everything else (DDS threads, the\n"
	"          monitor, the responder) on CPU 0, as a real-time bench is set up\n";

typedef struct responder {
	int fd;
	const hil_config *c;
	atomic_int stop;
	uint64_t answered;
} responder;

/* Answer each PlantSync(N) with every command frame, Tick = N. */
static void answer(responder *r, can_sock *s, int64_t tick, uint8_t alive)
{
	const hil_config *c = r->c;
	double vals[CAN_MAX_SIGS];
	for (size_t i = 0; i < c->n_rx; i++) {
		const hil_rx_msg *m = &c->rx[i];
		for (size_t k = 0; k < m->msg->n_sigs; k++) {
			const can_sigdef *sg = &m->msg->sigs[k];
			vals[k] = can_sig_in_range(sg, 1.0) ? 1.0 : sg->min;
		}
		for (size_t k = 0; k < m->n; k++)
			vals[m->b[k].sig] = 0.25 * m->msg->sigs[m->b[k].sig].max * sin((double)tick * 1e-3);
		if (m->alive_sig >= 0)
			vals[m->alive_sig] = alive & 15;
		if (m->tick_sig >= 0)
			vals[m->tick_sig] = (double)(tick & 0xffffffff);
		can_msg f;
		if (can_msg_encode(m->msg, vals, CAN_RANGE_CLAMP, &f, NULL) >= 0)
			can_sock_send(s, &f);
	}
	r->answered++;
}

static void *responder_thread(void *arg)
{
	responder *r = arg;
	can_sock s;
	memset(&s, 0, sizeof s);
	s.fd = r->fd;
	s.link_up = 1;
	can_sock_opts_default(&s.opts);
	s.opts.tx_policy = CAN_TX_QUEUE;
	const can_msgdef *sync = r->c->sync_msg;
	const can_sigdef *ts = &sync->sigs[r->c->sync_tick_sig];
	uint8_t alive = 0;
	while (!atomic_load(&r->stop)) {
		if (can_sock_wait(&s, 50) <= 0)
			continue;
		can_msg f;
		while (can_sock_recv(&s, &f) == 1) {
			uint64_t raw;
			if (f.id != sync->id || can_sig_get_raw(ts, f.data, f.len, &raw))
				continue;
			answer(r, &s, (int64_t)can_sig_raw_to_phys(ts, raw), alive++);
		}
		can_sock_flush(&s);
	}
	return NULL;
}

typedef struct bench_run {
	hil_stats st;
	double wall_s;
	uint64_t answered;
	uint64_t dds_published, dds_dropped;
	long long dds_received;
	int rc;
} bench_run;

static int64_t mono(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int run_once(const char *cfg, hil_mode mode, double seconds, int dds, int isolate,
		    bench_run *out)
{
	static hil_config c;
	hil_cdiag d;
	if (hil_config_load(cfg, &c, &d)) {
		fprintf(stderr, "%s:%d:%d: error: %s\n", d.file, d.line, d.col, d.msg);
		return -EINVAL;
	}
	int sv[2];
	if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv)) {
		hil_config_free(&c);
		return -errno;
	}
	int big = 1 << 20;
	setsockopt(sv[0], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	cpu_set_t saved;
	CPU_ZERO(&saved);
	sched_getaffinity(0, sizeof saved, &saved);
	if (isolate) {
		/* as a real bench would: DDS (its threads inherit this), the
		 * monitor and the responder on CPU 0, the loop alone on CPU 1 */
		cpu_set_t set;
		CPU_ZERO(&set);
		CPU_SET(0, &set);
		sched_setaffinity(0, sizeof set, &set);
		c.cpu = 1;
	}
	static responder r;
	memset(&r, 0, sizeof r);
	r.fd = sv[1];
	r.c = &c;
	pthread_t th;
	pthread_create(&th, NULL, responder_thread, &r);
	char dir[] = "/tmp/hil-bench-XXXXXX";
	if (!mkdtemp(dir)) {
		hil_config_free(&c);
		return -errno;
	}
	hil_run_opts o = {.out_dir = dir, .duration_s = seconds, .mode_set = 1, .mode = mode,
			  .bus_fd = sv[0], .quiet = 1};
	hil_dds *pub = NULL;
	FILE *mon = NULL;
	if (dds) {
		/* the loop's rate on every high-rate topic: DDS at 1 kHz */
		hil_dds_opts dopt = {.robot = c.robot, .domain = -1, .out = c.ops->out, .n_out = c.ops->n_out,
				     .state_hz = c.rate_hz, .imu_hz = c.rate_hz, .joints_hz = c.rate_hz};
		if (hil_dds_start(&pub, &dopt) == 0) {
			o.sink = hil_dds_sink(pub);
			char self[400] = "", cmd[600];
			ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
			self[n > 0 ? n : 0] = 0;
			snprintf(cmd, sizeof cmd, "%s'%s' monitor --robot %s --json --quiet --duration %d",
				 isolate ? "taskset -c 0 " : "", self,
				 c.robot, (int)seconds + 4);
			mon = popen(cmd, "r");
			sleep(2); /* discovery */
		}
	}
	int64_t t0 = mono();
	out->rc = hil_run(&c, &o, &out->st);
	out->wall_s = (double)(mono() - t0) * 1e-9;
	if (pub) {
		hil_dds_report rep;
		hil_dds_stop(pub, &rep);
		out->dds_published = rep.published[HIL_DDS_STATE];
		out->dds_dropped = rep.dropped;
	}
	out->dds_received = -1;
	if (mon) {
		char line[1024];
		while (fgets(line, sizeof line, mon)) {
			const char *sm = strstr(line, "\"summary\":\"state\"");
			const char *n = sm ? strstr(line, "\"received\":") : NULL;
			if (n)
				out->dds_received = strtoll(n + 11, NULL, 10);
		}
		pclose(mon);
	}
	atomic_store(&r.stop, 1);
	pthread_join(th, NULL);
	out->answered = r.answered;
	close(sv[0]);
	close(sv[1]);
	sched_setaffinity(0, sizeof saved, &saved);   /* the next run starts as this one did */
	char cmd[128];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "hil bench loop: could not remove %s\n", dir);
	hil_config_free(&c);
	return out->rc;
}

/* cyclictest over the same period, in the background; its summary parsed. */
typedef struct cyc {
	FILE *p;
	double min_us, avg_us, max_us;
	int ok;
} cyc;

static void cyc_start(cyc *c, double seconds)
{
	char cmd[160];
	snprintf(cmd, sizeof cmd, "cyclictest -m -p80 -i1000 -D%d -q -h 2000 2>/dev/null", (int)ceil(seconds));
	memset(c, 0, sizeof *c);
	c->p = popen(cmd, "r");
}

static void cyc_finish(cyc *c, double *p50, double *p99)
{
	char line[512];
	uint64_t hist[2001] = {0}, n = 0;
	*p50 = *p99 = NAN;
	if (!c->p)
		return;
	while (fgets(line, sizeof line, c->p)) {
		unsigned us;
		unsigned long long cnt;
		if (sscanf(line, "%u %llu", &us, &cnt) == 2 && us <= 2000) {
			hist[us] += cnt;
			n += cnt;
		}
		char *m = strstr(line, "Max Latencies:");
		if (m)
			c->max_us = strtod(m + 14, NULL), c->ok = 1;
	}
	pclose(c->p);
	uint64_t acc = 0;
	for (unsigned i = 0; i <= 2000 && n; i++) {
		acc += hist[i];
		if (isnan(*p50) && acc * 2 >= n)
			*p50 = i;
		if (isnan(*p99) && acc * 100 >= n * 99)
			*p99 = i;
	}
}

static void histo_merge(hil_histo *to, const hil_histo *from)
{
	to->n += from->n;
	to->over += from->over;
	to->sum_ns += from->sum_ns;
	if (from->max_ns > to->max_ns)
		to->max_ns = from->max_ns;
	for (int i = 0; i < HIL_LAT_BUCKETS; i++)
		to->b[i] += from->b[i];
}

int cmd_bench_loop(int argc, char **argv)
{
	double seconds = 30;
	const char *configs = "configs/manta.yaml,configs/fish.yaml";
	int use_cyc = 1, json = 0, dds = 0, isolate = 0, rounds = 10;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
			fputs(help, stdout);
			return HIL_EXIT_OK;
		} else if (!strcmp(argv[i], "--seconds") && i + 1 < argc) {
			seconds = strtod(argv[++i], NULL);
		} else if (!strcmp(argv[i], "--configs") && i + 1 < argc) {
			configs = argv[++i];
		} else if (!strcmp(argv[i], "--no-cyclictest")) {
			use_cyc = 0;
		} else if (!strcmp(argv[i], "--json")) {
			json = 1;
		} else if (!strcmp(argv[i], "--dds")) {
			dds = 1;
		} else if (!strcmp(argv[i], "--isolate")) {
			isolate = 1;
		} else if (!strcmp(argv[i], "--rounds") && i + 1 < argc) {
			double v;
			if (hil_cmd_num(argv[++i], 1, 1000, &v) || v != floor(v)) {
				fprintf(stderr, "%s: --rounds '%s': expected a whole number from 1 to 1000\n", argv[0],
					argv[i]);
				return HIL_EXIT_BADINPUT;
			}
			rounds = (int)v;
		} else {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], argv[i], help);
			return HIL_EXIT_BADINPUT;
		}
	}
	char list[512], *save = NULL;
	snprintf(list, sizeof list, "%s", configs);
	char *first = strtok_r(list, ",", &save);
	static bench_run rt;
	cyc cy;
	if (use_cyc)
		cyc_start(&cy, seconds);
	if (run_once(first, HIL_REALTIME, seconds, 0, isolate, &rt))
		return HIL_EXIT_RUNTIME;
	double cp50 = NAN, cp99 = NAN;
	if (use_cyc)
		cyc_finish(&cy, &cp50, &cp99);
	const hil_stats *s = &rt.st;
	double w50 = hil_histo_pct(&s->wake, 0.5) / 1e3, w99 = hil_histo_pct(&s->wake, 0.99) / 1e3;
	double wmax = s->wake.max_ns / 1e3, c99 = hil_histo_pct(&s->compute, 0.99) / 1e3;
	if (json)
		printf("{\"config\":\"%s\",\"seconds\":%.1f,\"ticks\":%llu,\"wake_p50_us\":%.1f,"
		       "\"wake_p99_us\":%.1f,\"wake_max_us\":%.1f,\"compute_p99_us\":%.1f,\"overruns\":%llu,"
		       "\"cyclictest_p50_us\":%.0f,\"cyclictest_p99_us\":%.0f,\"cyclictest_max_us\":%.0f",
		       first, seconds, (unsigned long long)s->ticks, w50, w99, wmax, c99,
		       (unsigned long long)s->overruns, cp50, cp99, use_cyc && cy.ok ? cy.max_us : NAN);
	else
		printf("realtime %s, %.0f s at 1 kHz: wake-up p50 %.1f us, p99 %.1f us, max %.1f us; "
		       "compute p99 %.1f us; overruns %llu; responder answered %llu syncs\n"
		       "cyclictest -m -p80 -i1000, same period: p50 %.0f us, p99 %.0f us, max %.0f us\n",
		       first, seconds, w50, w99, wmax, c99, (unsigned long long)s->overruns,
		       (unsigned long long)rt.answered, cp50, cp99, use_cyc && cy.ok ? cy.max_us : NAN);
	if (dds) {
		/* without and with DDS in alternating rounds, so that the machine's
		 * slow drifts (a shared VM's) fall on both alike */
		static bench_run r0, r1;
		static hil_histo h0, h1;
		uint64_t pub = 0, drop = 0;
		long long recv = 0;
		double ratio[1000];
		double per = seconds / rounds;
		for (int round = 0; round < rounds; round++) {
			int with_first = (round % 4 == 1 || round % 4 == 2);   /* A B B A ... */
			for (int k = 0; k < 2; k++) {
				int with = k ? !with_first : with_first;
				if (run_once(first, HIL_REALTIME, per, with, isolate, with ? &r1 : &r0))
					return HIL_EXIT_RUNTIME;
			}
			histo_merge(&h0, &r0.st.wake);
			histo_merge(&h1, &r1.st.wake);
			ratio[round] = (double)hil_histo_pct(&r1.st.wake, 0.99) / (double)hil_histo_pct(&r0.st.wake, 0.99);
			pub += r1.dds_published;
			drop += r1.dds_dropped;
			recv += r1.dds_received;
			if (!json)
				fprintf(stderr, "hil bench loop: round %d of %d: wake-up p99 %.1f us without, %.1f us with "
					"DDS (%.2f)\n", round + 1, rounds, hil_histo_pct(&r0.st.wake, 0.99) / 1e3,
					hil_histo_pct(&r1.st.wake, 0.99) / 1e3, ratio[round]);
		}
		for (int a = 1; a < rounds; a++)   /* sort the rounds' ratios */
			for (int b = a; b > 0 && ratio[b] < ratio[b - 1]; b--) {
				double t = ratio[b];
				ratio[b] = ratio[b - 1], ratio[b - 1] = t;
			}
		double med = rounds % 2 ? ratio[rounds / 2] : 0.5 * (ratio[rounds / 2 - 1] + ratio[rounds / 2]);
		double a99 = hil_histo_pct(&h0, 0.99) / 1e3, d99 = hil_histo_pct(&h1, 0.99) / 1e3;
		if (json)
			printf(",\"dds\":{\"rounds\":%d,\"wake_p99_without_us\":%.1f,\"wake_p99_with_us\":%.1f,"
			       "\"ratio\":%.3f,\"round_ratio_median\":%.3f,\"round_ratio_min\":%.3f,"
			       "\"round_ratio_max\":%.3f,\"published\":%llu,\"received\":%lld,\"dropped\":%llu}",
			       rounds, a99, d99, d99 / a99, med, ratio[0], ratio[rounds - 1],
			       (unsigned long long)pub, recv, (unsigned long long)drop);
		else
			printf("realtime, %d alternating rounds of %.1f s without and with DDS (hil monitor "
			       "subscribed): wake-up p50 %.1f / %.1f us, p99 %.1f / %.1f us (ratio %.3f; the rounds' "
			       "own ratios: median %.3f, %.2f-%.2f), max %.1f / %.1f us; state samples published "
			       "%llu, received %lld, ring drops %llu\n",
			       rounds, per, hil_histo_pct(&h0, 0.5) / 1e3, hil_histo_pct(&h1, 0.5) / 1e3, a99, d99,
			       d99 / a99, med, ratio[0], ratio[rounds - 1], h0.max_ns / 1e3, h1.max_ns / 1e3,
			       (unsigned long long)pub, recv, (unsigned long long)drop);
	}
	int n = 0;
	for (char *cfg = first; cfg; cfg = strtok_r(NULL, ",", &save), n++) {
		static bench_run ls;
		if (run_once(cfg, HIL_LOCKSTEP, 10, 0, 0, &ls))
			return HIL_EXIT_RUNTIME;
		double rtf = (double)ls.st.ticks / 1000.0 / ls.wall_s;
		if (json)
			printf(",\"lockstep_%d\":{\"config\":\"%s\",\"rtf\":%.1f,\"timeouts\":%llu}", n, cfg, rtf,
			       (unsigned long long)ls.st.lockstep_timeouts);
		else
			printf("lockstep %s: 10 s simulated in %.2f s wall = %.1fx real time (%llu timeouts)\n", cfg,
			       ls.wall_s, rtf, (unsigned long long)ls.st.lockstep_timeouts);
	}
	if (json)
		printf("}\n");
	return HIL_EXIT_OK;
}
