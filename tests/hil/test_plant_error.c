/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_plant_error.c - a plant step that fails is not lost: the bridge
 * counts the ticks it failed on, records the first as a plant_error event
 * (events.csv), reports it in manifest.json and its stats, and goes on
 * ticking (the controller keeps getting its frames).  The fish plant is
 * wrapped so that its step fails with -EDOM from tick FAIL_AT on; the bus is
 * a socket pair, so the test runs on any host.
 */
#include "hil.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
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

int main(int argc, char **argv)
{
	CHECK(argc == 2, "usage: test_plant_error configs/fish.yaml");
	if (argc != 2)
		return check_done("test_plant_error");
	static hil_config c;
	hil_cdiag d;
	CHECK(hil_config_load(argv[1], &c, &d) == 0, "%s:%d: %s", d.file, d.line, d.msg);
	real = c.ops;
	wrapped = *real;
	wrapped.step = failing_step;
	c.ops = &wrapped;
	int sv[2];
	CHECK(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, sv) == 0, "socketpair");
	char dir[] = "/tmp/hil-plant-error-XXXXXX";
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	hil_run_opts o = {.out_dir = dir, .duration_s = 0.2, .mode_set = 1, .mode = HIL_REALTIME,
			  .bus_fd = sv[0], .quiet = 1};
	static hil_stats st;
	CHECK(hil_run(&c, &o, &st) == 0, "the run itself failed");
	CHECK(st.ticks > FAIL_AT, "only %llu ticks", (unsigned long long)st.ticks);
	CHECK(st.plant_errors == st.ticks - FAIL_AT, "%llu plant errors in %llu ticks",
	      (unsigned long long)st.plant_errors, (unsigned long long)st.ticks);
	CHECK(st.plant_error_tick == FAIL_AT, "first plant error at tick %lld",
	      (long long)st.plant_error_tick);
	CHECK(st.plant_error_code == EDOM, "plant error code %d", st.plant_error_code);
	CHECK(st.tx_frames > 0, "the bridge stopped sending");
	char want[160];
	snprintf(want, sizeof want, ",%d,plant_error,%s", FAIL_AT, strerror(EDOM));
	CHECK(file_has(dir, "events.csv", want), "events.csv has no '%s'", want);
	snprintf(want, sizeof want, "\"plant_errors\": %llu,", (unsigned long long)st.plant_errors);
	CHECK(file_has(dir, "manifest.json", want), "manifest.json has no '%s'", want);
	snprintf(want, sizeof want, "\"plant_error_tick\": %d,", FAIL_AT);
	CHECK(file_has(dir, "manifest.json", want), "manifest.json has no '%s'", want);
	printf("%llu ticks, plant step failed on %llu from tick %lld (%s); %llu frames sent\n",
	       (unsigned long long)st.ticks, (unsigned long long)st.plant_errors,
	       (long long)st.plant_error_tick, strerror(st.plant_error_code),
	       (unsigned long long)st.tx_frames);
	char cmd[700];
	snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	hil_config_free(&c);
	close(sv[0]);
	close(sv[1]);
	return check_done("test_plant_error");
}
