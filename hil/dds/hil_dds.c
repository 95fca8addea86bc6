/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_dds.c - the DDS publisher: rings filled by the loop thread, one
 * publisher thread that drains them, decimates and writes.
 *
 * Each ring slot carries a sequence word (a per-slot seqlock): the producer
 * marks the slot odd, copies, marks it even and advances `head`; it never
 * waits for the consumer, so a full ring simply overwrites its oldest entry.
 * The consumer notices the overwrite (head ran more than a ring ahead, or
 * the slot's word changed under its copy) and counts the entry dropped.
 */
#include "hil_dds.h"
#include "hil_dds_wire.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ---------------------------------------------------------------- ring */

typedef struct ring {
	size_t cap, slot_size;
	unsigned char *buf;
	_Atomic uint64_t *seq;   /* 2k+1: entry k being written; 2k+2: entry k there */
	_Atomic uint64_t head;   /* entries written (producer) */
	uint64_t tail;           /* next entry to read (consumer) */
	_Atomic uint64_t dropped; /* written by the consumer, read by anyone */
} ring;

static int ring_init(ring *r, size_t cap, size_t slot_size)
{
	r->cap = cap;
	r->slot_size = slot_size;
	r->buf = calloc(cap, slot_size);
	r->seq = calloc(cap, sizeof *r->seq);
	if (!r->buf || !r->seq)
		return -ENOMEM;
	for (size_t i = 0; i < cap; i++)
		atomic_init(&r->seq[i], 0);
	atomic_init(&r->head, 0);
	atomic_init(&r->dropped, 0);
	r->tail = 0;
	return 0;
}

static void ring_free(ring *r)
{
	free(r->buf);
	free((void *)r->seq);
}

/* Producer: the slot for the next entry, already marked as being written. */
static void *ring_begin(ring *r, uint64_t *k)
{
	uint64_t h = atomic_load_explicit(&r->head, memory_order_relaxed);
	size_t i = (size_t)(h % r->cap);
	atomic_store_explicit(&r->seq[i], 2 * h + 1, memory_order_relaxed);
	atomic_thread_fence(memory_order_release);
	*k = h;
	return r->buf + i * r->slot_size;
}

static void ring_commit(ring *r, uint64_t h)
{
	atomic_store_explicit(&r->seq[h % r->cap], 2 * h + 2, memory_order_release);
	atomic_store_explicit(&r->head, h + 1, memory_order_release);
}

/* Consumer: copy the oldest entry still there into out; 1, or 0 when empty. */
static int ring_pop(ring *r, void *out)
{
	for (;;) {
		uint64_t h = atomic_load_explicit(&r->head, memory_order_acquire);
		uint64_t lost = 0;
		if (r->tail == h)
			return 0;
		if (h - r->tail > r->cap) {
			lost = h - r->cap - r->tail;
			r->tail = h - r->cap;
		}
		size_t i = (size_t)(r->tail % r->cap);
		uint64_t want = 2 * r->tail + 2;
		uint64_t s1 = atomic_load_explicit(&r->seq[i], memory_order_acquire);
		int ok = 0;
		if (s1 == want) {
			memcpy(out, r->buf + i * r->slot_size, r->slot_size);
			atomic_thread_fence(memory_order_acquire);
			ok = atomic_load_explicit(&r->seq[i], memory_order_relaxed) == want;
		}
		r->tail++;
		lost += !ok;
		if (lost)
			atomic_fetch_add_explicit(&r->dropped, lost, memory_order_relaxed);
		if (ok)
			return 1;
	}
}

/* --------------------------------------------------------------- slots */

typedef struct state_slot {
	int64_t tick, stamp_ns;
	double t_s;
	uint32_t n;
	double y[HIL_DDS_MAX_PORTS];
} state_slot;

typedef struct stats_slot {
	int64_t stamp_ns;
	hil_stats st;
} stats_slot;

typedef struct event_slot {
	int64_t tick, stamp_ns;
	int32_t kind;
	char what[HIL_DDS_EVENT_TEXT];
} event_slot;

#define STATS_RING 16
#define EVENT_RING 256
#define MAX_JOINTS 16

/* The port indexes (-1: absent) behind each message field. */
typedef struct port_map {
	int pos[3], rpy[3], vel[3], rate[3], imu_w[3], imu_f[3];
	size_t n_joints;
	int j_pos[MAX_JOINTS], j_vel[MAX_JOINTS], j_eff[MAX_JOINTS];
	char j_name[MAX_JOINTS][32];
	char *j_name_p[MAX_JOINTS];
	/* the joints by which of position, velocity and effort they have
	 * (bits 1, 2, 4): one message per group, its arrays full or empty */
	size_t n_groups, g_n[8];
	unsigned g_has[8];
	size_t g_joint[8][MAX_JOINTS];
	char *g_name[8][MAX_JOINTS];
} port_map;

struct hil_dds {
	char robot[64];
	size_t n_out;
	char *port_names[HIL_DDS_MAX_PORTS], *port_units[HIL_DDS_MAX_PORTS];
	port_map map;
	double period_s[HIL_DDS_N_TOPICS];     /* 0: every sample */
	int64_t next_due[HIL_DDS_N_TOPICS];    /* in periods */
	int64_t push_due[HIL_DDS_N_TOPICS];    /* the producer's copy: it pushes only the
						  snapshots some state topic takes */
	uint64_t seq[HIL_DDS_N_TOPICS];
	char frame_world[96], frame_body[96];
	int sim_time, rep103;
	double dt_s;                           /* a tick [s]: an event's and stats' time */
	double eff_scale[HIL_DDS_MAX_PORTS];   /* N m per unit of a motor's current port */
	dds_entity_t clock_topic, clock_writer;
	int64_t clock_next;                    /* in state periods */
	uint64_t clock_published;

	dds_entity_t participant, publisher;
	dds_entity_t topic[HIL_DDS_N_TOPICS], writer[HIL_DDS_N_TOPICS];

	ring state, stats, events;
	pthread_t thread;
	int thread_started;
	atomic_int stop;
	_Atomic int64_t stall_ns;
	int64_t drain_ns;          /* the publisher thread's sleep between drains */

	stats_slot last_stats;     /* for rates */
	int have_last_stats;
	int64_t next_stats_ns;
	uint64_t published[HIL_DDS_N_TOPICS], write_errors;
};

static int64_t now_ns(clockid_t c)
{
	struct timespec ts;
	clock_gettime(c, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static builtin_interfaces_msg_dds__Time_ to_time(int64_t ns)
{
	builtin_interfaces_msg_dds__Time_ t = {.sec = (int32_t)(ns / 1000000000),
					       .nanosec = (uint32_t)(ns % 1000000000)};
	return t;
}

/* Simulated seconds as a stamp (never before 0). */
static builtin_interfaces_msg_dds__Time_ sim_time(double t_s)
{
	return to_time(t_s > 0 ? (int64_t)llround(t_s * 1e9) : 0);
}

/* ----------------------------------------------------------- producer */

/* Does any state topic take the snapshot at t_s?  The consumer's rule
 * (due(), below) on the producer's own counters: a topic takes the first
 * snapshot at or past its next grid point, so the snapshots left out are
 * ones no topic would have taken, and the consumer's choice is unchanged.
 * The ring then holds seconds of the slower topics, not one of the loop's
 * 1 kHz (a starved publisher thread catches up instead of losing them). */
static int push_due(hil_dds *d, double t_s)
{
	static const hil_dds_topic st[] = {HIL_DDS_STATE, HIL_DDS_POSE, HIL_DDS_TWIST, HIL_DDS_IMU,
					   HIL_DDS_JOINTS};
	int any = 0;
	for (size_t i = 0; i < sizeof st / sizeof st[0]; i++) {
		double per = d->period_s[st[i]];
		if (per <= 0)
			return 1;
		double k = t_s / per;
		if (k + 1e-6 < (double)d->push_due[st[i]])
			continue;
		d->push_due[st[i]] = (int64_t)floor(k + 1e-6) + 1;
		any = 1;
	}
	return any;
}

void hil_dds_push_state(hil_dds *d, int64_t tick, double t_s, const double *y, size_t n)
{
	if (!d || !push_due(d, t_s))
		return;
	uint64_t k;
	state_slot *s = ring_begin(&d->state, &k);
	if (n > HIL_DDS_MAX_PORTS)
		n = HIL_DDS_MAX_PORTS;
	s->tick = tick;
	s->t_s = t_s;
	s->stamp_ns = now_ns(CLOCK_REALTIME); /* vDSO: no system call */
	s->n = (uint32_t)n;
	memcpy(s->y, y, n * sizeof *y);
	ring_commit(&d->state, k);
}

void hil_dds_push_stats(hil_dds *d, const hil_stats *st)
{
	if (!d)
		return;
	uint64_t k;
	stats_slot *s = ring_begin(&d->stats, &k);
	s->stamp_ns = now_ns(CLOCK_REALTIME);
	s->st = *st;
	ring_commit(&d->stats, k);
}

void hil_dds_push_event(hil_dds *d, int64_t tick, int kind, const char *what)
{
	if (!d)
		return;
	uint64_t k;
	event_slot *s = ring_begin(&d->events, &k);
	s->tick = tick;
	s->stamp_ns = now_ns(CLOCK_REALTIME);
	s->kind = kind;
	size_t i = 0;
	for (; what && what[i] && i + 1 < sizeof s->what; i++)
		s->what[i] = what[i];
	s->what[i] = '\0';
	ring_commit(&d->events, k);
}

uint64_t hil_dds_dropped(const hil_dds *d)
{
	return atomic_load_explicit(&d->state.dropped, memory_order_relaxed);
}

void hil_dds_test_stall(hil_dds *d, double s)
{
	atomic_store(&d->stall_ns, (int64_t)(s * 1e9));
}

/* ------------------------------------------------------------ mapping */

static int port(const hil_port *p, size_t n, const char *a, const char *b, const char *c)
{
	const char *names[3] = {a, b, c};
	for (int k = 0; k < 3; k++) {
		if (!names[k])
			continue;
		int i = hil_port_index(p, n, names[k]);
		if (i >= 0)
			return i;
	}
	return -1;
}

static int port_with(const hil_port *p, size_t n, const char *prefix, const char *suf)
{
	char name[64];
	snprintf(name, sizeof name, "%s%s", prefix, suf);
	return hil_port_index(p, n, name);
}

static void add_joint(port_map *m, const char *name, int pos, int vel, int eff)
{
	if (m->n_joints >= MAX_JOINTS)
		return;
	size_t j = m->n_joints++;
	snprintf(m->j_name[j], sizeof m->j_name[j], "%s", name);
	for (char *c = m->j_name[j]; *c; c++)
		if (*c == '.')
			*c = '_';
	m->j_name_p[j] = m->j_name[j];
	m->j_pos[j] = pos;
	m->j_vel[j] = vel;
	m->j_eff[j] = eff;
}

/* Joints: crank angles (with encoder speed and motor current), servo
 * positions, tail hinges, and a wheel known only by its encoder speed. */
static void map_joints(port_map *m, const hil_port *p, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		const char *nm = p[i].name;
		const char *dot = strchr(nm, '.');
		if (!dot)
			continue;
		const char *suf = dot + 1;
		if (!strncmp(nm, "crank.", 6))
			add_joint(m, nm, (int)i, port_with(p, n, "enc_vel.", suf),
				  port_with(p, n, "motor_i.", suf));
		else if (!strncmp(nm, "servo_pos.", 10) || !strncmp(nm, "hinge.", 6))
			add_joint(m, nm, (int)i, -1, -1);
		else if (!strncmp(nm, "enc_vel.", 8) && port_with(p, n, "crank.", suf) < 0)
			add_joint(m, nm, -1, (int)i, port_with(p, n, "motor_i.", suf));
	}
}

static void map_ports(port_map *m, const hil_port *p, size_t n)
{
	memset(m, 0, sizeof *m);
	m->pos[0] = port(p, n, "pos.n", "pos.x", NULL);
	m->pos[1] = port(p, n, "pos.e", "pos.y", NULL);
	m->pos[2] = port(p, n, "pos.d", "pos.z", NULL);
	m->rpy[0] = port(p, n, "att.roll", NULL, NULL);
	m->rpy[1] = port(p, n, "att.pitch", NULL, NULL);
	m->rpy[2] = port(p, n, "att.yaw", "heading", NULL);
	m->vel[0] = port(p, n, "vel.u", NULL, NULL);
	m->vel[1] = port(p, n, "vel.v", NULL, NULL);
	m->vel[2] = port(p, n, "vel.w", NULL, NULL);
	m->rate[0] = port(p, n, "rate.p", NULL, NULL);
	m->rate[1] = port(p, n, "rate.q", NULL, NULL);
	m->rate[2] = port(p, n, "rate.r", NULL, NULL);
	m->imu_w[0] = port(p, n, "imu_w.x", "rate.p", NULL);
	m->imu_w[1] = port(p, n, "imu_w.y", "rate.q", NULL);
	m->imu_w[2] = port(p, n, "imu_w.z", "gyro.body", "rate.r");
	m->imu_f[0] = port(p, n, "imu_f.x", NULL, NULL);
	m->imu_f[1] = port(p, n, "imu_f.y", NULL, NULL);
	m->imu_f[2] = port(p, n, "imu_f.z", NULL, NULL);
	map_joints(m, p, n);
}

static double val(const state_slot *s, int i)
{
	return i >= 0 && (uint32_t)i < s->n ? s->y[i] : 0.0;
}

static geometry_msgs_msg_dds__Vector3_ vec3(const state_slot *s, const int idx[3])
{
	geometry_msgs_msg_dds__Vector3_ v = {val(s, idx[0]), val(s, idx[1]), val(s, idx[2])};
	return v;
}

/* Z-Y-X Euler angles (roll, pitch, yaw) [rad] to the unit quaternion q_wb. */
static geometry_msgs_msg_dds__Quaternion_ quat(const state_slot *s, const int rpy[3])
{
	double cr = cos(val(s, rpy[0]) / 2), sr = sin(val(s, rpy[0]) / 2);
	double cp = cos(val(s, rpy[1]) / 2), sp = sin(val(s, rpy[1]) / 2);
	double cy = cos(val(s, rpy[2]) / 2), sy = sin(val(s, rpy[2]) / 2);
	geometry_msgs_msg_dds__Quaternion_ q = {
		.x = sr * cp * cy - cr * sp * sy,
		.y = cr * sp * cy + sr * cp * sy,
		.z = cr * cp * sy - sr * sp * cy,
		.w = cr * cp * cy + sr * sp * sy,
	};
	return q;
}

/* ---------------------------------------------------------- publisher */

static void write_one(hil_dds *d, hil_dds_topic t, const void *msg)
{
	if (dds_write(d->writer[t], msg) < 0)
		d->write_errors++;
	else
		d->published[t]++;
}

/* A state sample's stamp: simulated or the host's time (hil_dds_opts.sim_time). */
static builtin_interfaces_msg_dds__Time_ stamp_of(const hil_dds *d, const state_slot *s)
{
	return d->sim_time ? sim_time(s->t_s) : to_time(s->stamp_ns);
}

static std_msgs_msg_dds__Header_ header(const hil_dds *d, const state_slot *s, char *frame)
{
	std_msgs_msg_dds__Header_ h = {.stamp = stamp_of(d, s), .frame_id = frame};
	return h;
}

/* REP 103 (hil_dds_opts.rep103): a body vector FRD -> FLU, a world vector
 * NED -> ENU, an attitude q_ned_frd -> q_enu_flu = q(NED->ENU) q q(FRD->FLU)
 * (NED->ENU: half a turn about (1, 1, 0)/sqrt 2; FRD->FLU: about x). */
static geometry_msgs_msg_dds__Vector3_ body_vec(const hil_dds *d, geometry_msgs_msg_dds__Vector3_ v)
{
	if (d->rep103)
		v.y = -v.y, v.z = -v.z;
	return v;
}

static geometry_msgs_msg_dds__Vector3_ world_vec(const hil_dds *d, geometry_msgs_msg_dds__Vector3_ v)
{
	if (d->rep103) {
		double n = v.x;
		v.x = v.y, v.y = n, v.z = -v.z;
	}
	return v;
}

static geometry_msgs_msg_dds__Quaternion_ qmul(geometry_msgs_msg_dds__Quaternion_ a,
					       geometry_msgs_msg_dds__Quaternion_ b)
{
	geometry_msgs_msg_dds__Quaternion_ q = {
		.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
		.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
		.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
		.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
	};
	return q;
}

static geometry_msgs_msg_dds__Quaternion_ attitude(const hil_dds *d, geometry_msgs_msg_dds__Quaternion_ q)
{
	if (!d->rep103)
		return q;
	const double h = 0.70710678118654752440;
	geometry_msgs_msg_dds__Quaternion_ ned2enu = {.x = h, .y = h, .z = 0, .w = 0},
					   frd2flu = {.x = 1, .y = 0, .z = 0, .w = 0};
	return qmul(qmul(ned2enu, q), frd2flu);
}

static void write_imu(hil_dds *d, const state_slot *s)
{
	sensor_msgs_msg_dds__Imu_ m;
	memset(&m, 0, sizeof m);
	m.header = header(d, s, d->frame_body);
	m.orientation = attitude(d, quat(s, d->map.rpy));
	m.angular_velocity = body_vec(d, vec3(s, d->map.imu_w));
	m.linear_acceleration = body_vec(d, vec3(s, d->map.imu_f));
	/* ROS convention: covariance[0] = -1 marks an absent estimate. */
	if (d->map.rpy[0] < 0 && d->map.rpy[2] < 0)
		m.orientation_covariance[0] = -1;
	if (d->map.imu_f[0] < 0)
		m.linear_acceleration_covariance[0] = -1;
	write_one(d, HIL_DDS_IMU, &m);
}

static void write_pose(hil_dds *d, const state_slot *s)
{
	geometry_msgs_msg_dds__PoseStamped_ m;
	memset(&m, 0, sizeof m);
	m.header = header(d, s, d->frame_world);
	geometry_msgs_msg_dds__Vector3_ p = world_vec(d, vec3(s, d->map.pos));
	m.pose.position.x = p.x;
	m.pose.position.y = p.y;
	m.pose.position.z = p.z;
	m.pose.orientation = attitude(d, quat(s, d->map.rpy));
	write_one(d, HIL_DDS_POSE, &m);
}

static void write_twist(hil_dds *d, const state_slot *s)
{
	geometry_msgs_msg_dds__TwistStamped_ m;
	memset(&m, 0, sizeof m);
	m.header = header(d, s, d->frame_body);
	m.twist.linear = body_vec(d, vec3(s, d->map.vel));
	m.twist.angular = body_vec(d, vec3(s, d->map.rate));
	write_one(d, HIL_DDS_TWIST, &m);
}

/* One message per group of joints that know the same of position,
 * velocity and effort: an array is full or empty, never zeros standing in
 * for a value no port gives (ROS: "all arrays the same size, or empty"). */
static void write_joints(hil_dds *d, const state_slot *s)
{
	const port_map *pm = &d->map;
	for (size_t g = 0; g < pm->n_groups; g++) {
		double pos[MAX_JOINTS], vel[MAX_JOINTS], eff[MAX_JOINTS];
		uint32_t n = (uint32_t)pm->g_n[g];
		unsigned has = pm->g_has[g];
		for (uint32_t i = 0; i < n; i++) {
			size_t j = pm->g_joint[g][i];
			pos[i] = val(s, pm->j_pos[j]);
			vel[i] = val(s, pm->j_vel[j]);
			eff[i] = pm->j_eff[j] >= 0 ? val(s, pm->j_eff[j]) * d->eff_scale[pm->j_eff[j]] : 0;
		}
		sensor_msgs_msg_dds__JointState_ m;
		memset(&m, 0, sizeof m);
		m.header = header(d, s, d->frame_body);
		m.name._length = m.name._maximum = n;
		m.name._buffer = (char **)pm->g_name[g];
		if (has & 1)
			m.position._length = m.position._maximum = n, m.position._buffer = pos;
		if (has & 2)
			m.velocity._length = m.velocity._maximum = n, m.velocity._buffer = vel;
		if (has & 4)
			m.effort._length = m.effort._maximum = n, m.effort._buffer = eff;
		write_one(d, HIL_DDS_JOINTS, &m);
	}
}

/* The simulated time on rt/clock, at the state topic's rate. */
static void write_clock(hil_dds *d, const state_slot *s)
{
	double per = d->period_s[HIL_DDS_STATE], k = per > 0 ? s->t_s / per : 0;
	if (per > 0 && k + 1e-6 < (double)d->clock_next)
		return;
	d->clock_next = (int64_t)floor(k + 1e-6) + 1;
	rosgraph_msgs_msg_dds__Clock_ m = {.clock = sim_time(s->t_s)};
	if (dds_write(d->clock_writer, &m) < 0)
		d->write_errors++;
	else
		d->clock_published++;
}

static void write_state(hil_dds *d, state_slot *s)
{
	static const int none[3] = {-1, -1, -1};
	hil_msg_dds__State_ m;
	memset(&m, 0, sizeof m);
	m.seq = ++d->seq[HIL_DDS_STATE];
	m.tick = s->tick;
	m.t_s = s->t_s;
	m.stamp = stamp_of(d, s);
	m.accel_linear = vec3(s, d->map.imu_f);
	m.accel_angular = vec3(s, none);
	m.ring_dropped = hil_dds_dropped(d);
	m.values._length = m.values._maximum = s->n;
	m.values._buffer = s->y;
	write_one(d, HIL_DDS_STATE, &m);
}

/* Is topic t due at simulation time t_s?  Decimation on the time grid of
 * its period, so that a stall does not bring a burst afterwards. */
static int due(hil_dds *d, hil_dds_topic t, double t_s)
{
	double per = d->period_s[t];
	if (per <= 0)
		return 1;
	double k = t_s / per;
	if (k + 1e-6 < (double)d->next_due[t])
		return 0;
	d->next_due[t] = (int64_t)floor(k + 1e-6) + 1;
	return 1;
}

static void handle_state(hil_dds *d, state_slot *s)
{
	if (d->sim_time)
		write_clock(d, s);
	if (due(d, HIL_DDS_STATE, s->t_s))
		write_state(d, s);
	if (due(d, HIL_DDS_POSE, s->t_s))
		write_pose(d, s);
	if (due(d, HIL_DDS_TWIST, s->t_s))
		write_twist(d, s);
	if (due(d, HIL_DDS_IMU, s->t_s))
		write_imu(d, s);
	if (due(d, HIL_DDS_JOINTS, s->t_s))
		write_joints(d, s);
}

static void write_loop_stats(hil_dds *d, const stats_slot *s)
{
	const hil_stats *st = &s->st;
	hil_msg_dds__LoopStats_ m;
	memset(&m, 0, sizeof m);
	m.seq = ++d->seq[HIL_DDS_LOOP_STATS];
	m.tick = (int64_t)st->ticks;
	m.stamp = d->sim_time ? sim_time((double)st->ticks * d->dt_s) : to_time(s->stamp_ns);
	m.ticks = st->ticks;
	m.overruns = st->overruns;
	m.skipped_ticks = st->skipped_ticks;
	m.stale_events = st->stale_events;
	m.lockstep_timeouts = st->lockstep_timeouts;
	m.wake_p50_ns = hil_histo_pct(&st->wake, 0.5);
	m.wake_p99_ns = hil_histo_pct(&st->wake, 0.99);
	m.wake_max_ns = st->wake.max_ns;
	m.compute_p50_ns = hil_histo_pct(&st->compute, 0.5);
	m.compute_p99_ns = hil_histo_pct(&st->compute, 0.99);
	m.compute_max_ns = st->compute.max_ns;
	m.response_p50_ns = hil_histo_pct(&st->response, 0.5);
	m.response_p99_ns = hil_histo_pct(&st->response, 0.99);
	m.ring_pushed = atomic_load(&d->state.head);
	m.ring_dropped = hil_dds_dropped(d);
	write_one(d, HIL_DDS_LOOP_STATS, &m);
}

static void write_can_stats(hil_dds *d, const stats_slot *s)
{
	const hil_stats *st = &s->st;
	hil_msg_dds__RejectCount_ rej[HIL_REJ_N];
	hil_msg_dds__CanStats_ m;
	memset(&m, 0, sizeof m);
	m.seq = ++d->seq[HIL_DDS_CAN_STATS];
	m.tick = (int64_t)st->ticks;
	m.stamp = d->sim_time ? sim_time((double)st->ticks * d->dt_s) : to_time(s->stamp_ns);
	m.rx_frames = st->rx_frames;
	m.rx_applied = st->rx_applied;
	m.tx_frames = st->tx_frames;
	if (d->have_last_stats && s->stamp_ns > d->last_stats.stamp_ns) {
		double dt = (double)(s->stamp_ns - d->last_stats.stamp_ns) * 1e-9;
		m.rx_rate_hz = (double)(st->rx_frames - d->last_stats.st.rx_frames) / dt;
		m.tx_rate_hz = (double)(st->tx_frames - d->last_stats.st.tx_frames) / dt;
	}
	for (int r = 0; r < HIL_REJ_N; r++) {
		snprintf(rej[r].reason, sizeof rej[r].reason, "%s", hil_reject_name((hil_reject)r));
		rej[r].count = st->rejects[r];
		m.rejects_total += st->rejects[r];
	}
	m.rejects._length = m.rejects._maximum = HIL_REJ_N;
	m.rejects._buffer = rej;
	hil_msg_dds__IdCount_ ids[HIL_MAX_IDS];
	double dt = d->have_last_stats ? (double)(s->stamp_ns - d->last_stats.stamp_ns) * 1e-9 : 0;
	for (uint32_t i = 0; i < st->n_ids && i < HIL_MAX_IDS; i++) {
		const hil_id_count *c = &st->per_id[i];
		uint64_t before = 0;
		for (uint32_t k = 0; d->have_last_stats && k < d->last_stats.st.n_ids; k++) {
			const hil_id_count *o = &d->last_stats.st.per_id[k];
			if (o->id == c->id && o->ext == c->ext && o->tx == c->tx)
				before = o->frames;
		}
		ids[i] = (hil_msg_dds__IdCount_){.id = c->id, .extended = c->ext, .tx = c->tx,
						 .frames = c->frames,
						 .rate_hz = dt > 0 ? (double)(c->frames - before) / dt : 0};
	}
	m.per_id._length = m.per_id._maximum = st->n_ids < HIL_MAX_IDS ? st->n_ids : HIL_MAX_IDS;
	m.per_id._buffer = ids;
	m.rx_overflow = st->rx_overflow;
	m.rx_kernel_dropped = st->sock.rx_dropped;
	m.rx_bad_size = st->sock.rx_bad_size;
	m.tx_errors = st->tx_errors;
	m.tx_enobufs = st->sock.tx_enobufs;
	m.tx_backlog_dropped = st->sock.tx_dropped;
	m.tx_clamped = st->tx_clamped;
	m.link_down = st->sock.link_down;
	write_one(d, HIL_DDS_CAN_STATS, &m);
}

static void handle_stats(hil_dds *d, const stats_slot *s)
{
	if (d->period_s[HIL_DDS_LOOP_STATS] > 0 && s->stamp_ns < d->next_stats_ns)
		return;
	d->next_stats_ns = s->stamp_ns + (int64_t)(d->period_s[HIL_DDS_LOOP_STATS] * 1e9 * 0.9);
	write_loop_stats(d, s);
	write_can_stats(d, s);
	d->last_stats = *s;
	d->have_last_stats = 1;
}

static void handle_event(hil_dds *d, const event_slot *s)
{
	hil_msg_dds__Event_ m;
	memset(&m, 0, sizeof m);
	m.seq = ++d->seq[HIL_DDS_EVENTS];
	m.tick = s->tick;
	m.stamp = d->sim_time ? sim_time((double)s->tick * d->dt_s) : to_time(s->stamp_ns);
	m.kind = s->kind;
	memcpy(m.what, s->what, sizeof m.what);
	write_one(d, HIL_DDS_EVENTS, &m);
}

/* Empty every ring once; the number of entries handled. */
static size_t drain(hil_dds *d, state_slot *ss, stats_slot *st, event_slot *ev)
{
	size_t n = 0;
	while (ring_pop(&d->events, ev)) {
		handle_event(d, ev);
		n++;
	}
	while (ring_pop(&d->state, ss)) {
		handle_state(d, ss);
		n++;
	}
	while (ring_pop(&d->stats, st)) {
		handle_stats(d, st);
		n++;
	}
	return n;
}

static void sleep_ns(int64_t ns)
{
	struct timespec ts = {.tv_sec = (time_t)(ns / 1000000000), .tv_nsec = (long)(ns % 1000000000)};
	while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) == EINTR)
		;
}

static void *publisher_main(void *arg)
{
	hil_dds *d = arg;
	/* slots live here, not on the loop's side: the thread owns its copies */
	state_slot *ss = malloc(sizeof *ss);
	stats_slot *st = malloc(sizeof *st);
	event_slot *ev = malloc(sizeof *ev);
	if (!ss || !st || !ev)
		goto out;
	while (!atomic_load(&d->stop)) {
		int64_t stall = atomic_exchange(&d->stall_ns, 0);
		if (stall > 0)
			sleep_ns(stall);
		drain(d, ss, st, ev);
		sleep_ns(d->drain_ns);
	}
	drain(d, ss, st, ev);
out:
	free(ss);
	free(st);
	free(ev);
	return NULL;
}

/* --------------------------------------------------------------- setup */

static double rate_or(double hz, double dflt)
{
	return hz > 0 ? hz : dflt;
}

static int create_entities(hil_dds *d, const hil_dds_opts *o)
{
	char name[160];
	dds_domainid_t dom = o->domain < 0 ? DDS_DOMAIN_DEFAULT : (dds_domainid_t)o->domain;
	d->participant = dds_create_participant(dom, NULL, NULL);
	if (d->participant < 0) {
		fprintf(stderr, "hil dds: dds_create_participant(domain %d): %s\n", o->domain,
			dds_strretcode(d->participant));
		return -EIO;
	}
	dds_qos_t *pq = dds_create_qos();
	if (o->partition && *o->partition)
		dds_qset_partition1(pq, o->partition);
	d->publisher = dds_create_publisher(d->participant, pq, NULL);
	dds_delete_qos(pq);
	if (d->publisher < 0) {
		fprintf(stderr, "hil dds: dds_create_publisher: %s\n", dds_strretcode(d->publisher));
		return -EIO;
	}
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++) {
		if (hil_dds_topic_name(name, sizeof name, d->robot, (hil_dds_topic)t) < 0)
			return -ENAMETOOLONG;
		dds_qos_t *q = hil_dds_topic_qos((hil_dds_topic)t, 0);
		d->topic[t] = dds_create_topic(d->participant, hil_dds_topic_desc((hil_dds_topic)t), name, NULL, NULL);
		d->writer[t] = d->topic[t] < 0 ? d->topic[t] : dds_create_writer(d->publisher, d->topic[t], q, NULL);
		dds_delete_qos(q);
		if (d->writer[t] < 0) {
			fprintf(stderr, "hil dds: writer for %s: %s\n", name, dds_strretcode(d->writer[t]));
			return -EIO;
		}
	}
	if (d->sim_time) {   /* rt/clock: reliable, the last one kept (ROS's ClockQoS reader matches) */
		dds_qos_t *q = dds_create_qos();
		dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
		dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
		dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
		d->clock_topic = dds_create_topic(d->participant, &rosgraph_msgs_msg_dds__Clock__desc,
						  HIL_DDS_CLOCK_TOPIC, NULL, NULL);
		d->clock_writer = d->clock_topic < 0 ? d->clock_topic
						     : dds_create_writer(d->publisher, d->clock_topic, q, NULL);
		dds_delete_qos(q);
		if (d->clock_writer < 0) {
			fprintf(stderr, "hil dds: writer for %s: %s\n", HIL_DDS_CLOCK_TOPIC,
				dds_strretcode(d->clock_writer));
			return -EIO;
		}
	}
	return 0;
}

static int copy_ports(hil_dds *d, const hil_dds_opts *o)
{
	d->n_out = o->n_out;
	for (size_t i = 0; i < o->n_out; i++) {
		d->port_names[i] = strdup(o->out[i].name);
		d->port_units[i] = strdup(o->out[i].unit ? o->out[i].unit : "");
		if (!d->port_names[i] || !d->port_units[i])
			return -ENOMEM;
	}
	map_ports(&d->map, o->out, o->n_out);
	port_map *m = &d->map;   /* the joints' groups, by what they know */
	for (size_t j = 0; j < m->n_joints; j++) {
		if (m->j_eff[j] >= 0 && !(d->eff_scale[m->j_eff[j]] != 0))
			m->j_eff[j] = -1;   /* a current with no torque constant: no effort */
		unsigned has = (m->j_pos[j] >= 0) | (m->j_vel[j] >= 0) << 1 | (m->j_eff[j] >= 0) << 2;
		size_t g = 0;
		while (g < m->n_groups && m->g_has[g] != has)
			g++;
		if (g == m->n_groups)
			m->g_has[m->n_groups++] = has;
		m->g_name[g][m->g_n[g]] = m->j_name[j];
		m->g_joint[g][m->g_n[g]++] = j;
	}
	return 0;
}

static void destroy(hil_dds *d)
{
	if (d->participant > 0)
		dds_delete(d->participant);
	ring_free(&d->state);
	ring_free(&d->stats);
	ring_free(&d->events);
	for (size_t i = 0; i < d->n_out; i++) {
		free(d->port_names[i]);
		free(d->port_units[i]);
	}
	free(d);
}

int hil_dds_start(hil_dds **out, const hil_dds_opts *o)
{
	int rc = -EINVAL;
	*out = NULL;
	if (!o->robot || !*o->robot || strlen(o->robot) >= 64 || o->n_out > HIL_DDS_MAX_PORTS ||
	    (o->n_out && !o->out)) {
		fprintf(stderr, "hil dds: bad options (robot name 1..63 characters, at most %d ports)\n",
			HIL_DDS_MAX_PORTS);
		return -EINVAL;
	}
	hil_dds *d = calloc(1, sizeof *d);
	if (!d)
		return -ENOMEM;
	snprintf(d->robot, sizeof d->robot, "%s", o->robot);
	d->sim_time = o->sim_time, d->rep103 = o->rep103;
	d->dt_s = o->rate_hz > 0 ? 1 / o->rate_hz : 1e-3;
	snprintf(d->frame_world, sizeof d->frame_world, "%s", d->rep103 ? "world" : "world_ned");
	snprintf(d->frame_body, sizeof d->frame_body, "%s/%s", o->robot, d->rep103 ? "base_link" : "base_link_frd");
	for (size_t i = 0; o->effort_per_unit && i < o->n_out; i++)
		d->eff_scale[i] = isfinite(o->effort_per_unit[i]) ? o->effort_per_unit[i] : 0;
	double state_hz = rate_or(o->state_hz, 100);
	d->period_s[HIL_DDS_STATE] = d->period_s[HIL_DDS_POSE] = d->period_s[HIL_DDS_TWIST] = 1 / state_hz;
	d->period_s[HIL_DDS_IMU] = 1 / rate_or(o->imu_hz, 200);
	d->period_s[HIL_DDS_JOINTS] = 1 / rate_or(o->joints_hz, 100);
	d->period_s[HIL_DDS_LOOP_STATS] = d->period_s[HIL_DDS_CAN_STATS] = 1 / rate_or(o->stats_hz, 10);
	/* drained once per period of the fastest topic (each sample keeps the
	 * stamp it was taken at): a wake-up is a system call and a timer, which
	 * under user-mode-linux cost tens of microseconds each; 0.5-10 ms */
	double fastest = 1;
	for (int t = 0; t < HIL_DDS_N_TOPICS; t++)
		if (d->period_s[t] > 0 && d->period_s[t] < fastest)
			fastest = d->period_s[t];
	d->drain_ns = (int64_t)(fmin(fmax(fastest, 5e-4), 1e-2) * 1e9);
	size_t cap = o->ring_capacity ? o->ring_capacity : 1024;
	if ((rc = ring_init(&d->state, cap, sizeof(state_slot))) < 0 ||
	    (rc = ring_init(&d->stats, STATS_RING, sizeof(stats_slot))) < 0 ||
	    (rc = ring_init(&d->events, EVENT_RING, sizeof(event_slot))) < 0 ||
	    (rc = copy_ports(d, o)) < 0 || (rc = create_entities(d, o)) < 0)
		goto fail;
	atomic_init(&d->stop, 0);
	atomic_init(&d->stall_ns, 0);
	if ((rc = -pthread_create(&d->thread, NULL, publisher_main, d)) < 0) {
		fprintf(stderr, "hil dds: pthread_create: %s\n", strerror(-rc));
		goto fail;
	}
	d->thread_started = 1;
	*out = d;
	return 0;
fail:
	destroy(d);
	return rc;
}

int hil_dds_publish_manifest(hil_dds *d, const char *json)
{
	hil_msg_dds__Manifest_ m;
	memset(&m, 0, sizeof m);
	m.robot = d->robot;
	m.json = (char *)(json ? json : "{}");
	m.port_names._length = m.port_names._maximum = (uint32_t)d->n_out;
	m.port_names._buffer = d->port_names;
	m.port_units._length = m.port_units._maximum = (uint32_t)d->n_out;
	m.port_units._buffer = d->port_units;
	dds_return_t rc = dds_write(d->writer[HIL_DDS_MANIFEST], &m);
	if (rc < 0) {
		fprintf(stderr, "hil dds: writing the manifest: %s\n", dds_strretcode(rc));
		return -EIO;
	}
	d->published[HIL_DDS_MANIFEST]++;
	return 0;
}

void hil_dds_stop(hil_dds *d, hil_dds_report *r)
{
	if (!d)
		return;
	if (d->thread_started) {
		atomic_store(&d->stop, 1);
		pthread_join(d->thread, NULL);
	}
	if (r) {
		memset(r, 0, sizeof *r);
		r->pushed = atomic_load(&d->state.head);
		r->dropped = atomic_load(&d->state.dropped);
		r->stats_pushed = atomic_load(&d->stats.head);
		r->stats_dropped = atomic_load(&d->stats.dropped);
		r->events_pushed = atomic_load(&d->events.head);
		r->events_dropped = atomic_load(&d->events.dropped);
		memcpy(r->published, d->published, sizeof r->published);
		r->clock_published = d->clock_published;
		r->write_errors = d->write_errors;
	}
	destroy(d);
}

void hil_dds_efforts(const hil_config *c, double eff[HIL_DDS_MAX_PORTS])
{
	for (size_t k = 0; k < HIL_DDS_MAX_PORTS; k++)
		eff[k] = 0;
	const hil_plant_ops *ops = c->ops;
	void *plant = NULL;
	char err[256];
	const char *names[HIL_MAX_PARAMS];
	for (size_t i = 0; i < c->n_params && i < HIL_MAX_PARAMS; i++)
		names[i] = c->param_name[i];
	if (!ops || !ops->effort ||
	    ops->create(&plant, c->variant[0] ? c->variant : NULL, c->seed, c->n_params, names, c->param_value,
			err, sizeof err))
		return;
	for (size_t k = 0; k < ops->n_out && k < HIL_DDS_MAX_PORTS; k++)
		eff[k] = ops->effort(plant, k);
	ops->destroy(plant);
}

static void sink_state(void *ctx, int64_t tick, double t_s, const double *y, size_t n)
{
	hil_dds_push_state(ctx, tick, t_s, y, n);
}

static void sink_stats(void *ctx, const hil_stats *st)
{
	hil_dds_push_stats(ctx, st);
}

static void sink_event(void *ctx, int64_t tick, int kind, const char *what)
{
	hil_dds_push_event(ctx, tick, kind, what);
}

hil_sink hil_dds_sink(hil_dds *d)
{
	return (hil_sink){.ctx = d, .state = sink_state, .stats = sink_stats, .event = sink_event};
}
