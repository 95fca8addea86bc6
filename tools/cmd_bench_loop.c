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
#include <limits.h>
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
	"usage: hil bench loop [--seconds S] [--rate HZ] [--rounds N] [--configs A.yaml,B.yaml]\n"
	"                      [--spin-us US] [--board-polls] [--no-cyclictest] [--dds]\n"
	"                      [--isolate] [--json]\n"
	"\n"
	"Runs the bridge in realtime mode on the first config (default\n"
	"configs/manta.yaml) at its loop rate, or at --rate HZ (a copy of the config\n"
	"with that loop.rate_hz: 1000, 10000), with a responder thread answering\n"
	"each PlantSync with the command frames (over a socket pair: no CAN needed),\n"
	"and cyclictest -m -p80 at the same interval, each alone, in N alternating\n"
	"rounds (--rounds, default 10: bridge, cyclictest, cyclictest, bridge, ...) of\n"
	"S/N seconds (S default 30): run together, both SCHED_FIFO on the same cores,\n"
	"each would disturb the other.  Prints both wake-up latency distributions\n"
	"pooled (p50, p99, max), their p99 ratio and the median and range of the\n"
	"rounds' own ratios, the compute time per tick (p99, and as a share of the\n"
	"tick), every figure labelled with the rate it ran at; then for each config\n"
	"(default manta and fish) the lockstep real-time factor: simulated over wall\n"
	"time, as fast as the responder allows.  --json: one JSON object (null where\n"
	"a figure is missing, e.g. without cyclictest; guest_halt_poll_ns, a KVM\n"
	"guest's halt polling, null elsewhere).  Run as root for SCHED_FIFO\n"
	"and mlockall.\n"
	"\n"
	"  --dds   then run the realtime case in N rounds (--rounds, default 10) of\n"
	"          S/N seconds without and with DDS (state, IMU and joints published\n"
	"          at the loop's rate; the configuration in CYCLONEDDS_URI; `hil\n"
	"          monitor` subscribed), the order alternating\n"
	"          (ABBA), so a shared host's slow drifts fall on both alike; prints\n"
	"          both wake-up p99s pooled and their ratio, and the median and range\n"
	"          of the rounds' own ratios\n"
	"  --spin-us US  the realtime case with loop.wake_spin_us at US (a copy of\n"
	"          the config): the bridge sleeps to US before each tick and spins\n"
	"          the rest, so a wake-up costs only the sleep's lateness past US,\n"
	"          at the price of US of CPU a tick (wake_spin_us in the JSON)\n"
	"  --board-polls  the responder polls its socket in the realtime case\n"
	"          instead of sleeping on it: each frame the loop sends to a\n"
	"          sleeping thread of this machine wakes it, and a KVM guest pays\n"
	"          for that wake-up (an IPI) in the loop's own time, which a board\n"
	"          on its own machine never costs it (board_polls in the JSON)\n"
	"  --isolate  the loop alone on CPU 1, everything else (DDS threads, the\n"
	"          recorder, the monitor, the responder) on CPU 0, as a real-time\n"
	"          bench is set up; cyclictest then runs on CPU 1 too (-a 1)\n";

/* The guest's halt polling where the idle driver is cpuidle-haltpoll (a
 * KVM guest): ns, or -1 where there is none. */
static long halt_poll_ns(void)
{
	char drv[32] = "";
	long ns = -1;
	FILE *f = fopen("/sys/devices/system/cpu/cpuidle/current_driver", "r");
	if (f) {
		if (!fgets(drv, sizeof drv, f))
			drv[0] = 0;
		fclose(f);
	}
	if (strncmp(drv, "haltpoll", 8))
		return -1;
	f = fopen("/sys/module/haltpoll/parameters/guest_halt_poll_ns", "r");
	if (f) {
		if (fscanf(f, "%ld", &ns) != 1)
			ns = -1;
		fclose(f);
	}
	return ns;
}

typedef struct responder {
	int fd;
	const hil_config *c;
	atomic_int stop;
	int polls;               /* poll the socket instead of sleeping on it */
	uint64_t answered;
} responder;

static int g_board_polls;   /* --board-polls */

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
		if (can_sock_wait(&s, r->polls ? 0 : 50) <= 0) {
#if defined(__x86_64__) || defined(__i386__)
			if (r->polls)
				__builtin_ia32_pause();
#endif
			continue;
		}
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
	r.polls = g_board_polls && mode == HIL_REALTIME;
	pthread_t th;
	/* a polling board runs as an ordinary thread (not the FIFO priority the
	 * caller may have taken from an earlier run): it takes a CPU, not the
	 * other threads' turns on it */
	pthread_attr_t ta;
	pthread_attr_init(&ta);
	if (r.polls) {
		struct sched_param sp0 = {.sched_priority = 0};
		pthread_attr_setinheritsched(&ta, PTHREAD_EXPLICIT_SCHED);
		pthread_attr_setschedpolicy(&ta, SCHED_OTHER);
		pthread_attr_setschedparam(&ta, &sp0);
	}
	pthread_create(&th, &ta, responder_thread, &r);
	pthread_attr_destroy(&ta);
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

static void cyc_start(cyc *c, double seconds, double rate_hz, int isolate)
{
	char cmd[200];
	/* isolated, on the loop's own CPU: the same core the bridge had */
	snprintf(cmd, sizeof cmd, "cyclictest -m -p80 -i%d -D%d -q -h 2000%s 2>/dev/null",
		 (int)lround(1e6 / rate_hz), (int)ceil(seconds), isolate ? " -a 1" : "");
	memset(c, 0, sizeof *c);
	c->p = popen(cmd, "r");
}

/* Its percentiles; its histogram added to pool[2001] when given. */
static void cyc_finish_h(cyc *c, double *p50, double *p99, uint64_t *pool)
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
	for (unsigned i = 0; pool && i <= 2000; i++)
		pool[i] += hist[i];
	for (unsigned i = 0; i <= 2000 && n; i++) {
		acc += hist[i];
		if (isnan(*p50) && acc * 2 >= n)
			*p50 = i;
		if (isnan(*p99) && acc * 100 >= n * 99)
			*p99 = i;
	}
}

/* p of a histogram of 1 us buckets */
static double hist_pct(const uint64_t *h, size_t nb, double p)
{
	uint64_t n = 0, acc = 0;
	for (size_t i = 0; i < nb; i++)
		n += h[i];
	for (size_t i = 0; i < nb && n; i++) {
		acc += h[i];
		if ((double)acc >= p * (double)n)
			return (double)i;
	}
	return NAN;
}

/* A number for JSON: null when there is none. */
static void jnum(double v, const char *fmt)
{
	if (isfinite(v))
		printf(fmt, v);
	else
		printf("null");
}

/* The config at another loop rate: a copy with loop.rate_hz replaced (and
 * loop.wake_spin_us, spin_us >= 0) and its catalog's path made absolute, in
 * dir. */
static int config_at_rate(const char *cfg, double hz, double spin_us, const char *dir, char *out, size_t n)
{
	FILE *in = fopen(cfg, "r");
	if (!in)
		return -errno;
	char src[4096];
	if (!realpath(cfg, src)) {
		fclose(in);
		return -errno;
	}
	char *sl = strrchr(src, '/');
	if (sl)
		*sl = 0;
	snprintf(out, n, "%s/at_rate.yaml", dir);
	FILE *o = fopen(out, "w");
	if (!o) {
		fclose(in);
		return -errno;
	}
	char line[1024], path[900];
	int seen = 0;
	while (fgets(line, sizeof line, in)) {
		if (sscanf(line, "  dbc: %899s", path) == 1 && path[0] != '/') {
			fprintf(o, "  dbc: %s/%s\n", src, path);
		} else if (!strncmp(line, "  rate_hz:", 10)) {
			fprintf(o, "  rate_hz: %g\n", hz);
			if (spin_us >= 0)
				fprintf(o, "  wake_spin_us: %g\n", spin_us);
			seen = 1;
		} else if (spin_us >= 0 && !strncmp(line, "  wake_spin_us:", 15)) {
			continue;   /* given above */
		} else {
			fputs(line, o);
		}
	}
	fclose(in);
	if (fclose(o))
		return -EIO;
	return seen ? 0 : -ENOENT;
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
	double rate = 0, spin = -1;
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
		} else if (!strcmp(argv[i], "--rate") && i + 1 < argc) {
			if (hil_cmd_num(argv[++i], 10, 20000, &rate)) {
				fprintf(stderr, "%s: --rate '%s': a loop rate in Hz, 10..20000\n", argv[0], argv[i]);
				return HIL_EXIT_BADINPUT;
			}
		} else if (!strcmp(argv[i], "--board-polls")) {
			g_board_polls = 1;
		} else if (!strcmp(argv[i], "--spin-us") && i + 1 < argc) {
			if (hil_cmd_num(argv[++i], 0, 100000, &spin)) {
				fprintf(stderr, "%s: --spin-us '%s': microseconds, 0..100000, less than the tick\n", argv[0],
					argv[i]);
				return HIL_EXIT_BADINPUT;
			}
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
	/* at another rate: a copy of the config with its loop.rate_hz */
	char tmpd[] = "/tmp/hil-bench-cfg-XXXXXX", cfg_rate[PATH_MAX];
	const char *rcfg = first;
	double hz = rate, spun = 0;
	{
		static hil_config c0;
		hil_cdiag d0;
		if (hil_config_load(first, &c0, &d0)) {
			fprintf(stderr, "%s:%d:%d: error: %s\n", d0.file, d0.line, d0.col, d0.msg);
			return HIL_EXIT_BADINPUT;
		}
		if (!(rate > 0))
			hz = c0.rate_hz;
		spun = c0.wake_spin_us;
		hil_config_free(&c0);
	}
	if (spin >= 0 && spin >= 1e6 / hz) {
		fprintf(stderr, "%s: --spin-us %g: not less than the tick (%g us at %g Hz)\n", argv[0], spin, 1e6 / hz, hz);
		return HIL_EXIT_BADINPUT;
	}
	if (rate > 0 || spin >= 0) {
		int rc2 = mkdtemp(tmpd) ? config_at_rate(first, hz, spin, tmpd, cfg_rate, sizeof cfg_rate) : -errno;
		if (rc2) {
			fprintf(stderr, "%s: --rate/--spin-us: cannot make %s at %g Hz (%s)\n", argv[0], first, hz,
				rc2 == -ENOENT ? "it has no loop.rate_hz line" : strerror(-rc2));
			return HIL_EXIT_RUNTIME;
		}
		rcfg = cfg_rate;
		if (spin >= 0)
			spun = spin;
	}
	/* The bridge and cyclictest each alone, in alternating rounds (bridge,
	 * cyclictest, cyclictest, bridge, ...): both SCHED_FIFO on the same
	 * cores would disturb each other, and a shared host's slow drifts fall
	 * on both alike.  Pooled p50/p99/max, and each round's own ratio. */
	static bench_run rr;
	static hil_histo wake, comp;
	memset(&wake, 0, sizeof wake);
	memset(&comp, 0, sizeof comp);
	static uint64_t cpool[2001];
	double cmax = 0, ratio[1000];
	int n_ratio = 0, cyc_ok = use_cyc;
	uint64_t ticks = 0, overruns = 0, answered = 0;
	double per = seconds / rounds;
	for (int round = 0; round < rounds; round++) {
		int cyc_first = round % 4 == 1 || round % 4 == 2;
		double b99 = NAN, c99r = NAN, c50r;
		for (int k = 0; k < 2; k++) {
			if ((k == 0) == !cyc_first) {
				if (run_once(rcfg, HIL_REALTIME, per, 0, isolate, &rr))
					return HIL_EXIT_RUNTIME;
				histo_merge(&wake, &rr.st.wake);
				histo_merge(&comp, &rr.st.compute);
				ticks += rr.st.ticks, overruns += rr.st.overruns, answered += rr.answered;
				b99 = hil_histo_pct(&rr.st.wake, 0.99) / 1e3;
			} else if (use_cyc) {
				cyc cy;
				cyc_start(&cy, per, hz, isolate);
				cyc_finish_h(&cy, &c50r, &c99r, cpool);
				if (!cy.ok)
					cyc_ok = 0;
				cmax = fmax(cmax, cy.max_us);
			}
		}
		if (isfinite(b99) && isfinite(c99r) && c99r > 0)
			ratio[n_ratio++] = b99 / c99r;
		if (!json)
			fprintf(stderr, "hil bench loop: round %d of %d at %g Hz: wake-up p99 %.1f us, cyclictest p99 %.0f "
				"us\n", round + 1, rounds, hz, b99, c99r);
	}
	for (int a = 1; a < n_ratio; a++)
		for (int b = a; b > 0 && ratio[b] < ratio[b - 1]; b--) {
			double t = ratio[b];
			ratio[b] = ratio[b - 1], ratio[b - 1] = t;
		}
	double med = !n_ratio ? NAN : n_ratio % 2 ? ratio[n_ratio / 2] : 0.5 * (ratio[n_ratio / 2 - 1] + ratio[n_ratio / 2]);
	double w50 = hil_histo_pct(&wake, 0.5) / 1e3, w99 = hil_histo_pct(&wake, 0.99) / 1e3;
	double wmax = wake.max_ns / 1e3, c99 = hil_histo_pct(&comp, 0.99) / 1e3;
	double cp50 = cyc_ok ? hist_pct(cpool, 2001, 0.5) : NAN, cp99 = cyc_ok ? hist_pct(cpool, 2001, 0.99) : NAN;
	if (!cyc_ok)
		cmax = NAN;
	double tick_us = 1e6 / hz;
	if (json) {
		printf("{\"config\":\"%s\",\"rate_hz\":%g,\"wake_spin_us\":%g,\"rounds\":%d,\"seconds\":%.1f,"
		       "\"board_polls\":%s,\"ticks\":%llu,\"overruns\":%llu,\"wake_p50_us\":", first, hz, spun, rounds, seconds,
		       g_board_polls ? "true" : "false",
		       (unsigned long long)ticks, (unsigned long long)overruns);
		jnum(w50, "%.1f");
		printf(",\"wake_p99_us\":");
		jnum(w99, "%.1f");
		printf(",\"wake_max_us\":");
		jnum(wmax, "%.1f");
		printf(",\"compute_p99_us\":");
		jnum(c99, "%.1f");
		printf(",\"compute_p99_of_tick\":");
		jnum(c99 / tick_us, "%.3f");
		printf(",\"cyclictest_p50_us\":");
		jnum(cp50, "%.0f");
		printf(",\"cyclictest_p99_us\":");
		jnum(cp99, "%.0f");
		printf(",\"cyclictest_max_us\":");
		jnum(cmax, "%.0f");
		printf(",\"ratio_p99\":");
		jnum(w99 / cp99, "%.3f");
		printf(",\"round_ratio_median\":");
		jnum(med, "%.3f");
		printf(",\"round_ratio_min\":");
		jnum(n_ratio ? ratio[0] : NAN, "%.3f");
		printf(",\"round_ratio_max\":");
		jnum(n_ratio ? ratio[n_ratio - 1] : NAN, "%.3f");
	} else {
		if (spun > 0)
			printf("(the bridge sleeps to %g us before each tick and spins the rest: loop.wake_spin_us)\n", spun);
		if (g_board_polls)
			printf("(the responder polls its socket: no wake-up of it costs the loop's time)\n");
		printf("realtime %s at %g Hz, %d alternating rounds of %.1f s (the bridge and cyclictest each alone):\n"
		       "  bridge:     wake-up p50 %.1f us, p99 %.1f us, max %.1f us; compute p99 %.1f us (%.0f %% of the "
		       "%.0f us tick); overruns %llu of %llu ticks; responder answered %llu syncs\n",
		       first, hz, rounds, per, w50, w99, wmax, c99, 100 * c99 / tick_us, tick_us,
		       (unsigned long long)overruns, (unsigned long long)ticks, (unsigned long long)answered);
		if (cyc_ok)
			printf("  cyclictest -m -p80 -i%d: p50 %.0f us, p99 %.0f us, max %.0f us\n"
			       "  p99 ratio bridge / cyclictest %.2f (pooled); the rounds' own ratios: median %.2f, %.2f-%.2f\n",
			       (int)lround(1e6 / hz), cp50, cp99, cmax, w99 / cp99, med, ratio[0], ratio[n_ratio - 1]);
		else
			printf("  cyclictest: not run%s\n", use_cyc ? " (not installed, or no summary: apt-get install rt-tests)" : "");
	}
	if (rate > 0 || spin >= 0) {
		char cmd[128];
		snprintf(cmd, sizeof cmd, "rm -rf %s", tmpd);
		if (system(cmd) != 0)
			fprintf(stderr, "hil bench loop: could not remove %s\n", tmpd);
	}
	if (dds) {
		/* without and with DDS in alternating rounds, so that the machine's
		 * slow drifts (a shared VM's) fall on both alike */
		static bench_run r0, r1;
		static hil_histo h0, h1;
		uint64_t pub = 0, drop = 0;
		long long recv = 0;
		double dratio[1000];
		double dper = seconds / rounds;
		for (int round = 0; round < rounds; round++) {
			int with_first = (round % 4 == 1 || round % 4 == 2);   /* A B B A ... */
			for (int k = 0; k < 2; k++) {
				int with = k ? !with_first : with_first;
				if (run_once(first, HIL_REALTIME, dper, with, isolate, with ? &r1 : &r0))
					return HIL_EXIT_RUNTIME;
			}
			histo_merge(&h0, &r0.st.wake);
			histo_merge(&h1, &r1.st.wake);
			dratio[round] = (double)hil_histo_pct(&r1.st.wake, 0.99) / (double)hil_histo_pct(&r0.st.wake, 0.99);
			pub += r1.dds_published;
			drop += r1.dds_dropped;
			recv += r1.dds_received;
			if (!json)
				fprintf(stderr, "hil bench loop: round %d of %d: wake-up p99 %.1f us without, %.1f us with "
					"DDS (%.2f)\n", round + 1, rounds, hil_histo_pct(&r0.st.wake, 0.99) / 1e3,
					hil_histo_pct(&r1.st.wake, 0.99) / 1e3, dratio[round]);
		}
		for (int a = 1; a < rounds; a++)   /* sort the rounds' ratios */
			for (int b = a; b > 0 && dratio[b] < dratio[b - 1]; b--) {
				double t = dratio[b];
				dratio[b] = dratio[b - 1], dratio[b - 1] = t;
			}
		double dmed = rounds % 2 ? dratio[rounds / 2] : 0.5 * (dratio[rounds / 2 - 1] + dratio[rounds / 2]);
		double a99 = hil_histo_pct(&h0, 0.99) / 1e3, d99 = hil_histo_pct(&h1, 0.99) / 1e3;
		if (json)
			printf(",\"dds\":{\"rounds\":%d,\"wake_p99_without_us\":%.1f,\"wake_p99_with_us\":%.1f,"
			       "\"ratio\":%.3f,\"round_ratio_median\":%.3f,\"round_ratio_min\":%.3f,"
			       "\"round_ratio_max\":%.3f,\"published\":%llu,\"received\":%lld,\"dropped\":%llu}",
			       rounds, a99, d99, d99 / a99, dmed, dratio[0], dratio[rounds - 1],
			       (unsigned long long)pub, recv, (unsigned long long)drop);
		else
			printf("realtime, %d alternating rounds of %.1f s without and with DDS (hil monitor "
			       "subscribed): wake-up p50 %.1f / %.1f us, p99 %.1f / %.1f us (ratio %.3f; the rounds' "
			       "own ratios: median %.3f, %.2f-%.2f), max %.1f / %.1f us; state samples published "
			       "%llu, received %lld, ring drops %llu\n",
			       rounds, dper, hil_histo_pct(&h0, 0.5) / 1e3, hil_histo_pct(&h1, 0.5) / 1e3, a99, d99,
			       d99 / a99, dmed, dratio[0], dratio[rounds - 1], h0.max_ns / 1e3, h1.max_ns / 1e3,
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
	/* a KVM guest whose idle CPUs halt at once: every wake-up of a sleeping
	 * thread (the loop's each tick, lockstep's two a round trip) goes
	 * through the hypervisor (docs/bench.md, "Time") */
	long hp = halt_poll_ns();
	if (json && hp < 0)
		printf(",\"guest_halt_poll_ns\":null}\n");
	else if (json)
		printf(",\"guest_halt_poll_ns\":%ld}\n", hp);
	else if (hp == 0)
		printf("host: a virtual machine whose idle CPUs halt without polling (cpuidle haltpoll,\n"
		       "  guest_halt_poll_ns 0): each wake-up costs a trip through the hypervisor; see\n"
		       "  docs/bench.md (\"Time\") and `hil bench calls`\n");
	return HIL_EXIT_OK;
}
