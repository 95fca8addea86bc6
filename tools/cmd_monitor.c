/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * cmd_monitor.c - `hil monitor`: subscribe to a bridge's DDS topics and
 * show them live, or print them as CSV/JSON lines for scripts.  Counts the
 * samples missed (sequence gaps in the project topics) and late (requested
 * deadline missed), and the publish-to-receive latency.
 */
#include "hil_cmd.h"
#include "hil_dds.h"
#include "hil_dds_wire.h"

#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define LAT_BUCKETS 100000 /* 1 us buckets up to 100 ms */
#define TAKE_MAX 64
#define N_EVENTS_SHOWN 6

typedef enum out_mode { OUT_VIEW = 0, OUT_CSV, OUT_JSON } out_mode;

typedef struct mon_opts {
	const char *robot, *partition;
	int domain;
	out_mode mode;
	long count;         /* stop after this many samples (0: no limit) */
	double duration_s;  /* stop after this long (0: no limit) */
	int quiet;          /* no per-sample lines, only the summary */
	double poll_ms;     /* take at most this often (0: as samples arrive) */
} mon_opts;

typedef struct lat_histo {
	uint64_t n, over;
	int64_t max_us;
	uint32_t *b;
} lat_histo;

typedef struct topic_mon {
	dds_entity_t reader, cond;
	char name[160];
	uint64_t received, missing, late, last_seq, rate_n;
	double rate_hz;
	int have_seq;
	lat_histo lat;       /* source time stamp -> receive [us] */
	int header_done;
} topic_mon;

typedef struct mon {
	mon_opts o;
	dds_entity_t participant, subscriber, waitset, pub_reader;
	topic_mon t[HIL_DDS_N_TOPICS];
	uint64_t total, writers_seen;
	int64_t t0_ns, last_rate_ns, last_view_ns;
	/* the latest of each, for the live view */
	sensor_msgs_msg_dds__Imu_ imu;
	geometry_msgs_msg_dds__PoseStamped_ pose;
	geometry_msgs_msg_dds__TwistStamped_ twist;
	char joints[512];
	/* every joint's latest values: joint_states comes in groups (one message
	 * per set of known fields), so the view joins them by name */
	unsigned n_j;
	char j_name[16][32];
	double j_v[16][3];
	unsigned char j_has[16][3];
	hil_msg_dds__LoopStats_ loop;
	hil_msg_dds__CanStats_ can;
	char can_rejects[256];
	char events[N_EVENTS_SHOWN][160];
	unsigned n_events;
	char manifest_ports[256];
	int have[HIL_DDS_N_TOPICS];
} mon;

static volatile sig_atomic_t g_stop;

static void on_signal(int s)
{
	(void)s;
	g_stop = 1;
}

static int64_t now_ns(clockid_t c)
{
	struct timespec ts;
	clock_gettime(c, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static double time_s(builtin_interfaces_msg_dds__Time_ t)
{
	return (double)t.sec + (double)t.nanosec * 1e-9;
}

static void lat_add(lat_histo *h, int64_t us)
{
	if (us < 0)
		us = 0;
	h->n++;
	if (us > h->max_us)
		h->max_us = us;
	if (us >= LAT_BUCKETS)
		h->over++;
	else
		h->b[us]++;
}

static double lat_pct(const lat_histo *h, double p)
{
	if (!h->n)
		return 0;
	uint64_t want = (uint64_t)(p * (double)h->n), acc = 0;
	for (int64_t i = 0; i < LAT_BUCKETS; i++) {
		acc += h->b[i];
		if (acc > want)
			return (double)i + 0.5;
	}
	return (double)h->max_us;
}

/* --------------------------------------------------------------- usage */

static void usage(FILE *f, const char *prog)
{
	fprintf(f,
		"usage: %s [--robot NAME] [--domain N] [--partition P] [--csv|--json]\n"
		"          [--count N] [--duration S] [--quiet] [--poll-ms MS]\n"
		"\n"
		"Subscribe to a bridge's topics rt/NAME/{imu,pose,twist,joint_states,state,\n"
		"loop_stats,can_stats,events,manifest} and show them.\n"
		"\n"
		"  --robot NAME     the robot name in the topics (default manta)\n"
		"  --domain N       DDS domain id (default: Cyclone's default, 0)\n"
		"  --partition P    the partition the bridge publishes in (default: none)\n"
		"  (default)        a live view refreshed 5 times a second: pose, twist,\n"
		"                   joints, loop and CAN statistics, the last events\n"
		"  --json           one JSON object per sample on stdout ({\"topic\":...}),\n"
		"                   remote writers as {\"topic\":\"discovery\",...}, and at the\n"
		"                   end one {\"summary\":TOPIC,...} line per topic\n"
		"  --csv            one CSV line per sample: topic,recv_s,stamp_s,fields...\n"
		"                   (a '# topic,...' header line before a topic's first)\n"
		"  --count N        stop after N samples of any topic\n"
		"  --duration S     stop after S seconds (default: until Ctrl-C)\n"
		"  --quiet          with --json/--csv: only the summary\n"
		"  --poll-ms MS     take the samples at most every MS ms (default 0: as\n"
		"                   they arrive); beside the bridge on a busy or single\n"
		"                   CPU (the vcan sandbox) the monitor then wakes less\n"
		"                   often and leaves the CPU to the loop and the board; the\n"
		"                   readers keep 1024 samples a topic, and the latency\n"
		"                   then includes up to MS ms of waiting\n"
		"\n"
		"Missing samples are sequence gaps of the project topics (state, stats,\n"
		"events); late samples are deadlines missed (%d ms without a sample).\n"
		"Latency is the DDS source time stamp to reception (same clock only on\n"
		"one machine).  The Cyclone configuration comes from CYCLONEDDS_URI, e.g.\n"
		"  CYCLONEDDS_URI=file://$PWD/configs/cyclonedds-local.xml %s --json\n"
		"\n"
		"Exit status: 0, 1 on a DDS failure, 2 on bad options.\n",
		prog, HIL_DDS_READER_DEADLINE_MS, prog);
}

static int parse(int argc, char **argv, mon_opts *o)
{
	static const struct option lo[] = {
		{"robot", required_argument, NULL, 'r'}, {"domain", required_argument, NULL, 'd'},
		{"partition", required_argument, NULL, 'p'}, {"csv", no_argument, NULL, 'c'},
		{"json", no_argument, NULL, 'j'}, {"count", required_argument, NULL, 'n'},
		{"duration", required_argument, NULL, 't'}, {"quiet", no_argument, NULL, 'q'},
		{"poll-ms", required_argument, NULL, 'P'},
		{"help", no_argument, NULL, 'h'}, {NULL, 0, NULL, 0},
	};
	char *end;
	int c;
	*o = (mon_opts){.robot = "manta", .domain = -1};
	optind = 1;
	while ((c = getopt_long(argc, argv, "r:d:p:cjn:t:qh", lo, NULL)) != -1) {
		switch (c) {
		case 'r': o->robot = optarg; break;
		case 'p': o->partition = optarg; break;
		case 'c': o->mode = OUT_CSV; break;
		case 'j': o->mode = OUT_JSON; break;
		case 'q': o->quiet = 1; break;
		case 'h': usage(stdout, argv[0]); return 1;
		case 'd':
			o->domain = (int)strtol(optarg, &end, 10);
			if (*end || o->domain < 0 || o->domain > 232)
				goto bad;
			break;
		case 'n':
			o->count = strtol(optarg, &end, 10);
			if (*end || o->count < 0)
				goto bad;
			break;
		case 't':
			o->duration_s = strtod(optarg, &end);
			if (*end || !(o->duration_s >= 0))
				goto bad;
			break;
		case 'P':
			o->poll_ms = strtod(optarg, &end);
			if (*end || !(o->poll_ms >= 0 && o->poll_ms <= 1000))
				goto bad;
			break;
		default: usage(stderr, argv[0]); return -EINVAL;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", argv[0], argv[optind]);
		return -EINVAL;
	}
	if (!*o->robot || strlen(o->robot) > 63) {
		fprintf(stderr, "%s: --robot: a name of 1..63 characters\n", argv[0]);
		return -EINVAL;
	}
	return 0;
bad:
	fprintf(stderr, "%s: bad value '%s' for --%s\n", argv[0], optarg,
		c == 'd' ? "domain (0..232)" : c == 'n' ? "count" : c == 'P' ? "poll-ms (0..1000)" : "duration");
	return -EINVAL;
}

/* ------------------------------------------------------------- output */


static void json_arr(FILE *f, const double *v, uint32_t n)
{
	fputc('[', f);
	for (uint32_t i = 0; i < n; i++)
		fprintf(f, "%s%.9g", i ? "," : "", v[i]);
	fputc(']', f);
}

static void json_strs(FILE *f, char **v, uint32_t n)
{
	fputc('[', f);
	for (uint32_t i = 0; i < n; i++) {
		if (i)
			fputc(',', f);
		hil_json_str(f, v[i]);
	}
	fputc(']', f);
}

static void csv_head(mon *m, hil_dds_topic t, const char *fields)
{
	if (m->t[t].header_done)
		return;
	m->t[t].header_done = 1;
	printf("# topic,recv_s,stamp_s,%s\n", fields);
}

/* One line for a sample of topic t. */
static void print_sample(mon *m, hil_dds_topic t, const void *s, double recv_s)
{
	int js = m->o.mode == OUT_JSON;
	switch (t) {
	case HIL_DDS_IMU: {
		const sensor_msgs_msg_dds__Imu_ *x = s;
		const geometry_msgs_msg_dds__Quaternion_ *q = &x->orientation;
		const geometry_msgs_msg_dds__Vector3_ *w = &x->angular_velocity, *a = &x->linear_acceleration;
		if (js)
			printf("{\"topic\":\"imu\",\"recv\":%.6f,\"stamp\":%.6f,\"frame\":\"%s\",\"q\":[%.9g,%.9g,%.9g,%.9g],"
			       "\"w\":[%.9g,%.9g,%.9g],\"a\":[%.9g,%.9g,%.9g]}\n",
			       recv_s, time_s(x->header.stamp), x->header.frame_id, q->x, q->y, q->z, q->w,
			       w->x, w->y, w->z, a->x, a->y, a->z);
		else {
			csv_head(m, t, "qx,qy,qz,qw,wx,wy,wz,ax,ay,az");
			printf("imu,%.6f,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", recv_s,
			       time_s(x->header.stamp), q->x, q->y, q->z, q->w, w->x, w->y, w->z, a->x, a->y, a->z);
		}
		break;
	}
	case HIL_DDS_POSE: {
		const geometry_msgs_msg_dds__PoseStamped_ *x = s;
		const geometry_msgs_msg_dds__Point_ *p = &x->pose.position;
		const geometry_msgs_msg_dds__Quaternion_ *q = &x->pose.orientation;
		if (js)
			printf("{\"topic\":\"pose\",\"recv\":%.6f,\"stamp\":%.6f,\"frame\":\"%s\",\"p\":[%.9g,%.9g,%.9g],"
			       "\"q\":[%.9g,%.9g,%.9g,%.9g]}\n",
			       recv_s, time_s(x->header.stamp), x->header.frame_id, p->x, p->y, p->z, q->x, q->y, q->z, q->w);
		else {
			csv_head(m, t, "x,y,z,qx,qy,qz,qw");
			printf("pose,%.6f,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", recv_s, time_s(x->header.stamp),
			       p->x, p->y, p->z, q->x, q->y, q->z, q->w);
		}
		break;
	}
	case HIL_DDS_TWIST: {
		const geometry_msgs_msg_dds__TwistStamped_ *x = s;
		const geometry_msgs_msg_dds__Vector3_ *v = &x->twist.linear, *w = &x->twist.angular;
		if (js)
			printf("{\"topic\":\"twist\",\"recv\":%.6f,\"stamp\":%.6f,\"frame\":\"%s\",\"v\":[%.9g,%.9g,%.9g],"
			       "\"w\":[%.9g,%.9g,%.9g]}\n",
			       recv_s, time_s(x->header.stamp), x->header.frame_id, v->x, v->y, v->z, w->x, w->y, w->z);
		else {
			csv_head(m, t, "u,v,w,p,q,r");
			printf("twist,%.6f,%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", recv_s, time_s(x->header.stamp),
			       v->x, v->y, v->z, w->x, w->y, w->z);
		}
		break;
	}
	case HIL_DDS_JOINTS: {
		const sensor_msgs_msg_dds__JointState_ *x = s;
		if (js) {
			printf("{\"topic\":\"joint_states\",\"recv\":%.6f,\"stamp\":%.6f,\"name\":", recv_s,
			       time_s(x->header.stamp));
			json_strs(stdout, x->name._buffer, x->name._length);
			printf(",\"position\":");
			json_arr(stdout, x->position._buffer, x->position._length);
			printf(",\"velocity\":");
			json_arr(stdout, x->velocity._buffer, x->velocity._length);
			printf(",\"effort\":");
			json_arr(stdout, x->effort._buffer, x->effort._length);
			printf("}\n");
		} else {
			csv_head(m, t, "name=position/velocity/effort...");
			printf("joint_states,%.6f,%.6f", recv_s, time_s(x->header.stamp));
			/* a value the message leaves out (an empty array) is "-", not 0 */
			for (uint32_t i = 0; i < x->name._length; i++) {
				printf(",%s=", x->name._buffer[i]);
				const dds_sequence_double *f[3] = {&x->position, &x->velocity, &x->effort};
				for (int q = 0; q < 3; q++) {
					if (i < f[q]->_length)
						printf("%s%.6g", q ? "/" : "", f[q]->_buffer[i]);
					else
						printf("%s-", q ? "/" : "");
				}
			}
			printf("\n");
		}
		break;
	}
	case HIL_DDS_STATE: {
		const hil_msg_dds__State_ *x = s;
		if (js) {
			printf("{\"topic\":\"state\",\"recv\":%.6f,\"stamp\":%.6f,\"seq\":%llu,\"tick\":%lld,\"t\":%.6f,"
			       "\"ring_dropped\":%llu,\"values\":",
			       recv_s, time_s(x->stamp), (unsigned long long)x->seq, (long long)x->tick, x->t_s,
			       (unsigned long long)x->ring_dropped);
			json_arr(stdout, x->values._buffer, x->values._length);
			printf("}\n");
		} else {
			csv_head(m, t, "seq,tick,t,ring_dropped,values (manifest order)...");
			printf("state,%.6f,%.6f,%llu,%lld,%.6f,%llu", recv_s, time_s(x->stamp), (unsigned long long)x->seq,
			       (long long)x->tick, x->t_s, (unsigned long long)x->ring_dropped);
			for (uint32_t i = 0; i < x->values._length; i++)
				printf(",%.9g", x->values._buffer[i]);
			printf("\n");
		}
		break;
	}
	case HIL_DDS_LOOP_STATS: {
		const hil_msg_dds__LoopStats_ *x = s;
		if (js)
			printf("{\"topic\":\"loop_stats\",\"recv\":%.6f,\"stamp\":%.6f,\"seq\":", recv_s, time_s(x->stamp));
		else {
			csv_head(m, t, "seq,ticks,overruns,skipped,stale_events,lockstep_timeouts,wake_p50_ns,"
				       "wake_p99_ns,wake_max_ns,compute_p99_ns,ring_pushed,ring_dropped");
			printf("loop_stats,%.6f,%.6f,", recv_s, time_s(x->stamp));
		}
		printf(js ? "%llu,\"ticks\":%llu,\"overruns\":%llu,\"skipped\":%llu,\"stale_events\":%llu,"
			    "\"lockstep_timeouts\":%llu,\"wake_p50_ns\":%lld,\"wake_p99_ns\":%lld,\"wake_max_ns\":%lld,"
			    "\"compute_p99_ns\":%lld,\"ring_pushed\":%llu,\"ring_dropped\":%llu}\n"
			  : "%llu,%llu,%llu,%llu,%llu,%llu,%lld,%lld,%lld,%lld,%llu,%llu\n",
		       (unsigned long long)x->seq, (unsigned long long)x->ticks, (unsigned long long)x->overruns,
		       (unsigned long long)x->skipped_ticks, (unsigned long long)x->stale_events,
		       (unsigned long long)x->lockstep_timeouts, (long long)x->wake_p50_ns,
		       (long long)x->wake_p99_ns, (long long)x->wake_max_ns, (long long)x->compute_p99_ns,
		       (unsigned long long)x->ring_pushed, (unsigned long long)x->ring_dropped);
		break;
	}
	case HIL_DDS_CAN_STATS: {
		const hil_msg_dds__CanStats_ *x = s;
		if (js) {
			printf("{\"topic\":\"can_stats\",\"recv\":%.6f,\"stamp\":%.6f,\"seq\":%llu,\"rx\":%llu,"
			       "\"applied\":%llu,\"tx\":%llu,\"rx_hz\":%.1f,\"tx_hz\":%.1f,\"rejects\":{",
			       recv_s, time_s(x->stamp), (unsigned long long)x->seq, (unsigned long long)x->rx_frames,
			       (unsigned long long)x->rx_applied, (unsigned long long)x->tx_frames, x->rx_rate_hz,
			       x->tx_rate_hz);
			for (uint32_t i = 0; i < x->rejects._length; i++)
				printf("%s\"%s\":%llu", i ? "," : "", x->rejects._buffer[i].reason,
				       (unsigned long long)x->rejects._buffer[i].count);
			printf("},\"per_id\":[");
			for (uint32_t i = 0; i < x->per_id._length; i++) {
				const hil_msg_dds__IdCount_ *c = &x->per_id._buffer[i];
				printf("%s{\"id\":%u,\"extended\":%s,\"dir\":\"%s\",\"frames\":%llu,\"hz\":%.1f}",
				       i ? "," : "", c->id, c->extended ? "true" : "false", c->tx ? "tx" : "rx",
				       (unsigned long long)c->frames, c->rate_hz);
			}
			printf("],\"lost\":{\"rx_overflow\":%llu,\"rx_kernel_dropped\":%llu,\"rx_bad_size\":%llu,"
			       "\"tx_errors\":%llu,\"tx_enobufs\":%llu,\"tx_backlog_dropped\":%llu,"
			       "\"tx_clamped\":%llu,\"link_down\":%llu}}\n",
			       (unsigned long long)x->rx_overflow, (unsigned long long)x->rx_kernel_dropped,
			       (unsigned long long)x->rx_bad_size, (unsigned long long)x->tx_errors,
			       (unsigned long long)x->tx_enobufs, (unsigned long long)x->tx_backlog_dropped,
			       (unsigned long long)x->tx_clamped, (unsigned long long)x->link_down);
		} else {
			csv_head(m, t, "seq,rx,applied,tx,rx_hz,tx_hz,rejects_total,rx_overflow,"
				 "rx_kernel_dropped,tx_errors,tx_backlog_dropped,tx_clamped,link_down");
			printf("can_stats,%.6f,%.6f,%llu,%llu,%llu,%llu,%.1f,%.1f,%llu,%llu,%llu,%llu,%llu,%llu,"
			       "%llu\n", recv_s, time_s(x->stamp),
			       (unsigned long long)x->seq, (unsigned long long)x->rx_frames,
			       (unsigned long long)x->rx_applied, (unsigned long long)x->tx_frames, x->rx_rate_hz,
			       x->tx_rate_hz, (unsigned long long)x->rejects_total,
			       (unsigned long long)x->rx_overflow, (unsigned long long)x->rx_kernel_dropped,
			       (unsigned long long)x->tx_errors, (unsigned long long)x->tx_backlog_dropped,
			       (unsigned long long)x->tx_clamped, (unsigned long long)x->link_down);
		}
		break;
	}
	case HIL_DDS_EVENTS: {
		const hil_msg_dds__Event_ *x = s;
		if (js) {
			printf("{\"topic\":\"events\",\"recv\":%.6f,\"stamp\":%.6f,\"seq\":%llu,\"tick\":%lld,\"kind\":%d,"
			       "\"what\":",
			       recv_s, time_s(x->stamp), (unsigned long long)x->seq, (long long)x->tick, (int)x->kind);
			hil_json_str(stdout, x->what);
			printf("}\n");
		} else {
			csv_head(m, t, "seq,tick,kind,what");
			printf("events,%.6f,%.6f,%llu,%lld,%d,\"%s\"\n", recv_s, time_s(x->stamp),
			       (unsigned long long)x->seq, (long long)x->tick, (int)x->kind, x->what);
		}
		break;
	}
	case HIL_DDS_MANIFEST: {
		const hil_msg_dds__Manifest_ *x = s;
		if (js) {
			printf("{\"topic\":\"manifest\",\"recv\":%.6f,\"robot\":", recv_s);
			hil_json_str(stdout, x->robot);
			printf(",\"ports\":");
			json_strs(stdout, x->port_names._buffer, x->port_names._length);
			printf(",\"units\":");
			json_strs(stdout, x->port_units._buffer, x->port_units._length);
			printf(",\"json\":");
			hil_json_str(stdout, x->json);
			printf("}\n");
		} else {
			csv_head(m, t, "robot,n_ports,ports");
			printf("manifest,%.6f,0,%s,%u", recv_s, x->robot, (unsigned)x->port_names._length);
			for (uint32_t i = 0; i < x->port_names._length; i++)
				printf(",%s", x->port_names._buffer[i]);
			printf("\n");
		}
		break;
	}
	default:
		break;
	}
}

/* --------------------------------------------------------- bookkeeping */

static uint64_t sample_seq(hil_dds_topic t, const void *s, int *has)
{
	*has = 1;
	switch (t) {
	case HIL_DDS_STATE: return ((const hil_msg_dds__State_ *)s)->seq;
	case HIL_DDS_LOOP_STATS: return ((const hil_msg_dds__LoopStats_ *)s)->seq;
	case HIL_DDS_CAN_STATS: return ((const hil_msg_dds__CanStats_ *)s)->seq;
	case HIL_DDS_EVENTS: return ((const hil_msg_dds__Event_ *)s)->seq;
	default: *has = 0; return 0;
	}
}

static void keep_latest(mon *m, hil_dds_topic t, const void *s)
{
	m->have[t] = 1;
	switch (t) {
	case HIL_DDS_IMU: m->imu = *(const sensor_msgs_msg_dds__Imu_ *)s; m->imu.header.frame_id = NULL; break;
	case HIL_DDS_POSE: m->pose = *(const geometry_msgs_msg_dds__PoseStamped_ *)s; m->pose.header.frame_id = NULL; break;
	case HIL_DDS_TWIST: m->twist = *(const geometry_msgs_msg_dds__TwistStamped_ *)s; m->twist.header.frame_id = NULL; break;
	case HIL_DDS_JOINTS: {
		const sensor_msgs_msg_dds__JointState_ *x = s;
		for (uint32_t i = 0; i < x->name._length; i++) {
			unsigned j = 0;
			while (j < m->n_j && strcmp(m->j_name[j], x->name._buffer[i]))
				j++;
			if (j == m->n_j) {
				if (m->n_j == 16)
					continue;
				snprintf(m->j_name[m->n_j++], sizeof m->j_name[0], "%s", x->name._buffer[i]);
			}
			const dds_sequence_double *f[3] = {&x->position, &x->velocity, &x->effort};
			for (int q = 0; q < 3; q++)
				if (i < f[q]->_length)
					m->j_v[j][q] = f[q]->_buffer[i], m->j_has[j][q] = 1;
		}
		/* the position where there is one, else the velocity (a wheel) */
		size_t w = 0;
		m->joints[0] = '\0';
		for (unsigned j = 0; j < m->n_j && w < sizeof m->joints; j++) {
			int q = m->j_has[j][0] ? 0 : 1;
			int k = snprintf(m->joints + w, sizeof m->joints - w, "%s%s %+.3f%s", j % 4 ? "  " : (j ? "\n  " : "  "),
					 m->j_name[j], m->j_v[j][q], q ? " rad/s" : "");
			if (k < 0)
				break;
			w += (size_t)k;
		}
		break;
	}
	case HIL_DDS_LOOP_STATS: m->loop = *(const hil_msg_dds__LoopStats_ *)s; break;
	case HIL_DDS_CAN_STATS: {
		const hil_msg_dds__CanStats_ *x = s;
		size_t w = 0;
		m->can = *x;
		m->can.rejects._buffer = NULL;
		m->can.per_id._buffer = NULL;
		m->can.per_id._length = 0;
		m->can_rejects[0] = '\0';
		for (uint32_t i = 0; i < x->rejects._length && w < sizeof m->can_rejects; i++) {
			int k = snprintf(m->can_rejects + w, sizeof m->can_rejects - w, " %s=%llu",
					 x->rejects._buffer[i].reason, (unsigned long long)x->rejects._buffer[i].count);
			if (k < 0)
				break;
			w += (size_t)k;
		}
		break;
	}
	case HIL_DDS_EVENTS: {
		const hil_msg_dds__Event_ *x = s;
		snprintf(m->events[m->n_events++ % N_EVENTS_SHOWN], sizeof m->events[0], "tick %lld kind %d: %s",
			 (long long)x->tick, (int)x->kind, x->what);
		break;
	}
	case HIL_DDS_MANIFEST: {
		const hil_msg_dds__Manifest_ *x = s;
		snprintf(m->manifest_ports, sizeof m->manifest_ports, "%s, %u ports", x->robot,
			 (unsigned)x->port_names._length);
		break;
	}
	default: break;
	}
}

static void account(mon *m, hil_dds_topic t, const void *s, const dds_sample_info_t *si, int64_t rx_ns)
{
	topic_mon *tm = &m->t[t];
	int has;
	uint64_t seq = sample_seq(t, s, &has);
	tm->received++;
	tm->rate_n++;
	m->total++;
	if (has) {
		/* a restarted bridge starts again at 1: not a gap */
		if (tm->have_seq && seq > tm->last_seq + 1)
			tm->missing += seq - tm->last_seq - 1;
		tm->last_seq = seq;
		tm->have_seq = 1;
	}
	if (t != HIL_DDS_MANIFEST && t != HIL_DDS_EVENTS)
		lat_add(&tm->lat, (rx_ns - si->source_timestamp) / 1000);
}

static void take_topic(mon *m, hil_dds_topic t)
{
	void *buf[TAKE_MAX] = {NULL};
	dds_sample_info_t si[TAKE_MAX];
	int n;
	while ((n = dds_take(m->t[t].reader, buf, si, TAKE_MAX, TAKE_MAX)) > 0) {
		int64_t rx_ns = now_ns(CLOCK_REALTIME);
		double recv_s = (double)rx_ns * 1e-9;
		for (int i = 0; i < n; i++) {
			if (!si[i].valid_data)
				continue;
			account(m, t, buf[i], &si[i], rx_ns);
			if (m->o.mode == OUT_VIEW)
				keep_latest(m, t, buf[i]);
			else if (!m->o.quiet)
				print_sample(m, t, buf[i], recv_s);
		}
		dds_return_loan(m->t[t].reader, buf, n);
		if (n < TAKE_MAX)
			break;
	}
}

/* Remote writers of this robot's topics, as they are discovered. */
static void take_discovery(mon *m)
{
	void *buf[16] = {NULL};
	dds_sample_info_t si[16];
	char prefix[80];
	snprintf(prefix, sizeof prefix, "rt/%s/", m->o.robot);
	int n = dds_take(m->pub_reader, buf, si, 16, 16);
	for (int i = 0; i < n; i++) {
		const dds_builtintopic_endpoint_t *e = buf[i];
		if (!si[i].valid_data || si[i].instance_state != DDS_IST_ALIVE || !e->topic_name ||
		    strncmp(e->topic_name, prefix, strlen(prefix)))
			continue;
		m->writers_seen++;
		if (m->o.mode == OUT_JSON && !m->o.quiet) {
			printf("{\"topic\":\"discovery\",\"name\":");
			hil_json_str(stdout, e->topic_name);
			printf(",\"type\":");
			hil_json_str(stdout, e->type_name);
			printf("}\n");
		}
	}
	if (n > 0)
		dds_return_loan(m->pub_reader, buf, n);
}

static void poll_late(mon *m)
{
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		dds_requested_deadline_missed_status_t st;
		if (dds_get_requested_deadline_missed_status(m->t[t].reader, &st) == 0)
			m->t[t].late = st.total_count;
	}
}

/* ------------------------------------------------------------ the view */

static void view(mon *m, int64_t now)
{
	const geometry_msgs_msg_dds__Point_ *p = &m->pose.pose.position;
	const geometry_msgs_msg_dds__Quaternion_ *q = &m->pose.pose.orientation;
	const geometry_msgs_msg_dds__Vector3_ *v = &m->twist.twist.linear, *w = &m->twist.twist.angular;
	printf("\033[H\033[J");
	printf("hil monitor  rt/%s/*  domain %d%s%s  %.1f s  writers %llu  %s\n", m->o.robot,
	       m->o.domain < 0 ? 0 : m->o.domain, m->o.partition ? "  partition " : "",
	       m->o.partition ? m->o.partition : "", (double)(now - m->t0_ns) * 1e-9,
	       (unsigned long long)m->writers_seen, m->manifest_ports[0] ? m->manifest_ports : "(no manifest yet)");
	printf("pose   pos [m] %+9.3f %+9.3f %+9.3f   q %+.3f %+.3f %+.3f %+.3f\n", p->x, p->y, p->z, q->x, q->y,
	       q->z, q->w);
	printf("twist  v [m/s] %+8.3f %+8.3f %+8.3f   w [rad/s] %+8.3f %+8.3f %+8.3f\n", v->x, v->y, v->z, w->x,
	       w->y, w->z);
	printf("imu    a [m/s^2] %+8.3f %+8.3f %+8.3f\n", m->imu.linear_acceleration.x,
	       m->imu.linear_acceleration.y, m->imu.linear_acceleration.z);
	printf("joints\n%s\n", m->joints[0] ? m->joints : "  -");
	printf("loop   ticks %llu  overruns %llu  skipped %llu  stale %llu  wake p50/p99/max %.1f/%.1f/%.1f us"
	       "  compute p99 %.1f us  ring dropped %llu\n",
	       (unsigned long long)m->loop.ticks, (unsigned long long)m->loop.overruns,
	       (unsigned long long)m->loop.skipped_ticks, (unsigned long long)m->loop.stale_events,
	       (double)m->loop.wake_p50_ns * 1e-3, (double)m->loop.wake_p99_ns * 1e-3,
	       (double)m->loop.wake_max_ns * 1e-3, (double)m->loop.compute_p99_ns * 1e-3,
	       (unsigned long long)m->loop.ring_dropped);
	printf("can    rx %llu (%.0f/s)  applied %llu  tx %llu (%.0f/s)  rejects %llu:%s\n",
	       (unsigned long long)m->can.rx_frames, m->can.rx_rate_hz, (unsigned long long)m->can.rx_applied,
	       (unsigned long long)m->can.tx_frames, m->can.tx_rate_hz, (unsigned long long)m->can.rejects_total,
	       m->can_rejects);
	printf("lost   rx: pending full %llu, kernel %llu, not a frame %llu; tx: refused %llu, "
	       "queue full %llu, dropped %llu; clamped %llu; link down %llu\n",
	       (unsigned long long)m->can.rx_overflow, (unsigned long long)m->can.rx_kernel_dropped,
	       (unsigned long long)m->can.rx_bad_size, (unsigned long long)m->can.tx_errors,
	       (unsigned long long)m->can.tx_enobufs, (unsigned long long)m->can.tx_backlog_dropped,
	       (unsigned long long)m->can.tx_clamped, (unsigned long long)m->can.link_down);
	printf("events (last %d)\n", N_EVENTS_SHOWN);
	unsigned first = m->n_events > N_EVENTS_SHOWN ? m->n_events - N_EVENTS_SHOWN : 0;
	for (unsigned i = first; i < m->n_events; i++)
		printf("  %s\n", m->events[i % N_EVENTS_SHOWN]);
	printf("%-13s %9s %8s %8s %6s %9s %9s\n", "topic", "received", "rate/s", "missing", "late", "lat p50",
	       "p99 [us]");
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		const topic_mon *tm = &m->t[t];
		printf("%-13s %9llu %8.1f %8llu %6llu %9.0f %9.0f\n", hil_dds_topic_suffix((hil_dds_topic)t),
		       (unsigned long long)tm->received, tm->rate_hz, (unsigned long long)tm->missing,
		       (unsigned long long)tm->late, lat_pct(&tm->lat, 0.5), lat_pct(&tm->lat, 0.99));
	}
	fflush(stdout);
}

static void summary(mon *m)
{
	FILE *f = m->o.mode == OUT_JSON ? stdout : stderr;
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		const topic_mon *tm = &m->t[t];
		fprintf(f,
			"{\"summary\":\"%s\",\"topic\":\"%s\",\"type\":\"%s\",\"received\":%llu,\"missing\":%llu,"
			"\"deadline_missed\":%llu,\"last_seq\":%llu,\"lat_p50_us\":%.1f,\"lat_p99_us\":%.1f,"
			"\"lat_max_us\":%lld}\n",
			hil_dds_topic_suffix((hil_dds_topic)t), tm->name, hil_dds_topic_desc((hil_dds_topic)t)->m_typename,
			(unsigned long long)tm->received, (unsigned long long)tm->missing, (unsigned long long)tm->late,
			(unsigned long long)tm->last_seq, lat_pct(&tm->lat, 0.5), lat_pct(&tm->lat, 0.99),
			(long long)tm->lat.max_us);
	}
	fflush(f);
}

/* --------------------------------------------------------------- setup */

static int open_dds(mon *m)
{
	dds_domainid_t dom = m->o.domain < 0 ? DDS_DOMAIN_DEFAULT : (dds_domainid_t)m->o.domain;
	m->participant = dds_create_participant(dom, NULL, NULL);
	if (m->participant < 0) {
		fprintf(stderr, "hil monitor: dds_create_participant: %s\n", dds_strretcode(m->participant));
		return -EIO;
	}
	dds_qos_t *sq = dds_create_qos();
	if (m->o.partition && *m->o.partition)
		dds_qset_partition1(sq, m->o.partition);
	m->subscriber = dds_create_subscriber(m->participant, sq, NULL);
	dds_delete_qos(sq);
	m->waitset = dds_create_waitset(m->participant);
	if (m->subscriber < 0 || m->waitset < 0) {
		fprintf(stderr, "hil monitor: subscriber/waitset: %s\n",
			dds_strretcode(m->subscriber < 0 ? m->subscriber : m->waitset));
		return -EIO;
	}
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		topic_mon *tm = &m->t[t];
		if (hil_dds_topic_name(tm->name, sizeof tm->name, m->o.robot, (hil_dds_topic)t) < 0)
			return -ENAMETOOLONG;
		dds_entity_t topic = dds_create_topic(m->participant, hil_dds_topic_desc((hil_dds_topic)t), tm->name,
						      NULL, NULL);
		dds_qos_t *q = hil_dds_topic_qos((hil_dds_topic)t, 1);
		tm->reader = topic < 0 ? topic : dds_create_reader(m->subscriber, topic, q, NULL);
		dds_delete_qos(q);
		tm->cond = tm->reader < 0 ? tm->reader : dds_create_readcondition(tm->reader, DDS_ANY_STATE);
		if (tm->cond < 0 || dds_waitset_attach(m->waitset, tm->cond, t) < 0) {
			fprintf(stderr, "hil monitor: reader for %s: %s\n", tm->name, dds_strretcode(tm->cond));
			return -EIO;
		}
		tm->lat.b = calloc(LAT_BUCKETS, sizeof *tm->lat.b);
		if (!tm->lat.b)
			return -ENOMEM;
	}
	m->pub_reader = dds_create_reader(m->participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, NULL, NULL);
	return 0;
}

static int done(const mon *m, int64_t now)
{
	return g_stop || (m->o.count > 0 && m->total >= (uint64_t)m->o.count) ||
	       (m->o.duration_s > 0 && (double)(now - m->t0_ns) * 1e-9 >= m->o.duration_s);
}

static void run(mon *m)
{
	m->t0_ns = m->last_rate_ns = m->last_view_ns = now_ns(CLOCK_MONOTONIC);
	for (int64_t now = m->t0_ns; !done(m, now); now = now_ns(CLOCK_MONOTONIC)) {
		dds_attach_t hit[HIL_DDS_N_TOPICS];
		dds_return_t n = dds_waitset_wait(m->waitset, hit, HIL_DDS_N_TOPICS, DDS_MSECS(100));
		for (int i = 0; i < n; i++)
			take_topic(m, (hil_dds_topic)hit[i]);
		if (m->pub_reader > 0)
			take_discovery(m);
		if (now - m->last_rate_ns >= 1000000000) {
			double dt = (double)(now - m->last_rate_ns) * 1e-9;
			for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
				m->t[t].rate_hz = (double)m->t[t].rate_n / dt;
				m->t[t].rate_n = 0;
			}
			m->last_rate_ns = now;
			poll_late(m);
		}
		if (m->o.mode == OUT_VIEW && now - m->last_view_ns >= 200000000) {
			m->last_view_ns = now;
			view(m, now);
		}
		if (m->o.mode != OUT_VIEW && n > 0)
			fflush(stdout);
		if (m->o.poll_ms > 0 && n > 0) {
			/* the rest of the poll interval: samples wait in the readers */
			int64_t left = (int64_t)(m->o.poll_ms * 1e6) - (now_ns(CLOCK_MONOTONIC) - now);
			if (left > 0) {
				struct timespec ts = {.tv_sec = left / 1000000000, .tv_nsec = left % 1000000000};
				nanosleep(&ts, NULL);
			}
		}
	}
	/* what is already in the readers counts too */
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++)
		take_topic(m, (hil_dds_topic)t);
	poll_late(m);
	if (m->o.mode == OUT_VIEW)
		view(m, now_ns(CLOCK_MONOTONIC));
}

/* Declared by its row in commands.h too; here so that the tests can build
 * the monitor on its own. */
int cmd_monitor(int argc, char **argv);

int cmd_monitor(int argc, char **argv)
{
	int rc = HIL_EXIT_RUNTIME;
	mon *m = calloc(1, sizeof *m);
	if (!m) {
		fprintf(stderr, "%s: out of memory\n", argv[0]);
		return HIL_EXIT_RUNTIME;
	}
	int prc = parse(argc, argv, &m->o);
	if (prc) {
		free(m);
		return prc > 0 ? HIL_EXIT_OK : HIL_EXIT_BADINPUT;
	}
	struct sigaction sa = {.sa_handler = on_signal};
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	g_stop = 0;
	if (open_dds(m) < 0)
		goto out;
	run(m);
	summary(m);
	rc = HIL_EXIT_OK;
out:
	if (m->participant > 0)
		dds_delete(m->participant);
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++)
		free(m->t[t].lat.b);
	free(m);
	return rc;
}
