/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * harness.c - a 1 kHz producer thread (absolute-time sleeps, SCHED_FIFO
 * when permitted, as the realtime loop does) and a subscriber process.
 */
#include "harness.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static int64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void sleep_abs(int64_t t)
{
	struct timespec ts = {.tv_sec = (time_t)(t / 1000000000), .tv_nsec = (long)(t % 1000000000)};
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
		;
}

static void fake_outputs(const producer *p, int64_t k, double *y, size_t n)
{
	double t = (double)k / p->rate_hz;
	for (size_t i = 0; i < n; i++)
		y[i] = sin(t + (double)i) + (double)i;
}

static void *producer_main(void *arg)
{
	producer *p = arg;
	static hil_stats st; /* only this thread touches it */
	double y[HIL_DDS_MAX_PORTS];
	size_t n = p->ops ? p->ops->n_out : 8;
	int64_t per = (int64_t)(1e9 / p->rate_hz), n_ticks = (int64_t)(p->seconds * p->rate_hz);
	int64_t stall_tick = p->stall_s > 0 ? (int64_t)(p->stall_at_s * p->rate_hz) : -1;
	int64_t kill_tick = p->kill_at_ms > 0 ? (int64_t)p->kill_at_ms * (int64_t)p->rate_hz / 1000 : -1;
	char what[64];
	memset(&st, 0, sizeof st);
	int64_t next = now_ns() + per;
	for (int64_t k = 0; k < n_ticks; k++) {
		sleep_abs(next);
		int64_t woke = now_ns();
		hil_histo_add(&p->wake, woke - next);
		hil_histo_add(&st.wake, woke - next);
		fake_outputs(p, k, y, n);
		if (p->d) {
			int64_t t0 = now_ns();
			hil_dds_push_state(p->d, p->tick0 + k, (double)(p->tick0 + k) / p->rate_hz, y, n);
			if (k % 100 == 0) {
				st.ticks = (uint64_t)k;
				st.tx_frames = (uint64_t)k * 3;
				st.rx_frames = (uint64_t)k * 2;
				st.rejects[HIL_REJ_WRONG_DLC] = (uint64_t)k / 1000;
				/* two ids, as the loop counts them: a feedback frame at 200 Hz out,
				 * a command at 100 Hz in */
				st.n_ids = 2;
				st.per_id[0] = (hil_id_count){.id = 0x110, .tx = 1, .frames = (uint64_t)k / 5};
				st.per_id[1] = (hil_id_count){.id = 0x100, .tx = 0, .frames = (uint64_t)k / 10};
				/* losses, each its own figure, so a swapped field shows */
				st.rx_overflow = 7, st.sock.rx_dropped = 11, st.sock.rx_bad_size = 13;
				st.tx_errors = 17, st.sock.tx_enobufs = 19, st.sock.tx_dropped = 23;
				st.tx_clamped = 29, st.sock.link_down = 31;
				hil_dds_push_stats(p->d, &st);
			}
			if (p->events_every && k % p->events_every == p->events_every / 2) {
				snprintf(what, sizeof what, "test event %llu", (unsigned long long)p->events);
				hil_dds_push_event(p->d, p->tick0 + k, HIL_DDS_EV_FAULT, what);
				p->events++;
			}
			int64_t dt = now_ns() - t0;
			hil_histo_add(&p->push, dt);
			if (stall_tick >= 0 && k > stall_tick && k <= stall_tick + (int64_t)(p->stall_s * p->rate_hz))
				hil_histo_add(&p->push_stalled, dt);
			if (dt > 2000000)
				p->push_slow++;
		}
		if (k == stall_tick)
			hil_dds_test_stall(p->d, p->stall_s);
		if (k == kill_tick)
			kill(p->kill_pid, SIGKILL);
		p->ticks++;
		next += per;
		if (now_ns() > next)
			p->overruns++;
	}
	return NULL;
}

int producer_run(producer *p)
{
	pthread_attr_t a;
	pthread_t th;
	struct sched_param sp = {.sched_priority = 50};
	pthread_attr_init(&a);
	pthread_attr_setinheritsched(&a, PTHREAD_EXPLICIT_SCHED);
	pthread_attr_setschedpolicy(&a, SCHED_FIFO);
	pthread_attr_setschedparam(&a, &sp);
	p->fifo = pthread_create(&th, &a, producer_main, p) == 0;
	pthread_attr_destroy(&a);
	if (!p->fifo && pthread_create(&th, NULL, producer_main, p) != 0)
		return -EAGAIN;
	pthread_join(th, NULL);
	return 0;
}

pid_t spawn_to_file(char *const argv[], const char *out)
{
	pid_t pid = fork();
	if (pid < 0)
		return -errno;
	if (pid == 0) {
		int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		if (fd < 0 || dup2(fd, 1) < 0)
			_exit(127);
		execv(argv[0], argv);
		fprintf(stderr, "exec %s: %s\n", argv[0], strerror(errno));
		_exit(127);
	}
	return pid;
}

int wait_pid(pid_t pid, double timeout_s)
{
	int64_t end = now_ns() + (int64_t)(timeout_s * 1e9);
	int status;
	while (now_ns() < end) {
		pid_t r = waitpid(pid, &status, WNOHANG);
		if (r == pid)
			return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
		usleep(20000);
	}
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	return -ETIMEDOUT;
}

double summary_field(const char *file, const char *topic, const char *key)
{
	char want[64], k[64], line[1024];
	double v = -1;
	FILE *f = fopen(file, "r");
	if (!f)
		return -1;
	snprintf(want, sizeof want, "{\"summary\":\"%s\"", topic);
	snprintf(k, sizeof k, "\"%s\":", key);
	while (fgets(line, sizeof line, f)) {
		if (strncmp(line, want, strlen(want)))
			continue;
		const char *at = strstr(line, k);
		if (at)
			v = strtod(at + strlen(k), NULL);
	}
	fclose(f);
	return v;
}

long count_lines(const char *file, const char *needle)
{
	static char line[1 << 16];
	long n = 0;
	FILE *f = fopen(file, "r");
	if (!f)
		return -1;
	while (fgets(line, sizeof line, f))
		n += strstr(line, needle) != NULL;
	fclose(f);
	return n;
}

void use_local_config(const char *xml_path)
{
	char uri[1200];
	if (getenv("CYCLONEDDS_URI") || !xml_path)
		return;
	snprintf(uri, sizeof uri, "file://%s", xml_path);
	setenv("CYCLONEDDS_URI", uri, 1);
}
