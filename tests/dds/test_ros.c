/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_ros.c - the ROS 2 conventions of the DDS publisher, read back by a
 * subscriber in this process (hil/dds/README.md, "ROS 2 conventions"):
 *
 *   - simulated time: the manta's state pushed as a lockstep run pushes it,
 *     2 s of ticks as fast as the host goes: rt/clock follows the simulated
 *     time (never back, to its last sample, far ahead of the wall clock's
 *     advance), and every header stamp is its sample's simulated time; with
 *     wall stamps, stamps are the host's clock and there is no rt/clock;
 *   - REP 103: one state published with the plant's frames and with ENU/FLU:
 *     positions, body vectors, the accelerometer's sign and the attitude
 *     (each body axis seen in the world) change exactly by the frame change;
 *   - joint_states: the cranks' effort in N m (current x torque constant x
 *     gear x efficiency), and the servos' velocity and effort absent, not 0.
 *
 * usage: test_ros XML
 */
#include "harness.h"
#include "hil_dds_wire.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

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

static double now_s(clockid_t c)
{
	struct timespec ts;
	clock_gettime(c, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double stamp_s(builtin_interfaces_msg_dds__Time_ t)
{
	return (double)t.sec + 1e-9 * (double)t.nanosec;
}

typedef struct sub {
	dds_entity_t part, rd[HIL_DDS_N_TOPICS], clock;
} sub;

static dds_entity_t reader(dds_entity_t part, const dds_topic_descriptor_t *desc, const char *name, dds_qos_t *q)
{
	dds_entity_t t = dds_create_topic(part, desc, name, NULL, NULL);
	dds_entity_t r = t < 0 ? t : dds_create_reader(part, t, q, NULL);
	dds_delete_qos(q);
	return r;
}

static int sub_open(sub *s, int domain, const char *robot)
{
	char name[160];
	s->part = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
	if (s->part < 0)
		return -1;
	for (int t = 0; t <= HIL_DDS_STATE; t++) {
		hil_dds_topic_name(name, sizeof name, robot, (hil_dds_topic)t);
		dds_qos_t *q = hil_dds_topic_qos((hil_dds_topic)t, 1);
		dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
		if ((s->rd[t] = reader(s->part, hil_dds_topic_desc((hil_dds_topic)t), name, q)) < 0)
			return -1;
	}
	/* ROS 2's clock subscription: best effort, the last one (ClockQoS); kept all here to count */
	dds_qos_t *q = dds_create_qos();
	dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
	dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
	s->clock = reader(s->part, &rosgraph_msgs_msg_dds__Clock__desc, HIL_DDS_CLOCK_TOPIC, q);
	return s->clock < 0 ? -1 : 0;
}

/* Wait until the publisher's writers matched this subscriber's readers. */
static void sub_wait_match(sub *s, int with_clock)
{
	for (int i = 0; i < 400; i++) {
		int ok = 1;
		for (int t = 0; t <= HIL_DDS_STATE; t++) {
			dds_subscription_matched_status_t m;
			ok &= dds_get_subscription_matched_status(s->rd[t], &m) == 0 && m.current_count > 0;
		}
		if (with_clock) {
			dds_subscription_matched_status_t m;
			ok &= dds_get_subscription_matched_status(s->clock, &m) == 0 && m.current_count > 0;
		}
		if (ok)
			return;
		usleep(10000);
	}
}

/* Take up to n samples of reader r into msgs (each of size sz); the count. */
static int take_all(dds_entity_t r, void *msgs, size_t sz, int n)
{
	int got = 0;
	for (;;) {
		void *ptr[64];
		dds_sample_info_t info[64];
		for (int i = 0; i < 64; i++)
			ptr[i] = NULL;
		int k = dds_take(r, ptr, info, 64, 64);
		if (k <= 0)
			return got;
		for (int i = 0; i < k; i++)
			if (info[i].valid_data && got < n)
				memcpy((char *)msgs + (size_t)got++ * sz, ptr[i], sz);
		dds_return_loan(r, ptr, k);
	}
}

/* The header's frame_id of reader r's first sample (read, not taken: the
 * string lives in the loan). */
static void first_frame(dds_entity_t r, size_t header_off, char *out, size_t n)
{
	void *ptr[1] = {NULL};
	dds_sample_info_t info[1];
	out[0] = 0;
	int k = dds_read(r, ptr, info, 1, 1);
	if (k > 0 && info[0].valid_data) {
		const std_msgs_msg_dds__Header_ *h = (const void *)((const char *)ptr[0] + header_off);
		snprintf(out, n, "%s", h->frame_id ? h->frame_id : "");
	}
	if (k > 0)
		dds_return_loan(r, ptr, k);
}

/* ------------------------------------------------------------ helpers */

typedef struct qv {
	double w, x, y, z;
} qv;

static void rot(qv q, const double v[3], double out[3])
{
	/* v' = q v q* */
	double tx = 2 * (q.y * v[2] - q.z * v[1]), ty = 2 * (q.z * v[0] - q.x * v[2]),
	       tz = 2 * (q.x * v[1] - q.y * v[0]);
	out[0] = v[0] + q.w * tx + q.y * tz - q.z * ty;
	out[1] = v[1] + q.w * ty + q.z * tx - q.x * tz;
	out[2] = v[2] + q.w * tz + q.x * ty - q.y * tx;
}

static qv qof(geometry_msgs_msg_dds__Quaternion_ q)
{
	return (qv){q.w, q.x, q.y, q.z};
}

static int port(const hil_plant_ops *ops, const char *name)
{
	int k = hil_port_index(ops->out, ops->n_out, name);
	if (k < 0) {
		printf("FAIL no port %s\n", name);
		exit(1);
	}
	return k;
}

static hil_dds *start(int domain, const char *robot, int sim, int rep103, const double *eff)
{
	const hil_plant_ops *ops = hil_plant_find("manta");
	hil_dds_opts o = {.robot = robot, .domain = domain, .out = ops->out, .n_out = ops->n_out,
			  .sim_time = sim, .rate_hz = 1000, .rep103 = rep103, .effort_per_unit = eff};
	hil_dds *d = NULL;
	return hil_dds_start(&d, &o) == 0 ? d : NULL;
}

/* ------------------------------------------------------- simulated time */

static void t_sim_time(int domain)
{
	const hil_plant_ops *ops = hil_plant_find("manta");
	char robot[32];
	snprintf(robot, sizeof robot, "s%ld", (long)getpid());
	sub s;
	CHECK(sub_open(&s, domain, robot) == 0, "subscriber");
	hil_dds *d = start(domain, robot, 1, 0, NULL);
	CHECK(d, "hil_dds_start");
	if (!d)
		return;
	sub_wait_match(&s, 1);
	double y[HIL_DDS_MAX_PORTS] = {0};
	int pn = port(ops, "pos.n");
	double w0 = now_s(CLOCK_MONOTONIC);
	for (int k = 0; k < 2000; k++) {   /* a lockstep run: ticks as fast as they come */
		double t = k * 1e-3;
		y[pn] = t;   /* each sample says its own simulated time */
		hil_dds_push_state(d, k, t, y, ops->n_out);
		if (k % 50 == 0)
			usleep(1000);   /* the plant's step and the board's round trip */
	}
	double wall = now_s(CLOCK_MONOTONIC) - w0;
	usleep(300000);
	hil_dds_report rep;
	hil_dds_stop(d, &rep);
	usleep(200000);
	static rosgraph_msgs_msg_dds__Clock_ ck[4096];
	int nc = take_all(s.clock, ck, sizeof ck[0], 4096);
	int mono = 1;
	for (int i = 1; i < nc; i++)
		mono &= stamp_s(ck[i].clock) > stamp_s(ck[i - 1].clock);
	double last = nc ? stamp_s(ck[nc - 1].clock) : -1;
	CHECK(nc >= 150 && mono && fabs(last - 1.99) < 1e-9 && rep.clock_published >= (uint64_t)nc,
	      "rt/clock: %d samples (%llu written), monotonic %d, last %.6f s (want 1.99)", nc,
	      (unsigned long long)rep.clock_published, mono, last);
	CHECK(last > 3 * wall, "rt/clock advanced %.3f s in %.3f s of wall time: at the lockstep's pace", last,
	      wall);
	static geometry_msgs_msg_dds__PoseStamped_ ps[4096];
	int np = take_all(s.rd[HIL_DDS_POSE], ps, sizeof ps[0], 4096);
	int same = np > 0;
	for (int i = 0; i < np; i++)
		same &= fabs(stamp_s(ps[i].header.stamp) - ps[i].pose.position.x) < 1e-9;
	CHECK(same && np >= 150, "pose: %d samples, each stamped with its simulated time: %d", np, same);
	static hil_msg_dds__State_ st[4096];
	int ns = take_all(s.rd[HIL_DDS_STATE], st, sizeof st[0], 4096);
	same = ns > 0;
	for (int i = 0; i < ns; i++)
		same &= fabs(stamp_s(st[i].stamp) - st[i].t_s) < 1e-9;
	CHECK(same, "state: %d samples stamped with t_s: %d", ns, same);
	printf("  simulated time: rt/clock %d samples to %.3f s in %.3f s wall (%.0fx), pose stamps = t (%d)\n",
	       nc, last, wall, last / wall, np);
	dds_delete(s.part);
}

static void t_wall_time(int domain)
{
	const hil_plant_ops *ops = hil_plant_find("manta");
	char robot[32];
	snprintf(robot, sizeof robot, "w%ld", (long)getpid());
	sub s;
	CHECK(sub_open(&s, domain, robot) == 0, "subscriber");
	hil_dds *d = start(domain, robot, 0, 0, NULL);
	CHECK(d, "hil_dds_start");
	if (!d)
		return;
	sub_wait_match(&s, 0);
	double y[HIL_DDS_MAX_PORTS] = {0};
	double w0 = now_s(CLOCK_REALTIME);
	for (int k = 0; k < 300; k++) {
		hil_dds_push_state(d, k, k * 1e-3, y, ops->n_out);
		usleep(1000);
	}
	usleep(200000);
	hil_dds_report rep;
	hil_dds_stop(d, &rep);
	double w1 = now_s(CLOCK_REALTIME);
	static geometry_msgs_msg_dds__PoseStamped_ ps[1024];
	int np = take_all(s.rd[HIL_DDS_POSE], ps, sizeof ps[0], 1024);
	int host = np > 0;
	for (int i = 0; i < np; i++)
		host &= stamp_s(ps[i].header.stamp) >= w0 - 1e-3 && stamp_s(ps[i].header.stamp) <= w1;
	static rosgraph_msgs_msg_dds__Clock_ ck[16];
	int nc = take_all(s.clock, ck, sizeof ck[0], 16);
	CHECK(host && nc == 0 && rep.clock_published == 0, "wall stamps: %d poses on the host's clock %d, rt/clock %d",
	      np, host, nc);
	printf("  wall stamps: %d poses stamped by the host's clock, no rt/clock\n", np);
	dds_delete(s.part);
}

/* ------------------------------------------------------------- REP 103 */

typedef struct got {
	geometry_msgs_msg_dds__PoseStamped_ pose;
	geometry_msgs_msg_dds__TwistStamped_ twist;
	sensor_msgs_msg_dds__Imu_ imu;
	int n_pose, n_twist, n_imu;
	char frame_w[64], frame_b[64];
} got;

static void one_state(int domain, int rep103, const double *eff, got *g, int want_joints, double *crank_eff,
		      int *groups_ok)
{
	const hil_plant_ops *ops = hil_plant_find("manta");
	char robot[32];
	snprintf(robot, sizeof robot, "r%d%ld", rep103, (long)getpid());
	sub s;
	CHECK(sub_open(&s, domain, robot) == 0, "subscriber");
	hil_dds *d = start(domain, robot, 1, rep103, eff);
	CHECK(d, "hil_dds_start");
	if (!d)
		return;
	sub_wait_match(&s, 1);
	double y[HIL_DDS_MAX_PORTS] = {0};
	static const struct {
		const char *p;
		double v;
	} vals[] = {
		{"pos.n", 1.0},    {"pos.e", 2.0},      {"pos.d", 0.5},     {"att.roll", 0.2},
		{"att.pitch", -0.3}, {"att.yaw", 0.7},  {"vel.u", 0.4},     {"vel.v", 0.05},
		{"vel.w", -0.02},  {"rate.p", 0.1},     {"rate.q", -0.2},   {"rate.r", 0.3},
		{"imu_f.x", 0.3},  {"imu_f.y", -0.1},   {"imu_f.z", -9.81}, {"imu_w.x", 0.11},
		{"imu_w.y", -0.21}, {"imu_w.z", 0.31},  {"motor_i.L1", 2.0}, {"crank.L1", 1.0},
		{"enc_vel.L1", 6.0}, {"servo_pos.P1", 0.25},
	};
	for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++)
		y[port(ops, vals[i].p)] = vals[i].v;
	for (int k = 0; k < 20; k++) {
		hil_dds_push_state(d, k, k * 0.01, y, ops->n_out);
		usleep(2000);
	}
	usleep(200000);
	hil_dds_stop(d, NULL);
	usleep(100000);
	static geometry_msgs_msg_dds__PoseStamped_ ps[64];
	static geometry_msgs_msg_dds__TwistStamped_ tw[64];
	static sensor_msgs_msg_dds__Imu_ im[64];
	first_frame(s.rd[HIL_DDS_POSE], offsetof(geometry_msgs_msg_dds__PoseStamped_, header), g->frame_w,
		    sizeof g->frame_w);
	first_frame(s.rd[HIL_DDS_TWIST], offsetof(geometry_msgs_msg_dds__TwistStamped_, header), g->frame_b,
		    sizeof g->frame_b);
	g->n_pose = take_all(s.rd[HIL_DDS_POSE], ps, sizeof ps[0], 64);
	g->n_twist = take_all(s.rd[HIL_DDS_TWIST], tw, sizeof tw[0], 64);
	g->n_imu = take_all(s.rd[HIL_DDS_IMU], im, sizeof im[0], 64);
	if (g->n_pose)
		g->pose = ps[0];   /* its strings are gone with the loan: the frames are read above */
	if (g->n_twist)
		g->twist = tw[0];
	if (g->n_imu)
		g->imu = im[0];
	if (want_joints) {
		/* the loaned samples hold the sequences: read them before the loan goes back */
		void *ptr[64] = {NULL};
		dds_sample_info_t info[64];
		int k = dds_take(s.rd[HIL_DDS_JOINTS], ptr, info, 64, 64);
		int ok = k > 0, seen_crank = 0, seen_servo = 0;
		for (int i = 0; i < k; i++) {
			const sensor_msgs_msg_dds__JointState_ *m = ptr[i];
			if (!info[i].valid_data)
				continue;
			uint32_t n = m->name._length;
			ok &= (m->position._length == n || m->position._length == 0) &&
			      (m->velocity._length == n || m->velocity._length == 0) &&
			      (m->effort._length == n || m->effort._length == 0);
			for (uint32_t j = 0; j < n; j++) {
				if (!strcmp(m->name._buffer[j], "crank_L1") && m->effort._length) {
					*crank_eff = m->effort._buffer[j];
					seen_crank = 1;
					ok &= fabs(m->velocity._buffer[j] - 6.0) < 1e-12 && fabs(m->position._buffer[j] - 1.0) < 1e-12;
				}
				if (!strcmp(m->name._buffer[j], "servo_pos_P1")) {
					seen_servo = 1;
					ok &= m->velocity._length == 0 && m->effort._length == 0 && m->position._length == n &&
					      fabs(m->position._buffer[j] - 0.25) < 1e-12;
				}
			}
		}
		if (k > 0)
			dds_return_loan(s.rd[HIL_DDS_JOINTS], ptr, k);
		*groups_ok = ok && seen_crank && seen_servo;
	}
	dds_delete(s.part);
}

static void t_rep103(int domain)
{
	got a = {0}, b = {0};
	double eff[HIL_DDS_MAX_PORTS] = {0}, ce = NAN;
	const hil_plant_ops *ops = hil_plant_find("manta");
	int groups = 0;
	/* the manta's torque constant x gear x efficiency, from the plant itself */
	void *pl = NULL;
	char err[128];
	CHECK(ops->create(&pl, NULL, 1, 0, NULL, NULL, err, sizeof err) == 0, "manta create");
	for (size_t k = 0; pl && k < ops->n_out; k++)
		eff[k] = ops->effort(pl, k);
	if (pl)
		ops->destroy(pl);
	double per_a = eff[port(ops, "motor_i.L1")];
	one_state(domain, 0, eff, &a, 1, &ce, &groups);
	one_state(domain, 1, NULL, &b, 0, NULL, NULL);
	CHECK(a.n_pose && b.n_pose && a.n_twist && b.n_twist && a.n_imu && b.n_imu, "samples %d %d %d / %d %d %d",
	      a.n_pose, a.n_twist, a.n_imu, b.n_pose, b.n_twist, b.n_imu);
	CHECK(fabs(per_a - 0.8 * 90 * 0.0105) < 1e-12 && fabs(ce - 2.0 * per_a) < 1e-12 && groups,
	      "joint_states: crank_L1 effort %.6g N m for 2 A (%.6g N m/A), arrays full or empty %d", ce, per_a,
	      groups);
	const double e = 1e-12;
	/* positions NED (n, e, d) -> ENU (e, n, -d) */
	CHECK(fabs(a.pose.pose.position.x - 1) < e && fabs(b.pose.pose.position.x - 2) < e &&
	      fabs(b.pose.pose.position.y - 1) < e && fabs(b.pose.pose.position.z + 0.5) < e,
	      "pose position NED (%g %g %g) ENU (%g %g %g)", a.pose.pose.position.x, a.pose.pose.position.y,
	      a.pose.pose.position.z, b.pose.pose.position.x, b.pose.pose.position.y, b.pose.pose.position.z);
	/* body vectors FRD (x, y, z) -> FLU (x, -y, -z) */
	CHECK(fabs(b.twist.twist.linear.x - a.twist.twist.linear.x) < e &&
	      fabs(b.twist.twist.linear.y + a.twist.twist.linear.y) < e &&
	      fabs(b.twist.twist.linear.z + a.twist.twist.linear.z) < e &&
	      fabs(b.twist.twist.angular.x - a.twist.twist.angular.x) < e &&
	      fabs(b.twist.twist.angular.y + a.twist.twist.angular.y) < e &&
	      fabs(b.twist.twist.angular.z + a.twist.twist.angular.z) < e, "twist FRD -> FLU");
	CHECK(fabs(a.imu.linear_acceleration.z + 9.81) < e && fabs(b.imu.linear_acceleration.z - 9.81) < e &&
	      fabs(b.imu.linear_acceleration.y - 0.1) < e && fabs(b.imu.angular_velocity.y - 0.21) < e,
	      "imu: level at rest FRD z %g, FLU z %g", a.imu.linear_acceleration.z, b.imu.linear_acceleration.z);
	/* the attitude: each FLU body axis, seen in ENU, is the FRD one's seen in NED, moved to ENU */
	qv qa = qof(a.pose.pose.orientation), qb = qof(b.pose.pose.orientation);
	double worst = 0;
	for (int ax = 0; ax < 3; ax++) {
		double flu[3] = {ax == 0, ax == 1, ax == 2}, frd[3] = {flu[0], -flu[1], -flu[2]}, wn[3], we[3];
		rot(qa, frd, wn);
		rot(qb, flu, we);
		double want[3] = {wn[1], wn[0], -wn[2]};
		for (int i = 0; i < 3; i++)
			worst = fmax(worst, fabs(we[i] - want[i]));
	}
	double nq = sqrt(qb.w * qb.w + qb.x * qb.x + qb.y * qb.y + qb.z * qb.z);
	CHECK(worst < 1e-12 && fabs(nq - 1) < 1e-12, "attitude NED/FRD -> ENU/FLU: worst axis error %.3g, |q| %.15g",
	      worst, nq);
	CHECK(!strcmp(a.frame_w, "world_ned") && !strcmp(b.frame_w, "world") && strstr(a.frame_b, "/base_link_frd") &&
	      strstr(b.frame_b, "/base_link") && !strstr(b.frame_b, "_frd"), "frames: %s %s / %s %s", a.frame_w,
	      a.frame_b, b.frame_w, b.frame_b);
	printf("  REP 103: position, twist, accelerometer (%g -> %g), attitude (axis error %.1g) and frames "
	       "(%s, %s) by the frame change; crank effort %.4g N m for 2 A\n", a.imu.linear_acceleration.z,
	       b.imu.linear_acceleration.z, worst, b.frame_w, b.frame_b, ce);
}

int main(int argc, char **argv)
{
	if (argc != 2) {
		fprintf(stderr, "usage: test_ros XML\n");
		return 2;
	}
	use_local_config(argv[1]);
	int base = 50 + (int)(getpid() % 40) * 3;   /* domains of this run's own */
	t_sim_time(base);
	t_wall_time(base + 1);
	t_rep103(base + 2);
	printf("%s (%d failures)\n", g_fail ? "FAIL" : "PASS", g_fail);
	return g_fail ? 1 : 0;
}
