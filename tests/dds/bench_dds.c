/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * bench_dds.c - what DDS costs the loop, and what it delivers.
 *
 *   bench_dds MONITOR CYCLONE_XML [SECONDS]
 *
 * Runs a 1 kHz producer (the loop's part) for SECONDS without DDS, then
 * the same with the publisher at 1 kHz state and a monitor process
 * subscribed, and prints the producer's wake-up latency p50/p99/max and
 * push cost in both runs, the delivered fraction and the publish-to-
 * receive latency.  Compare with `ddsperf ping` / `ddsperf pong`.
 */
#include "harness.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static void line(const char *what, const producer *p)
{
	printf("%-10s wake p50 %6.1f  p99 %6.1f  max %8.1f us | push p50 %5.2f  p99 %5.2f  max %7.2f us | overruns %llu%s\n",
	       what, (double)hil_histo_pct(&p->wake, 0.5) * 1e-3, (double)hil_histo_pct(&p->wake, 0.99) * 1e-3,
	       (double)p->wake.max_ns * 1e-3, (double)hil_histo_pct(&p->push, 0.5) * 1e-3,
	       (double)hil_histo_pct(&p->push, 0.99) * 1e-3, (double)p->push.max_ns * 1e-3,
	       (unsigned long long)p->overruns, p->fifo ? "" : "  (no SCHED_FIFO)");
}

int main(int argc, char **argv)
{
	if (argc < 3) {
		fprintf(stderr, "usage: %s MONITOR CYCLONE_XML [SECONDS]\n", argv[0]);
		return 2;
	}
	use_local_config(argv[2]);
	double seconds = argc > 3 ? atof(argv[3]) : 30;
	const hil_plant_ops *ops = hil_plant_find("manta");
	static producer base, dds;
	base = (producer){.rate_hz = 1000, .seconds = seconds, .ops = ops};
	producer_run(&base);

	char robot[32], out[512], dur[32];
	snprintf(robot, sizeof robot, "bench%ld", (long)getpid());
	const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
	snprintf(out, sizeof out, "%s/bench_dds_%ld.jsonl", tmp, (long)getpid());
	snprintf(dur, sizeof dur, "%.1f", seconds + 3);
	hil_dds *d;
	hil_dds_opts o = {.robot = robot, .domain = 46, .out = ops->out, .n_out = ops->n_out, .state_hz = 1000};
	if (hil_dds_start(&d, &o) < 0)
		return 1;
	char *mon[] = {argv[1], "--json", "--quiet", "--robot", robot, "--domain", "46", "--duration", dur, NULL};
	pid_t pid = spawn_to_file(mon, out);
	sleep(1);
	dds = (producer){.rate_hz = 1000, .seconds = seconds, .ops = ops, .d = d, .events_every = 1000};
	producer_run(&dds);
	int st = wait_pid(pid, seconds + 15);
	hil_dds_report rep;
	hil_dds_stop(d, &rep);

	printf("1 kHz producer, %.0f s each, %zu ports (manta)\n", seconds, ops->n_out);
	line("no DDS", &base);
	line("with DDS", &dds);
	double p99a = (double)hil_histo_pct(&base.wake, 0.99), p99b = (double)hil_histo_pct(&dds.wake, 0.99);
	printf("wake-up p99 with DDS / without: %.3f\n", p99a > 0 ? p99b / p99a : 0);
	double got = summary_field(out, "state", "received");
	printf("state: pushed %llu  published %llu  received %.0f (%.3f %%)  gaps %.0f  ring dropped %llu  monitor status %d\n",
	       (unsigned long long)rep.pushed, (unsigned long long)rep.published[HIL_DDS_STATE], got,
	       100 * got / (double)rep.pushed, summary_field(out, "state", "missing"), (unsigned long long)rep.dropped, st);
	printf("publish-to-receive latency (dds_write -> take, other process) p50 %.0f us  p99 %.0f us  max %.0f us\n",
	       summary_field(out, "state", "lat_p50_us"), summary_field(out, "state", "lat_p99_us"),
	       summary_field(out, "state", "lat_max_us"));
	unlink(out);
	return 0;
}
