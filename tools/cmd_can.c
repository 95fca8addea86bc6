/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_can.c - `hil can dump|send|play`: the project's own SocketCAN peer,
 * speaking candump's log format, so that its transport can be checked
 * against can-utils frame for frame.
 */
#include "can.h"
#include "hil_cmd.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static volatile sig_atomic_t stop_req;

static void on_signal(int sig)
{
	(void)sig;
	stop_req = 1;
}

static int wants_help(int argc, char **argv)
{
	for (int i = 1; i < argc; i++)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
			return 1;
	return 0;
}

static int64_t now_ns(clockid_t c)
{
	struct timespec ts;
	clock_gettime(c, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int open_iface_f(can_sock *s, const char *iface, int fd, const char *me, can_tx_policy pol,
			const can_idfilter *flt, size_t n_flt)
{
	can_sock_opts o;
	can_sock_opts_default(&o);
	if (n_flt)
		memcpy(o.filters, flt, n_flt * sizeof *flt);
	o.n_filters = n_flt;
	o.fd_frames = fd;
	o.tx_policy = pol;
	o.rcvbuf = 4 << 20;
	int rc = can_sock_open(s, iface, &o);
	if (rc)
		fprintf(stderr, "%s: cannot open CAN interface %s: %s\n", me, iface, strerror(-rc));
	return rc;
}

static int open_iface(can_sock *s, const char *iface, int fd, const char *me, can_tx_policy pol)
{
	return open_iface_f(s, iface, fd, me, pol, NULL, 0);
}

/* "ID:MASK" in hex; 8 digits of ID make it a 29-bit filter. */
static int parse_filter(const char *arg, can_idfilter *f)
{
	const char *colon = strchr(arg, ':');
	char *end;
	if (!colon)
		return -EINVAL;
	unsigned long id = strtoul(arg, &end, 16);
	if (end != colon)
		return -EINVAL;
	unsigned long mask = strtoul(colon + 1, &end, 16);
	if (*end || colon == arg)
		return -EINVAL;
	f->ext = (colon - arg) == 8 || id > 0x7ff;
	if (id > 0x1fffffff || mask > 0x1fffffff)
		return -EINVAL;
	f->id = (uint32_t)id;
	f->mask = (uint32_t)mask;
	return 0;
}

static void print_stats(const char *me, const can_sock *s)
{
	const can_sock_stats *st = &s->st;
	fprintf(stderr,
		"%s: %s: rx %llu, tx %llu, error frames %llu, kernel rx drops %llu, tx full %llu, "
		"tx dropped %llu, link down %llu, bus %s\n",
		me, s->ifname, (unsigned long long)st->rx_frames, (unsigned long long)st->tx_frames,
		(unsigned long long)st->rx_errors, (unsigned long long)st->rx_dropped,
		(unsigned long long)st->tx_enobufs, (unsigned long long)st->tx_dropped,
		(unsigned long long)st->link_down, can_bus_state_name(s->state));
}

/* ----------------------------------------------------------------- dump */

static const char dump_help[] =
	"usage: hil can dump IFACE [--filter ID:MASK]... [--count N] [--timeout S] [--stats]\n"
	"\n"
	"Prints every frame received on CAN interface IFACE as a candump -L line\n"
	"(\"(sec.usec) IFACE ID#DATA\") with the kernel's receive time stamp, so the\n"
	"output can be replayed with canplayer or decoded with `hil dbc decode`.\n"
	"Error frames are printed too, and each change of bus state (error-warning,\n"
	"error-passive, bus-off) and of the link (down, up) is reported on stderr.\n"
	"Frames the kernel dropped because the socket queue was full are counted.\n"
	"\n"
	"  --filter ID:MASK  receive only frames with (id & MASK) == (ID & MASK), in\n"
	"                hex as candump's vcan0,ID:MASK; an 8-digit ID is a 29-bit id.\n"
	"                Up to 64 filters; a frame passes when any matches.  Error\n"
	"                frames always pass.\n"
	"  --count N     stop after N frames\n"
	"  --timeout S   stop after S seconds without a frame (default: never)\n"
	"  --stats       print the socket's counters on stderr at the end\n"
	"\n"
	"example:  hil can dump vcan0 --count 10 > frames.log\n";

static void report_changes(const char *me, can_sock *s, can_bus_state *st, int *up, uint64_t *drops)
{
	if (s->state != *st) {
		fprintf(stderr, "%s: %s: bus state %s -> %s\n", me, s->ifname, can_bus_state_name(*st),
			can_bus_state_name(s->state));
		*st = s->state;
	}
	if (s->link_up != *up) {
		fprintf(stderr, "%s: %s: link %s\n", me, s->ifname, s->link_up ? "up" : "down");
		*up = s->link_up;
	}
	if (s->st.rx_dropped != *drops) {
		fprintf(stderr, "%s: %s: kernel dropped %llu frames (socket queue full)\n", me, s->ifname,
			(unsigned long long)(s->st.rx_dropped - *drops));
		*drops = s->st.rx_dropped;
	}
}

int cmd_can_dump(int argc, char **argv)
{
	const char *iface = NULL;
	long count = 0;
	double timeout_s = 0;
	int stats = 0;
	can_idfilter flt[CAN_MAX_FILTERS];
	size_t n_flt = 0;
	if (wants_help(argc, argv)) {
		fputs(dump_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--count") && i + 1 < argc)
			count = strtol(argv[++i], NULL, 10);
		else if (!strcmp(argv[i], "--timeout") && i + 1 < argc)
			timeout_s = strtod(argv[++i], NULL);
		else if (!strcmp(argv[i], "--stats"))
			stats = 1;
		else if (!strcmp(argv[i], "--filter") && i + 1 < argc) {
			if (n_flt == CAN_MAX_FILTERS || parse_filter(argv[++i], &flt[n_flt++])) {
				fprintf(stderr, "%s: --filter '%s': want hex ID:MASK (at most %d)\n", argv[0],
					argv[i], CAN_MAX_FILTERS);
				return HIL_EXIT_BADINPUT;
			}
		} else if (argv[i][0] != '-' && !iface)
			iface = argv[i];
		else {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], argv[i], dump_help);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!iface) {
		fprintf(stderr, "%s: which interface?\n\n%s", argv[0], dump_help);
		return HIL_EXIT_BADINPUT;
	}
	can_sock s;
	if (open_iface_f(&s, iface, 1, argv[0], CAN_TX_DROP, flt, n_flt))
		return HIL_EXIT_RUNTIME;
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	can_bus_state st = s.state;
	int up = s.link_up;
	uint64_t drops = 0;
	long n = 0;
	int64_t last = now_ns(CLOCK_MONOTONIC);
	while (!stop_req && (count <= 0 || n < count)) {
		can_msg f;
		int rc = can_sock_wait(&s, 100);
		while (rc >= 0 && (count <= 0 || n < count) && (rc = can_sock_recv(&s, &f)) == 1) {
			char line[256];
			can_log_format(&f, iface, line, sizeof line);
			puts(line);
			n++;
			/* after each frame: two error frames in one batch are two transitions */
			report_changes(argv[0], &s, &st, &up, &drops);
			last = now_ns(CLOCK_MONOTONIC);
		}
		fflush(stdout);
		if (rc < 0 || !s.link_up)
			can_sock_check_link(&s);
		report_changes(argv[0], &s, &st, &up, &drops);
		if (timeout_s > 0 && (double)(now_ns(CLOCK_MONOTONIC) - last) * 1e-9 > timeout_s)
			break;
	}
	if (stats)
		print_stats(argv[0], &s);
	can_sock_close(&s);
	return HIL_EXIT_OK;
}

/* ------------------------------------------------------------ send/play */

static const char play_help[] =
	"usage: hil can play IFACE [LOG|-] [--timing] [--loop N] [--stats]\n"
	"       hil can send IFACE ID#DATA...\n"
	"\n"
	"`play` sends the frames of a candump -L log (or bare ID#DATA lines) on\n"
	"IFACE, whatever interface the log names.  Without --timing frames go out\n"
	"back to back; with --timing the gaps between their time stamps are kept.\n"
	"A full transmit queue is waited out (frames are kept, never dropped), and\n"
	"lines that are not frames are reported as FILE:LINE:COL and make the exit\n"
	"status 2.  `send` sends the frames given on the command line, as cansend.\n"
	"\n"
	"  --timing   keep the log's timing\n"
	"  --loop N   play the log N times\n"
	"  --stats    print the socket's counters on stderr at the end\n"
	"\n"
	"examples:  hil can send vcan0 123#DEADBEEF 456##1112233\n"
	"           hil can play vcan0 run/can.log --timing\n";

/* Send f, waiting out a full queue (the backlog policy keeps it). */
static int send_kept(can_sock *s, const can_msg *f)
{
	int rc = can_sock_send(s, f);
	if (rc < 0)
		return rc;
	while (can_sock_flush(s) > 0) {
		if (stop_req)
			return -EINTR;
		if (!s->link_up)
			return -ENETDOWN;
		struct timespec ts = {0, 50000};
		nanosleep(&ts, NULL);
	}
	return 0;
}

static void sleep_until(int64_t t_ns)
{
	struct timespec ts = {.tv_sec = t_ns / 1000000000, .tv_nsec = t_ns % 1000000000};
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !stop_req)
		;
}

static int play_file(can_sock *s, FILE *in, const char *name, int timing, long *n_bad)
{
	char line[512];
	int lineno = 0;
	int64_t t0_log = -1, t0 = now_ns(CLOCK_MONOTONIC);
	while (!stop_req && fgets(line, sizeof line, in)) {
		lineno++;
		line[strcspn(line, "\r\n")] = 0;
		const char *p = line + strspn(line, " \t");
		if (!*p || *p == '#')
			continue;
		can_msg f;
		can_diag d = {0};
		if (can_log_parse(line, &f, NULL, 0, &d)) {
			fprintf(stderr, "%s:%d:%d: error: %s\n", name, lineno, d.col, d.msg);
			(*n_bad)++;
			continue;
		}
		if (timing && f.t_ns >= 0) {
			if (t0_log < 0)
				t0_log = f.t_ns;
			sleep_until(t0 + (f.t_ns - t0_log));
		}
		int rc = send_kept(s, &f);
		if (rc == -EINVAL) {
			fprintf(stderr, "%s:%d: error: frame not valid on %s\n", name, lineno, s->ifname);
			(*n_bad)++;
		} else if (rc < 0) {
			fprintf(stderr, "%s:%d: send failed: %s\n", name, lineno, strerror(-rc));
			return HIL_EXIT_RUNTIME;
		}
	}
	return 0;
}

int cmd_can_play(int argc, char **argv)
{
	const char *iface = NULL, *log = NULL;
	int timing = 0, stats = 0, rc = 0;
	long loops = 1, n_bad = 0;
	if (wants_help(argc, argv)) {
		fputs(play_help, stdout);
		return HIL_EXIT_OK;
	}
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--timing"))
			timing = 1;
		else if (!strcmp(argv[i], "--stats"))
			stats = 1;
		else if (!strcmp(argv[i], "--loop") && i + 1 < argc)
			loops = strtol(argv[++i], NULL, 10);
		else if (!iface && argv[i][0] != '-')
			iface = argv[i];
		else if (!log && (argv[i][0] != '-' || !strcmp(argv[i], "-")))
			log = argv[i];
		else {
			fprintf(stderr, "%s: unexpected argument '%s'\n\n%s", argv[0], argv[i], play_help);
			return HIL_EXIT_BADINPUT;
		}
	}
	if (!iface) {
		fprintf(stderr, "%s: which interface?\n\n%s", argv[0], play_help);
		return HIL_EXIT_BADINPUT;
	}
	can_sock s;
	if (open_iface(&s, iface, 1, argv[0], CAN_TX_QUEUE))
		return HIL_EXIT_RUNTIME;
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	for (long k = 0; k < loops && !rc && !stop_req; k++) {
		FILE *in = (!log || !strcmp(log, "-")) ? stdin : fopen(log, "r");
		if (!in) {
			fprintf(stderr, "%s: cannot open %s: %s\n", argv[0], log, strerror(errno));
			rc = HIL_EXIT_BADINPUT;
			break;
		}
		rc = play_file(&s, in, in == stdin ? "<stdin>" : log, timing, &n_bad);
		if (in != stdin)
			fclose(in);
	}
	if (stats)
		print_stats(argv[0], &s);
	can_sock_close(&s);
	return rc ? rc : n_bad ? HIL_EXIT_BADINPUT : HIL_EXIT_OK;
}

int cmd_can_send(int argc, char **argv)
{
	if (wants_help(argc, argv) || argc < 3) {
		fputs(play_help, argc < 3 && !wants_help(argc, argv) ? stderr : stdout);
		return wants_help(argc, argv) ? HIL_EXIT_OK : HIL_EXIT_BADINPUT;
	}
	can_msg f[64];
	int n = 0;
	for (int i = 2; i < argc && n < 64; i++, n++) {
		can_diag d = {0};
		if (can_frame_parse(argv[i], &f[n], &d)) {
			fprintf(stderr, "%s: '%s': column %d: %s\n", argv[0], argv[i], d.col, d.msg);
			return HIL_EXIT_BADINPUT;
		}
	}
	can_sock s;
	if (open_iface(&s, argv[1], 1, argv[0], CAN_TX_QUEUE))
		return HIL_EXIT_RUNTIME;
	int rc = 0;
	for (int i = 0; i < n && !rc; i++)
		rc = send_kept(&s, &f[i]);
	can_sock_close(&s);
	if (rc) {
		fprintf(stderr, "%s: send on %s failed: %s\n", argv[0], argv[1], strerror(-rc));
		return rc == -EINVAL ? HIL_EXIT_BADINPUT : HIL_EXIT_RUNTIME;
	}
	return HIL_EXIT_OK;
}
