/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_dds.c - the DDS publisher against the monitor as an independent
 * subscriber process.
 *
 *   test_dds MONITOR XML roundtrip     every topic arrives; names follow ROS 2
 *   test_dds MONITOR XML late          a late subscriber gets manifest and events
 *   test_dds MONITOR XML rate S        1 kHz state for S s: >= 99.9 % delivered
 *   test_dds MONITOR XML kill          subscriber killed: the producer never stalls
 *   test_dds MONITOR XML stall         publisher blocked 2 s: the producer never
 *                                      stalls, the ring drops and counts
 */
#include "harness.h"
#include "hil_dds_wire.h"

#include <errno.h>
#include <regex.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* What "the producer never stalls" means, in wall time.  A push that waited
 * on the publisher would wait on every tick the publisher is held (2 s in
 * the stall test; a reliable write to a dead reader blocks up to Cyclone's
 * max_blocking_time, 100 ms, in the kill test), so the p99 of the pushes
 * shows it: it must stay under 2 ms.  One push alone may be held off by the
 * host (a busy CI virtual machine held this SCHED_FIFO thread's wake-ups
 * 1.7 ms and one push 2.6 ms, the push itself 17 us at p99), so the max is
 * bounded by 20 ms: ten times that, a fifth of the shortest block a wait on
 * the publisher would show. */
#define PUSH_P99_NS 2000000
#define PUSH_MAX_NS 20000000

static int g_fail;

#define CHECK(cond, ...)                                                                           \
	do {                                                                                       \
		if (!(cond)) {                                                                     \
			g_fail++;                                                                  \
			printf("FAIL %s:%d: ", __FILE__, __LINE__);                                \
			printf(__VA_ARGS__);                                                       \
			printf("\n");                                                              \
		}                                                                                  \
	} while (0)

typedef struct run {
	const char *monitor;
	char robot[32], domain[16], out[256];
	pid_t mon_pid;
	hil_dds *d;
	const hil_plant_ops *ops;
} run;

static int start_dds(run *r, int domain, double state_hz, size_t ring)
{
	r->ops = hil_plant_find("manta");
	snprintf(r->robot, sizeof r->robot, "t%ld", (long)getpid());
	snprintf(r->domain, sizeof r->domain, "%d", domain);
	const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
	snprintf(r->out, sizeof r->out, "%s/dds_mon_%s_%d.jsonl", tmp, r->robot, domain);
	hil_dds_opts o = {.robot = r->robot, .domain = domain, .out = r->ops->out, .n_out = r->ops->n_out,
			  .state_hz = state_hz, .ring_capacity = ring};
	return hil_dds_start(&r->d, &o);
}

static int start_monitor(run *r, const char *duration, int quiet)
{
	char *argv[] = {(char *)r->monitor, "--json", "--robot", r->robot, "--domain", r->domain,
			"--duration", (char *)duration, quiet ? "--quiet" : NULL, NULL};
	r->mon_pid = spawn_to_file(argv, r->out);
	return r->mon_pid < 0 ? (int)r->mon_pid : 0;
}

static int manifest(run *r)
{
	return hil_dds_publish_manifest(r->d, "{\"robot\":\"manta\",\"seed\":42,\"rate_hz\":1000}");
}

static void report(const char *what, const producer *p, const hil_dds_report *rep)
{
	printf("%s: ticks %llu  SCHED_FIFO %s  push p50/p99/max %.2f/%.2f/%.2f us  wake p99/max %.1f/%.1f us  "
	       "overruns %llu\n",
	       what, (unsigned long long)p->ticks, p->fifo ? "yes" : "no", (double)hil_histo_pct(&p->push, 0.5) * 1e-3,
	       (double)hil_histo_pct(&p->push, 0.99) * 1e-3, (double)p->push.max_ns * 1e-3,
	       (double)hil_histo_pct(&p->wake, 0.99) * 1e-3, (double)p->wake.max_ns * 1e-3,
	       (unsigned long long)p->overruns);
	if (rep)
		printf("%s: pushed %llu  ring dropped %llu  published state %llu imu %llu pose %llu joints %llu "
		       "loop_stats %llu events %llu  write errors %llu\n",
		       what, (unsigned long long)rep->pushed, (unsigned long long)rep->dropped,
		       (unsigned long long)rep->published[HIL_DDS_STATE], (unsigned long long)rep->published[HIL_DDS_IMU],
		       (unsigned long long)rep->published[HIL_DDS_POSE], (unsigned long long)rep->published[HIL_DDS_JOINTS],
		       (unsigned long long)rep->published[HIL_DDS_LOOP_STATS],
		       (unsigned long long)rep->published[HIL_DDS_EVENTS], (unsigned long long)rep->write_errors);
}

/* Every remote writer the monitor discovered has a ROS 2-style name and type. */
static void check_names(const run *r)
{
	static char line[1 << 16];
	regex_t ros, hil, topic;
	char topic_re[96];
	snprintf(topic_re, sizeof topic_re, "^rt/%s/[a-z_]+$", r->robot);
	regcomp(&ros, "^(sensor_msgs|geometry_msgs)::msg::dds_::[A-Z][A-Za-z0-9]*_$", REG_EXTENDED | REG_NOSUB);
	regcomp(&hil, "^hil::msg::dds_::[A-Z][A-Za-z0-9]*_$", REG_EXTENDED | REG_NOSUB);
	regcomp(&topic, topic_re, REG_EXTENDED | REG_NOSUB);
	int seen[HIL_DDS_N_TOPICS] = {0};
	FILE *f = fopen(r->out, "r");
	while (f && fgets(line, sizeof line, f)) {
		char name[160], type[160];
		if (sscanf(line, "{\"topic\":\"discovery\",\"name\":\"%159[^\"]\",\"type\":\"%159[^\"]\"", name, type) != 2)
			continue;
		CHECK(regexec(&topic, name, 0, NULL, 0) == 0, "topic name %s", name);
		CHECK(regexec(&ros, type, 0, NULL, 0) == 0 || regexec(&hil, type, 0, NULL, 0) == 0, "type %s", type);
		for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
			char want[160];
			hil_dds_topic_name(want, sizeof want, r->robot, (hil_dds_topic)t);
			if (!strcmp(want, name)) {
				seen[t]++;
				CHECK(!strcmp(type, hil_dds_topic_desc((hil_dds_topic)t)->m_typename), "%s has type %s", name,
				      type);
			}
		}
		printf("  discovered %-28s %s\n", name, type);
	}
	if (f)
		fclose(f);
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++)
		CHECK(seen[t] == 1, "writer of %s discovered %d times", hil_dds_topic_suffix((hil_dds_topic)t), seen[t]);
	static const char *const ros_types[] = {"sensor_msgs::msg::dds_::Imu_", "geometry_msgs::msg::dds_::PoseStamped_",
						"geometry_msgs::msg::dds_::TwistStamped_",
						"sensor_msgs::msg::dds_::JointState_"};
	for (int t = 0; t < 4; t++)
		CHECK(!strcmp(hil_dds_topic_desc((hil_dds_topic)t)->m_typename, ros_types[t]), "type of %s",
		      hil_dds_topic_suffix((hil_dds_topic)t));
	regfree(&ros);
	regfree(&hil);
	regfree(&topic);
}

static int t_roundtrip(run *r)
{
	producer p = {.rate_hz = 1000, .seconds = 2, .events_every = 500};
	hil_dds_report rep;
	CHECK(start_dds(r, 41, 0, 0) == 0, "hil_dds_start");
	if (g_fail)
		return 1;
	CHECK(manifest(r) == 0, "manifest");
	CHECK(start_monitor(r, "4.5", 0) == 0, "monitor");
	sleep(1); /* discovery */
	p.d = r->d;
	p.ops = r->ops;
	producer_run(&p);
	CHECK(wait_pid(r->mon_pid, 10) == 0, "monitor exit status");
	hil_dds_stop(r->d, &rep);
	report("roundtrip", &p, &rep);
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		const char *tn = hil_dds_topic_suffix((hil_dds_topic)t);
		double n = summary_field(r->out, tn, "received");
		printf("  %-13s received %.0f (published %llu)\n", tn, n, (unsigned long long)rep.published[t]);
		CHECK(n >= 1, "nothing received on %s", tn);
	}
	/* content: the fields come from the ports by name */
	CHECK(count_lines(r->out, "\"crank_L1\",\"crank_L2\"") > 0, "joint_states names");
	CHECK(count_lines(r->out, "\"frame\":\"world_ned\"") > 0, "pose frame");
	CHECK(count_lines(r->out, "\"what\":\"test event 0\"") == 1, "event text");
	CHECK(count_lines(r->out, "\"rejects\":{\"") > 0, "CAN rejects by reason");
	CHECK(count_lines(r->out, "\"lost\":{\"rx_overflow\":7,\"rx_kernel_dropped\":11,\"rx_bad_size\":13,"
				  "\"tx_errors\":17,\"tx_enobufs\":19,\"tx_backlog_dropped\":23,"
				  "\"tx_clamped\":29,\"link_down\":31}") > 0,
	      "CAN losses, each in its field");
	CHECK(count_lines(r->out, "{\"id\":272,\"extended\":false,\"dir\":\"tx\"") > 0 &&
		      count_lines(r->out, "{\"id\":256,\"extended\":false,\"dir\":\"rx\"") > 0,
	      "CAN frames per id and direction");
	CHECK(summary_field(r->out, "state", "missing") == 0, "state gaps");
	check_names(r);
	return 0;
}

static int t_late(run *r)
{
	producer p = {.rate_hz = 1000, .seconds = 1, .events_every = 200};
	hil_dds_report rep;
	CHECK(start_dds(r, 42, 0, 0) == 0, "hil_dds_start");
	if (g_fail)
		return 1;
	CHECK(manifest(r) == 0, "manifest");
	p.d = r->d;
	p.ops = r->ops;
	producer_run(&p); /* 5 events, nobody listening */
	usleep(200000);
	CHECK(start_monitor(r, "2.5", 0) == 0, "monitor");
	CHECK(wait_pid(r->mon_pid, 10) == 0, "monitor exit status");
	hil_dds_stop(r->d, &rep);
	report("late", &p, &rep);
	double ev = summary_field(r->out, "events", "received"), man = summary_field(r->out, "manifest", "received");
	printf("  late subscriber: manifest %.0f, events %.0f of %llu\n", man, ev, (unsigned long long)p.events);
	CHECK(man == 1, "manifest received %.0f times", man);
	CHECK(ev == (double)p.events && p.events == 5, "events received %.0f of %llu", ev, (unsigned long long)p.events);
	CHECK(count_lines(r->out, "\"ports\":[\"enc_counts.L1\"") == 1, "manifest port table");
	CHECK(count_lines(r->out, "\\\"seed\\\":42") == 1, "manifest json");
	return 0;
}

static int t_rate(run *r, double seconds)
{
	char dur[32];
	producer p = {.rate_hz = 1000, .seconds = seconds};
	hil_dds_report rep;
	CHECK(start_dds(r, 43, 1000, 0) == 0, "hil_dds_start");
	if (g_fail)
		return 1;
	snprintf(dur, sizeof dur, "%.1f", seconds + 3);
	CHECK(start_monitor(r, dur, 1) == 0, "monitor");
	sleep(1);
	p.d = r->d;
	p.ops = r->ops;
	producer_run(&p);
	CHECK(wait_pid(r->mon_pid, seconds + 15) == 0, "monitor exit status");
	hil_dds_stop(r->d, &rep);
	report("rate", &p, &rep);
	double got = summary_field(r->out, "state", "received"), miss = summary_field(r->out, "state", "missing");
	double frac = got / (double)rep.pushed;
	printf("  1 kHz state for %.0f s: pushed %llu, published %llu, received %.0f (%.3f %%), gaps %.0f, "
	       "ring dropped %llu, latency p50/p99/max %.0f/%.0f/%.0f us\n",
	       seconds, (unsigned long long)rep.pushed, (unsigned long long)rep.published[HIL_DDS_STATE], got,
	       100 * frac, miss, (unsigned long long)rep.dropped, summary_field(r->out, "state", "lat_p50_us"),
	       summary_field(r->out, "state", "lat_p99_us"), summary_field(r->out, "state", "lat_max_us"));
	CHECK(frac >= 0.999, "delivered %.4f %% < 99.9 %%", 100 * frac);
	return 0;
}

static int t_kill(run *r)
{
	producer p = {.rate_hz = 1000, .seconds = 3, .events_every = 250, .kill_at_ms = 1000};
	hil_dds_report rep;
	CHECK(start_dds(r, 44, 1000, 0) == 0, "hil_dds_start");
	if (g_fail)
		return 1;
	CHECK(start_monitor(r, "10", 1) == 0, "monitor");
	sleep(1);
	p.d = r->d;
	p.ops = r->ops;
	p.kill_pid = r->mon_pid;
	producer_run(&p);
	int st = wait_pid(r->mon_pid, 5);
	hil_dds_stop(r->d, &rep);
	report("kill", &p, &rep);
	CHECK(st == 128 + 9, "monitor was not killed (status %d)", st);
	CHECK(hil_histo_pct(&p.push, 0.99) < PUSH_P99_NS, "push p99 %.1f us", (double)hil_histo_pct(&p.push, 0.99) * 1e-3);
	CHECK(p.push.max_ns < PUSH_MAX_NS, "max push %.1f us", (double)p.push.max_ns * 1e-3);
	CHECK(rep.pushed == p.ticks, "pushed %llu of %llu", (unsigned long long)rep.pushed, (unsigned long long)p.ticks);
	CHECK(rep.dropped == 0, "ring dropped %llu with a live publisher", (unsigned long long)rep.dropped);
	return 0;
}

static int t_stall(run *r)
{
	producer p = {.rate_hz = 1000, .seconds = 4, .events_every = 250, .stall_at_s = 1, .stall_s = 2};
	hil_dds_report rep;
	CHECK(start_dds(r, 45, 1000, 256) == 0, "hil_dds_start");
	if (!r->d)
		return 1;
	CHECK(start_monitor(r, "6", 1) == 0, "monitor");
	sleep(1);
	p.d = r->d;
	p.ops = r->ops;
	producer_run(&p);
	CHECK(wait_pid(r->mon_pid, 12) == 0, "monitor exit status");
	hil_dds_stop(r->d, &rep);
	report("stall", &p, &rep);
	double got = summary_field(r->out, "state", "received");
	printf("  2 s publisher stall, ring of 256: dropped %llu (expected about 1750), received %.0f\n",
	       (unsigned long long)rep.dropped, got);
	printf("  pushes while the publisher stalled: %llu, p99/max %.2f/%.2f us; pushes over 2 ms in the run: %llu\n",
	       (unsigned long long)p.push_stalled.n, (double)hil_histo_pct(&p.push_stalled, 0.99) * 1e-3,
	       (double)p.push_stalled.max_ns * 1e-3, (unsigned long long)p.push_slow);
	CHECK(p.push_stalled.n >= 1900, "only %llu pushes during the stall", (unsigned long long)p.push_stalled.n);
	CHECK(hil_histo_pct(&p.push_stalled, 0.99) < PUSH_P99_NS, "push p99 while stalled %.1f us",
	      (double)hil_histo_pct(&p.push_stalled, 0.99) * 1e-3);
	CHECK(p.push.max_ns < PUSH_MAX_NS, "max push %.1f us", (double)p.push.max_ns * 1e-3);
	CHECK(rep.dropped >= 1500 && rep.dropped <= 2000, "ring dropped %llu", (unsigned long long)rep.dropped);
	CHECK(rep.published[HIL_DDS_STATE] + rep.dropped == rep.pushed, "published %llu + dropped %llu != pushed %llu",
	      (unsigned long long)rep.published[HIL_DDS_STATE], (unsigned long long)rep.dropped,
	      (unsigned long long)rep.pushed);
	/* the ring's drops are not DDS gaps; the burst after the stall may
	 * cost a few best-effort samples, no more */
	double gaps = summary_field(r->out, "state", "missing");
	printf("  DDS gaps after the burst: %.0f\n", gaps);
	CHECK(got >= 0.99 * (double)rep.published[HIL_DDS_STATE], "received %.0f of %llu published", got,
	      (unsigned long long)rep.published[HIL_DDS_STATE]);
	return 0;
}

int main(int argc, char **argv)
{
	run r = {0};
	if (argc < 4) {
		fprintf(stderr, "usage: %s MONITOR CYCLONE_XML roundtrip|late|rate S|kill|stall\n", argv[0]);
		return 2;
	}
	setvbuf(stdout, NULL, _IOLBF, 0);
	r.monitor = argv[1];
	use_local_config(argv[2]);
	const char *what = argv[3];
	if (!strcmp(what, "roundtrip"))
		t_roundtrip(&r);
	else if (!strcmp(what, "late"))
		t_late(&r);
	else if (!strcmp(what, "rate"))
		t_rate(&r, argc > 4 ? atof(argv[4]) : 5);
	else if (!strcmp(what, "kill"))
		t_kill(&r);
	else if (!strcmp(what, "stall"))
		t_stall(&r);
	else {
		fprintf(stderr, "%s: unknown test '%s'\n", argv[0], what);
		return 2;
	}
	if (!g_fail)
		unlink(r.out);
	else
		printf("monitor output kept in %s\n", r.out);
	printf("%s: %s\n", what, g_fail ? "FAILED" : "ok");
	return g_fail ? 1 : 0;
}
