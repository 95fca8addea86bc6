/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_test.c - `hil test SCENARIO...`: scripted faults against a controller
 * board, and a verdict CI reads; `hil faults --list`: the fault registry. */
#include "faults.h"
#include "hil.h"
#include "hil_cmd.h"
#include "hil_dds.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <net/if.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static const char test_help[] =
	"usage: hil test SCENARIO... [--iface IF] [--ctrl CMD|none] [--out DIR]\n"
	"                [--junit FILE] [--json] [--quiet] [--dds [--domain N]]\n"
	"       hil test SCENARIO... --check\n"
	"       hil test SCENARIO --replay DIR [--out DIR2]\n"
	"\n"
	"Runs each scenario (YAML, configs/scenarios/; the format is in\n"
	"hil/faults/README.md, the fault kinds in `hil faults --list`): the bridge with\n"
	"the scenario's robot config, its faults on one timeline, against the\n"
	"controller under test.  A fault starts at_s, at_tick, when: P (a predicate on\n"
	"ports and decoded signals), after_frames, random_at_s or on_event (the\n"
	"bridge's stale, reject, ... events).  Every expectation is judged on the run,\n"
	"tick by tick:\n"
	"  within_s: T, after: FAULT, that: P   P holds within T of each activation\n"
	"  always: P / never: P                 at every tick where P can be judged\n"
	"  eventually: P                        at some tick\n"
	"each reported with the time it held or failed and its margin.\n"
	"\n"
	"The controller: by default the reference board of the robot (manta-ctrl,\n"
	"fish-ctrl beside this program) with the scenario's schedule.  Without\n"
	"--iface the board and the bridge share a socket pair (no CAN needed, any\n"
	"host); with --iface IF they meet on that bus (vcan0, or can0 with a real\n"
	"board: --ctrl none).  --ctrl CMD runs CMD through the shell instead, with\n"
	"HIL_IFACE (or HIL_BUS_FD, descriptor 3, on the socket pair), HIL_DBC,\n"
	"HIL_SCHEDULE, HIL_MODE and HIL_SPIN_US (loop.lockstep_spin_us in lockstep,\n"
	"else 0: how long to poll for the next sync before sleeping) set.\n"
	"\n"
	"  --out DIR     recordings (default out/test): DIR/NAME/ (DIR itself for\n"
	"                one scenario and --out) holds can.log,\n"
	"                applied.csv, state.csv, events.csv (every fault activation),\n"
	"                manifest.json, verdict.json and controller.txt\n"
	"  --junit FILE  JUnit XML: one testsuite a scenario, one testcase an\n"
	"                expectation and one for the run's validity (GitLab, Jenkins,\n"
	"                GitHub read it)\n"
	"  --json        the verdicts as JSON lines on stdout (verdict.json's)\n"
	"  --quiet       no table\n"
	"  --set PATH=VALUE  change the scenario before it is read (repeatable; what\n"
	"                a campaign varies): map keys by name, faults and expectations\n"
	"                by their name or index, the list's length appending one:\n"
	"                --set scenario.seed=3 --set faults.enc_lost.at_s=2.5\n"
	"                --set faults.enc_lost.params.probability=0.5\n"
	"                --set expect.3.within_s=1 --set expect.3.after=enc_lost ...\n"
	"  --check       read and check the scenarios (their configs, every fault and\n"
	"                expectation against the robot's ports and catalog), list what\n"
	"                they hold, run nothing\n"
	"  --dds         publish the run over DDS as hil run --dds does: the state,\n"
	"                the statistics and the events, every fault activation among\n"
	"                them (kind 6, \"NAME on\" / \"NAME off\"; hil monitor shows them);\n"
	"                --domain N its domain (default 0)\n"
	"  --replay DIR  judge a recording of the scenario again: the plant replays\n"
	"                the frames DIR applied, at their ticks (the bus faults' work is\n"
	"                in them), with the scenario's sensor and actuator faults on\n"
	"                their triggers again; the state comes out bit for bit (a\n"
	"                trigger on what the bridge sent, which a replay does not send,\n"
	"                is said: its activations differ)\n"
	"\n"
	"A realtime run that missed more deadlines than its miss_budget is reported\n"
	"not valid, and its expectations are not passed.\n"
	"Exit status: 0 every expectation of every scenario held, 1 one failed (or a\n"
	"run failed), 2 bad input (file:line:col and the field named).\n";

static const char faults_help[] =
	"usage: hil faults --list\n"
	"\n"
	"Prints the fault registry: every kind a scenario's faults[].kind may name,\n"
	"the seam it acts at, what it is aimed at, and its parameters with units,\n"
	"defaults and ranges.\n";

int cmd_faults(int argc, char **argv)
{
	if (argc == 2 && !strcmp(argv[1], "--list")) {
		hf_list(stdout);
		return HIL_EXIT_OK;
	}
	if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
		fputs(faults_help, stdout);
		return HIL_EXIT_OK;
	}
	fputs(faults_help, stderr);
	return HIL_EXIT_BADINPUT;
}

static double mono_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The reference board of robot beside this program (the build tree's
 * controllers/, or an installed one on PATH). */
static void board_path(const char *robot, char *out, size_t n)
{
	char self[PATH_MAX] = "";
	ssize_t l = readlink("/proc/self/exe", self, sizeof self - 1);
	self[l > 0 ? l : 0] = 0;
	char *slash = strrchr(self, '/');
	if (slash) {
		*slash = 0;
		slash = strrchr(self, '/');
		if (slash) {
			*slash = 0;
			snprintf(out, n, "%s/controllers/%s-ctrl", self, robot);
			if (access(out, X_OK) == 0)
				return;
		}
	}
	snprintf(out, n, "%s-ctrl", robot);
}

static int mkdirs(const char *p)
{
	char b[PATH_MAX];
	snprintf(b, sizeof b, "%s", p);
	for (char *s = b + 1; *s; s++)
		if (*s == '/') {
			*s = 0;
			if (mkdir(b, 0755) && errno != EEXIST)
				return -errno;
			*s = '/';
		}
	return mkdir(b, 0755) && errno != EEXIST ? -errno : 0;
}

typedef struct test_opts {
	const char *iface, *ctrl, *out, *junit, *replay;
	int json, quiet, dds, domain, check;
	const char *sets[64];   /* --set PATH=VALUE */
	size_t n_sets;
} test_opts;

/* Start the controller: its pid, 0 for none, -1 when it could not start. */
static pid_t start_ctrl(const test_opts *o, const hil_config *c, const hf_scenario *s, int fd,
			const char *dir)
{
	if (o->ctrl && !strcmp(o->ctrl, "none"))
		return 0;
	char board[PATH_MAX], log[PATH_MAX];
	board_path(c->robot, board, sizeof board);
	snprintf(log, sizeof log, "%.4000s/controller.txt", dir);
	const char *mode = c->mode == HIL_LOCKSTEP ? "lockstep" : "realtime";
	pid_t pid = fork();
	if (pid < 0)
		return -1;
	if (pid == 0) {
		/* realtime: the board below the bridge's loop (SCHED_FIFO 80), as
		 * on a bench; where that is not permitted it runs as it is */
		if (c->mode == HIL_REALTIME) {
			struct sched_param sp = {.sched_priority = 70};
			sched_setscheduler(0, SCHED_FIFO, &sp);
		}
		int lf = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
		if (lf >= 0) {
			dup2(lf, 2);
			dup2(lf, 1);
		}
		if (fd >= 0) {
			if (fd != 3) {
				dup2(fd, 3);
				close(fd);
			}
			int fl = fcntl(3, F_GETFD);
			fcntl(3, F_SETFD, fl & ~FD_CLOEXEC);
		}
		setenv("HIL_DBC", c->dbc_path, 1);
		setenv("HIL_SCHEDULE", s->schedule_path, 1);
		setenv("HIL_MODE", mode, 1);
		if (fd >= 0)
			setenv("HIL_BUS_FD", "3", 1);
		else
			setenv("HIL_IFACE", o->iface, 1);
		/* lockstep: the board polls for the next sync as the bridge polls
		 * for its answer (loop.lockstep_spin_us) */
		char spin[32] = "0";
		int spins = c->mode == HIL_LOCKSTEP && c->lockstep_spin_us > 0;
		if (spins)
			snprintf(spin, sizeof spin, "%g", c->lockstep_spin_us);
		setenv("HIL_SPIN_US", spin, 1);
		/* the option only when it spins: a board that predates it runs as before */
		const char *so = spins ? "--spin-us" : NULL;
		if (o->ctrl) {
			execl("/bin/sh", "sh", "-c", o->ctrl, (char *)NULL);
		} else if (fd >= 0) {
			execlp(board, board, "--bus-fd", "3", "--dbc", c->dbc_path, "--schedule", s->schedule_path,
			       "--mode", mode, so, spin, (char *)NULL);
		} else {
			execlp(board, board, "--iface", o->iface, "--dbc", c->dbc_path, "--schedule",
			       s->schedule_path, "--mode", mode, so, spin, (char *)NULL);
		}
		fprintf(stderr, "hil test: cannot start %s: %s\n", o->ctrl ? o->ctrl : board, strerror(errno));
		_exit(127);
	}
	return pid;
}

/* Default schedule: controllers/schedules/ beside the config's folder. */
static void default_schedule(hf_scenario *s, const hil_config *c)
{
	if (s->schedule_path[0])
		return;
	char dir[PATH_MAX];
	snprintf(dir, sizeof dir, "%s", c->path);
	char *slash = strrchr(dir, '/');
	if (slash)
		*slash = 0;
	else
		snprintf(dir, sizeof dir, ".");
	snprintf(s->schedule_path, sizeof s->schedule_path, "%.900s/../controllers/schedules/%s", dir,
		 !strcmp(c->robot, "manta") ? "manta_forward.sched" : "fish_swim.sched");
}

/* On a bus, a frame sent before the board holds its socket is lost to it:
 * wait (at most 5 s) until the board's process has a socket open, then a
 * moment for its bind and filters.  A socket pair holds the frames. */
static void wait_socket(pid_t pid)
{
	char d[64];
	snprintf(d, sizeof d, "/proc/%d/fd", (int)pid);
	for (int i = 0; i < 500; i++) {
		DIR *dir = opendir(d);
		int found = 0;
		struct dirent *e;
		while (dir && !found && (e = readdir(dir))) {
			char p[128], l[64];
			snprintf(p, sizeof p, "%s/%.40s", d, e->d_name);
			ssize_t n = readlink(p, l, sizeof l - 1);
			found = n > 7 && !strncmp(l, "socket:", 7);
		}
		if (dir)
			closedir(dir);
		if (found || kill(pid, 0))
			break;
		usleep(10000);
	}
	usleep(50000);
}

/* The run's sink: the bridge's events reach the fault engine (on_event
 * triggers), and everything goes on to DDS when --dds is on. */
typedef struct test_sink {
	hf_scenario *sc;
	hil_sink dds;
	const char *iface;     /* bus.link_down takes it down and up (sc->link_real) */
} test_sink;

/* ip link set IF up|down, as the ioctl: 0, or -errno (EPERM without
 * CAP_NET_ADMIN). */
static int link_set(const char *iface, int up)
{
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return -errno;
	struct ifreq r;
	memset(&r, 0, sizeof r);
	snprintf(r.ifr_name, sizeof r.ifr_name, "%s", iface);
	int rc = ioctl(fd, SIOCGIFFLAGS, &r);
	if (rc == 0) {
		r.ifr_flags = (short)(up ? r.ifr_flags | IFF_UP : r.ifr_flags & ~IFF_UP);
		rc = ioctl(fd, SIOCSIFFLAGS, &r);
	}
	rc = rc ? -errno : 0;
	close(fd);
	return rc;
}

/* A bus.link_down activation ("NAME on" / "NAME off") on a real interface. */
static void link_event(test_sink *t, const char *what)
{
	const char *sp = strrchr(what, ' ');
	if (!sp || !t->iface || !t->sc->link_real)
		return;
	for (size_t i = 0; i < t->sc->n_faults; i++) {
		const hf_fault *f = &t->sc->f[i];
		if (strcmp(f->kind->name, "bus.link_down") || strncmp(what, f->name, (size_t)(sp - what)) ||
		    f->name[sp - what])
			continue;
		int up = !strcmp(sp + 1, "off"), rc = link_set(t->iface, up);
		if (rc) {   /* from here on the fault layer loses the frames itself */
			fprintf(stderr, "hil test: %s: ip link set %s %s: %s; the link is emulated from here on\n",
				f->name, t->iface, up ? "up" : "down", strerror(-rc));
			t->sc->link_real = 0;
		}
	}
}

static void ts_state(void *ctx, int64_t tick, double t_s, const double *y, size_t n)
{
	test_sink *t = ctx;
	if (t->dds.state)
		t->dds.state(t->dds.ctx, tick, t_s, y, n);
}

static void ts_stats(void *ctx, const hil_stats *st)
{
	test_sink *t = ctx;
	if (t->dds.stats)
		t->dds.stats(t->dds.ctx, st);
}

static void ts_event(void *ctx, int64_t tick, int kind, const char *what)
{
	test_sink *t = ctx;
	if (kind == HIL_EVK_FAULT)
		link_event(t, what);
	hf_on_event(t->sc, tick, kind, what);
	if (t->dds.event)
		t->dds.event(t->dds.ctx, tick, kind, what);
}

/* A controller that exits during the run (it crashed, or refused its
 * options) would leave a lockstep bridge waiting out a time-out at every
 * sync: a watcher sees it go and stops the run (SIGINT to the loop's thread,
 * which the loop takes as the end), and the run is reported not valid. */
typedef struct watcher {
	pid_t pid;
	pthread_t loop;
	atomic_int stop, exited;
	int status;
} watcher;

static void *watch_ctrl(void *arg)
{
	watcher *w = arg;
	while (!atomic_load(&w->stop)) {
		int st;
		pid_t r = waitpid(w->pid, &st, WNOHANG);
		if (r == w->pid) {
			w->status = st;
			atomic_store(&w->exited, 1);
			break;
		}
		usleep(20000);
	}
	/* again until the run ends: the loop may not have taken its handler yet */
	while (atomic_load(&w->exited) && !atomic_load(&w->stop)) {
		pthread_kill(w->loop, SIGINT);
		usleep(100000);
	}
	return NULL;
}

static void sig_nothing(int s)
{
	(void)s;
}

/* The scenario in the recording's manifest: its file, name, seed and every
 * fault activation ("scenario": {...} before the closing brace). */
static void add_to_manifest(const char *dir, const hf_scenario *s)
{
	char p[PATH_MAX], tmp[PATH_MAX];
	snprintf(p, sizeof p, "%.4000s/manifest.json", dir);
	snprintf(tmp, sizeof tmp, "%.4000s/manifest.json.part", dir);
	FILE *in = fopen(p, "r");
	if (!in)
		return;
	char *buf = NULL;
	size_t cap = 0, n = 0;
	for (;;) {
		if (n + 4096 > cap) {
			char *nb = realloc(buf, cap = cap ? 2 * cap : 65536);
			if (!nb)
				break;
			buf = nb;
		}
		size_t r = fread(buf + n, 1, cap - n, in);
		if (!r)
			break;
		n += r;
	}
	fclose(in);
	while (buf && n && (buf[n - 1] == '\n' || buf[n - 1] == ' '))
		n--;
	if (!buf || !n || buf[n - 1] != '}') {
		free(buf);
		return;
	}
	n--;
	while (n && (buf[n - 1] == '\n' || buf[n - 1] == ' '))
		n--;
	FILE *out = fopen(tmp, "w");
	if (!out) {
		free(buf);
		return;
	}
	fwrite(buf, 1, n, out);
	fprintf(out, ",\n  \"scenario\": {\"file\": ");
	hil_json_str(out, s->path);
	fprintf(out, ", \"name\": ");
	hil_json_str(out, s->name);
	fprintf(out, ", \"seed\": %llu, \"faults\": %zu, \"expectations\": %zu, \"activations\": ",
		(unsigned long long)s->seed, s->n_faults, s->n_expect);
	hf_json_activations(s, out);
	fprintf(out, ", \"activations_unlisted\": %llu}\n}\n", (unsigned long long)s->act_unlisted);
	free(buf);
	if (fclose(out) == 0)
		rename(tmp, p);
}

/* Do two recordings hold the same fault activations (events.csv)? */
static int same_activations(const char *a, const char *b)
{
	char p[2][PATH_MAX], l[2][256];
	snprintf(p[0], sizeof p[0], "%.4000s/events.csv", a);
	snprintf(p[1], sizeof p[1], "%.4000s/events.csv", b);
	FILE *f[2] = {fopen(p[0], "r"), fopen(p[1], "r")};
	int same = f[0] && f[1];
	while (same) {
		int got[2];
		for (int k = 0; k < 2; k++) {
			while ((got[k] = fgets(l[k], sizeof l[k], f[k]) != NULL) && !strstr(l[k], ",fault,"))
				;
		}
		if (got[0] != got[1] || (got[0] && strcmp(l[0], l[1])))
			same = 0;
		if (!got[0] || !got[1])
			break;
	}
	for (int k = 0; k < 2; k++)
		if (f[k])
			fclose(f[k]);
	return same;
}

/* One scenario: HIL_EXIT_OK (all held), _RUNTIME (one failed or the run
 * did), _BADINPUT. */
static int run_one(const test_opts *o, const char *path, FILE *junit, int multi)
{
	static hf_scenario sc;
	static hil_config c;
	hf_diag d;
	hil_cdiag cd;
	int rc = hf_scenario_read_set(path, o->sets, o->n_sets, &sc, &d);
	if (rc) {
		fprintf(stderr, "hil test: ");
		hf_diag_print(&d, stderr);
		hf_scenario_free(&sc);
		return HIL_EXIT_BADINPUT;
	}
	if ((rc = hil_config_load(sc.config_path, &c, &cd))) {
		if (cd.line > 0)
			fprintf(stderr, "hil test: %s: the scenario's config: %s:%d:%d: error: %s\n", path,
				cd.file, cd.line, cd.col, cd.msg);
		else
			fprintf(stderr, "hil test: %s: scenario.config: %s: %s\n", path, cd.file, cd.msg);
		hf_scenario_free(&sc);
		return HIL_EXIT_BADINPUT;
	}
	c.mode = o->replay ? HIL_REPLAY : sc.mode;
	sc.replay = o->replay != NULL;
	if (sc.seed_set)
		c.seed = sc.seed;
	if (sc.budget_set)
		c.miss_budget = sc.miss_budget;
	if ((rc = hf_scenario_bind(&sc, &c, &d))) {
		fprintf(stderr, "hil test: ");
		hf_diag_print(&d, stderr);
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	default_schedule(&sc, &c);
	if (o->check) {
		printf("%s: %s, %s, %g s, seed %llu, schedule %s\n", path, c.robot, hil_mode_name(sc.mode),
		       sc.duration_s, (unsigned long long)c.seed, sc.schedule_path);
		for (size_t i = 0; i < sc.n_faults; i++)
			printf("  fault %-16s %s (line %d)\n", sc.f[i].name, sc.f[i].kind->name, sc.f[i].line);
		for (size_t i = 0; i < sc.n_expect; i++)
			printf("  expect %s (line %d)\n", sc.e[i].name, sc.e[i].line);
		rc = HIL_EXIT_OK;
		goto out;
	}
	if (access(sc.schedule_path, R_OK) && !(o->ctrl && !strcmp(o->ctrl, "none"))) {
		fprintf(stderr, "hil test: %s: scenario.schedule: %s: %s\n", path, sc.schedule_path, strerror(errno));
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	char dir[PATH_MAX];
	const char *base = o->out ? o->out : "out/test";
	if (multi || !o->out)
		snprintf(dir, sizeof dir, "%s/%s%s", base, sc.name, o->replay ? "-replay" : "");
	else
		snprintf(dir, sizeof dir, "%s", base);
	if (mkdirs(dir)) {
		fprintf(stderr, "hil test: --out %s: %s\n", dir, strerror(errno));
		rc = HIL_EXIT_BADINPUT;
		goto out;
	}
	int sv[2] = {-1, -1};
	if (!o->iface && !o->replay) {
		if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, sv)) {
			fprintf(stderr, "hil test: socketpair: %s\n", strerror(errno));
			rc = HIL_EXIT_RUNTIME;
			goto out;
		}
		int big = 1 << 20;
		setsockopt(sv[0], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
		setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
	}
	if (!o->quiet)
		fprintf(stderr, "hil test: %s: %s, %s, %.3g s, seed %llu, %zu faults, %zu expectations -> %s\n",
			sc.name, c.robot, hil_mode_name(c.mode), sc.duration_s, (unsigned long long)c.seed,
			sc.n_faults, sc.n_expect, dir);
	pid_t ctrl = o->replay ? 0 : start_ctrl(o, &c, &sc, sv[1], dir);
	if (sv[1] >= 0)
		close(sv[1]);
	if (ctrl > 0 && o->iface)
		wait_socket(ctrl);
	if (ctrl < 0) {
		fprintf(stderr, "hil test: cannot start the controller: %s\n", strerror(errno));
		if (sv[0] >= 0)
			close(sv[0]);
		rc = HIL_EXIT_RUNTIME;
		goto out;
	}
	hil_faults h;
	hf_hooks(&sc, &h);
	hil_run_opts ro = {.out_dir = dir, .iface = o->iface, .duration_s = sc.duration_s, .mode_set = 1,
			   .replay_dir = o->replay,
			   .mode = c.mode, .bus_fd = sv[0] >= 0 ? sv[0] : 0, .faults = &h,
			   .progress = !o->quiet && isatty(2), .quiet = 1};
	static hil_stats st;
	memset(&st, 0, sizeof st);
	hil_dds *dd = NULL;
	static test_sink tsink;
	tsink = (test_sink){.sc = &sc, .iface = o->iface};
	/* bus.link_down on a real interface, as root: the interface itself */
	sc.link_real = 0;
	for (size_t i = 0; o->iface && !o->replay && geteuid() == 0 && i < sc.n_faults; i++)
		sc.link_real |= !strcmp(sc.f[i].kind->name, "bus.link_down");
	if (o->dds) {
		static double eff[HIL_DDS_MAX_PORTS];
		hil_dds_efforts(&c, eff);
		/* stamps in simulated time unless realtime (rt/clock then), as hil run's default */
		hil_dds_opts dopt = {.robot = c.robot, .domain = o->domain, .out = c.ops->out,
				     .n_out = c.ops->n_out, .sim_time = c.mode != HIL_REALTIME,
				     .rate_hz = c.rate_hz, .effort_per_unit = eff};
		if (hil_dds_start(&dd, &dopt) == 0) {
			char man[1200];
			snprintf(man, sizeof man, "{\"robot\":\"%s\",\"plant\":\"%s\",\"config\":\"%.500s\","
				 "\"mode\":\"%s\",\"rate_hz\":%g,\"seed\":%llu,\"scenario\":\"%.400s\"}",
				 c.robot, c.plant, c.path, hil_mode_name(c.mode), c.rate_hz,
				 (unsigned long long)c.seed, sc.path);
			hil_dds_publish_manifest(dd, man);
			tsink.dds = hil_dds_sink(dd);
		} else {
			fprintf(stderr, "hil test: --dds: no DDS participant; the run goes on without it\n");
		}
	}
	ro.sink = (hil_sink){.ctx = &tsink, .state = ts_state, .stats = ts_stats, .event = ts_event};
	static watcher wch;
	pthread_t wth;
	int watching = 0;
	if (ctrl > 0) {
		signal(SIGINT, sig_nothing);   /* until hil_run takes it: never the default's end */
		wch.pid = ctrl, wch.loop = pthread_self(), wch.status = 0;
		atomic_store(&wch.stop, 0);
		atomic_store(&wch.exited, 0);
		watching = pthread_create(&wth, NULL, watch_ctrl, &wch) == 0;
	}
	double t0 = mono_s();
	int run_rc = hil_run(&c, &ro, &st);
	if (watching) {
		atomic_store(&wch.stop, 1);
		pthread_join(wth, NULL);
	}
	int ctrl_gone = watching && atomic_load(&wch.exited);
	if (dd) {
		hil_dds_report rep;
		hil_dds_stop(dd, &rep);
		if (!o->quiet)
			fprintf(stderr, "hil test: dds: %llu events published, %llu dropped in the ring\n",
				(unsigned long long)rep.events_pushed, (unsigned long long)rep.events_dropped);
	}
	double wall = mono_s() - t0;
	if (ctrl > 0 && !ctrl_gone) {
		kill(ctrl, SIGTERM);
		int status;
		waitpid(ctrl, &status, 0);
	}
	if (sv[0] >= 0)
		close(sv[0]);
	char why[256] = "";
	int valid = hil_realtime_valid(&c, &st, why, sizeof why);
	if (run_rc < 0 && valid) {
		valid = 0;
		snprintf(why, sizeof why, "the run failed (%s)", strerror(-run_rc));
	}
	if (ctrl_gone && valid) {
		valid = 0;
		if (WIFEXITED(wch.status))
			snprintf(why, sizeof why, "the controller exited with status %d after %llu ticks (%.120s/"
						  "controller.txt)", WEXITSTATUS(wch.status),
				 (unsigned long long)st.ticks, dir);
		else
			snprintf(why, sizeof why, "the controller died of signal %d after %llu ticks (%.120s/"
						  "controller.txt)", WIFSIGNALED(wch.status) ? WTERMSIG(wch.status) : 0,
				 (unsigned long long)st.ticks, dir);
	}
	if (st.ticks == 0 && valid) {
		valid = 0;
		snprintf(why, sizeof why, "no tick ran (did the controller answer? %.150s/controller.txt)", dir);
	}
	if (o->replay && valid && !same_activations(o->replay, dir)) {
		valid = 0;
		snprintf(why, sizeof why, "the replay's fault activations differ from %.120s/events.csv (a "
					  "trigger on what the bridge sent, which a replay does not send)", o->replay);
	}
	int failed = hf_finish(&sc, &st, valid, why);
	add_to_manifest(dir, &sc);
	char vp[PATH_MAX];
	snprintf(vp, sizeof vp, "%.4000s/verdict.json", dir);
	FILE *vf = fopen(vp, "w");
	if (vf) {
		hf_json(&sc, &st, valid, vf);
		fclose(vf);
	}
	if (o->json)
		hf_json(&sc, &st, valid, stdout);
	if (!o->quiet) {
		printf("== %s (%s): %s in %.2f s, %llu ticks, lockstep time-outs %llu, overruns %llu\n", sc.name, path,
		       !valid ? "NOT A VALID RUN" : failed ? "FAIL" : "PASS", wall, (unsigned long long)st.ticks,
		       (unsigned long long)st.lockstep_timeouts, (unsigned long long)st.overruns);
		if (!valid)
			printf("   not valid: %s\n", why);
		hf_report(&sc, stdout);
		unsigned long long rej = 0;
		for (int r = 0; r < HIL_REJ_N; r++)
			rej += st.rejects[r];
		printf("frames: received %llu = applied %llu + rejected %llu + dropped by a fault %llu - added by a "
		       "fault %llu (+ %llu after the end, %llu overflowed); sent %llu (%llu kept off by a fault, "
		       "%llu added by one, %llu not encoded)\n",
		       (unsigned long long)st.rx_frames, (unsigned long long)st.rx_applied, rej,
		       (unsigned long long)st.rx_fault_dropped, (unsigned long long)st.rx_fault_added,
		       (unsigned long long)st.rx_after_end, (unsigned long long)st.rx_overflow,
		       (unsigned long long)st.tx_frames, (unsigned long long)st.tx_fault_dropped,
		       (unsigned long long)st.tx_fault_added, (unsigned long long)st.tx_encode_errors);
	}
	if (junit)
		hf_junit_suite(&sc, valid, why, wall, junit);
	rc = (!valid || failed || run_rc < 0) ? HIL_EXIT_RUNTIME : HIL_EXIT_OK;
out:
	hf_scenario_free(&sc);
	hil_config_free(&c);
	return rc;
}

int cmd_test(int argc, char **argv)
{
	test_opts o = {0};
	const char *files[256];
	size_t n = 0;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		const char **dst = !strcmp(a, "--iface") ? &o.iface : !strcmp(a, "--ctrl") ? &o.ctrl
				 : !strcmp(a, "--out") ? &o.out : !strcmp(a, "--junit") ? &o.junit
				 : !strcmp(a, "--replay") ? &o.replay : NULL;
		if (dst) {
			if (i + 1 >= argc) {
				fprintf(stderr, "hil test: %s needs a value (hil test --help)\n", a);
				return HIL_EXIT_BADINPUT;
			}
			*dst = argv[++i];
		} else if (!strcmp(a, "--set")) {
			if (i + 1 >= argc || o.n_sets == sizeof o.sets / sizeof o.sets[0]) {
				fprintf(stderr, "hil test: --set needs PATH=VALUE (at most %zu; hil test --help)\n",
					sizeof o.sets / sizeof o.sets[0]);
				return HIL_EXIT_BADINPUT;
			}
			o.sets[o.n_sets++] = argv[++i];
		} else if (!strcmp(a, "--dds")) {
			o.dds = 1;
		} else if (!strcmp(a, "--domain")) {
			double dv;
			if (i + 1 >= argc || hil_cmd_num(argv[i + 1], 0, 232, &dv) || dv != (int)dv) {
				fprintf(stderr, "hil test: --domain: a DDS domain id, 0-232\n");
				return HIL_EXIT_BADINPUT;
			}
			o.domain = (int)dv;
			i++;
		} else if (!strcmp(a, "--check")) {
			o.check = 1;
		} else if (!strcmp(a, "--json")) {
			o.json = 1;
		} else if (!strcmp(a, "--quiet")) {
			o.quiet = 1;
		} else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
			fputs(test_help, stdout);
			return HIL_EXIT_OK;
		} else if (a[0] == '-') {
			fprintf(stderr, "hil test: unknown option %s (hil test --help)\n", a);
			return HIL_EXIT_BADINPUT;
		} else if (n < sizeof files / sizeof files[0]) {
			files[n++] = a;
		} else {
			fprintf(stderr, "hil test: at most %zu scenarios a run\n", sizeof files / sizeof files[0]);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!n) {
		fprintf(stderr, "hil test: no scenario given (hil test --help)\n");
		return HIL_EXIT_BADINPUT;
	}
	if (o.replay && (n > 1 || o.iface || o.ctrl)) {
		fprintf(stderr, "hil test: --replay judges one recording of one scenario (no --iface, --ctrl)\n");
		return HIL_EXIT_BADINPUT;
	}
	if (o.ctrl && !strcmp(o.ctrl, "none") && !o.iface) {
		fprintf(stderr, "hil test: --ctrl none needs --iface (a real board on a bus)\n");
		return HIL_EXIT_BADINPUT;
	}
	FILE *junit = NULL;
	char jtmp[PATH_MAX];
	if (o.junit) {
		snprintf(jtmp, sizeof jtmp, "%s.part", o.junit);
		if (!(junit = fopen(jtmp, "w"))) {
			fprintf(stderr, "hil test: --junit %s: %s\n", o.junit, strerror(errno));
			return HIL_EXIT_BADINPUT;
		}
		fprintf(junit, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"hil test\">\n");
	}
	int worst = HIL_EXIT_OK, passed = 0, failed = 0, bad = 0;
	for (size_t i = 0; i < n; i++) {
		int rc = run_one(&o, files[i], junit, n > 1);
		passed += rc == HIL_EXIT_OK, failed += rc == HIL_EXIT_RUNTIME, bad += rc == HIL_EXIT_BADINPUT;
		if (rc == HIL_EXIT_BADINPUT || (rc == HIL_EXIT_RUNTIME && worst == HIL_EXIT_OK))
			worst = rc;
	}
	if (junit) {
		fprintf(junit, "</testsuites>\n");
		if (fclose(junit) || rename(jtmp, o.junit)) {
			fprintf(stderr, "hil test: --junit %s: %s\n", o.junit, strerror(errno));
			return HIL_EXIT_RUNTIME;
		}
	}
	if (n > 1 && !o.quiet && o.check)
		printf("hil test: %d scenario(s) read and checked, %d not\n", passed, bad);
	else if (n > 1 && !o.quiet)
		printf("hil test: %d scenario(s) passed, %d failed, %d not read\n", passed, failed, bad);
	return worst;
}
