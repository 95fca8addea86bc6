/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_dds.h - the bridge's state over DDS (Eclipse Cyclone DDS).
 *
 * The loop thread hands snapshots over with the hil_dds_push_* calls: each
 * is a copy into a preallocated lock-free single-producer ring (no locks,
 * no allocation, no system call).  A full ring overwrites its oldest entry,
 * which the publisher thread counts as dropped.  The publisher thread
 * decimates per topic and writes; a stalled DDS only makes the ring drop.
 *
 * Topics (<robot> from the options; types in ros2_msgs.idl, hil_msgs.idl):
 *   rt/<robot>/imu           sensor_msgs::msg::dds_::Imu_
 *   rt/<robot>/pose          geometry_msgs::msg::dds_::PoseStamped_
 *   rt/<robot>/twist         geometry_msgs::msg::dds_::TwistStamped_
 *   rt/<robot>/joint_states  sensor_msgs::msg::dds_::JointState_
 *   rt/<robot>/state         hil::msg::dds_::State_
 *   rt/<robot>/loop_stats    hil::msg::dds_::LoopStats_
 *   rt/<robot>/can_stats     hil::msg::dds_::CanStats_
 *   rt/<robot>/events        hil::msg::dds_::Event_
 *   rt/<robot>/manifest      hil::msg::dds_::Manifest_
 *   rt/clock                 rosgraph_msgs::msg::dds_::Clock_ (simulated time only)
 *
 * ROS 2 conventions (hil/dds/README.md, "ROS 2 conventions"):
 *   - stamps: the header stamps, and every other stamp, in simulated time
 *     (t = tick / rate from the run's start) when sim_time is set, with the
 *     simulated time on rt/clock, so that use_sim_time nodes follow a
 *     lockstep or replayed run at its own pace; else the host's clock
 *     (CLOCK_REALTIME) and no rt/clock;
 *   - frames: the plant's own by default, world NED ("world_ned") and body
 *     FRD ("<robot>/base_link_frd"); with rep103 the ROS topics (imu, pose,
 *     twist) in REP 103's ENU ("world") and FLU ("<robot>/base_link"); the
 *     hil state topic keeps the plant's;
 *   - the accelerometer is the specific force (what it reads: at rest and
 *     level +9.81 m/s^2 along the body's up axis: z = -9.81 in FRD, +9.81
 *     in FLU);
 *   - joint_states: position [rad], velocity [rad/s], effort [N m] at the
 *     joint (a motor's current x its effort_per_unit); a value no port
 *     gives is not zero but absent: the joints are sent in groups, one
 *     message each, whose arrays are either full or empty.
 */
#ifndef HIL_DDS_H
#define HIL_DDS_H

#include <stddef.h>
#include <stdint.h>

#include "hil.h"

#define HIL_DDS_MAX_PORTS 64
#define HIL_DDS_EVENT_TEXT 96 /* bytes of an event's text, NUL included */

typedef enum hil_dds_topic {
	HIL_DDS_IMU = 0,
	HIL_DDS_POSE,
	HIL_DDS_TWIST,
	HIL_DDS_JOINTS,
	HIL_DDS_STATE,
	HIL_DDS_LOOP_STATS,
	HIL_DDS_CAN_STATS,
	HIL_DDS_EVENTS,
	HIL_DDS_MANIFEST,
	HIL_DDS_N_TOPICS
} hil_dds_topic;

/* "imu", "pose", ... : the last part of the topic name. */
const char *hil_dds_topic_suffix(hil_dds_topic t);

/* Event kinds (hil_dds_push_event's `kind`). */
enum { HIL_DDS_EV_INFO = HIL_EVK_INFO, HIL_DDS_EV_STALE = HIL_EVK_STALE,
       HIL_DDS_EV_FRESH = HIL_EVK_FRESH, HIL_DDS_EV_LOCKSTEP_TIMEOUT = HIL_EVK_LOCKSTEP_TIMEOUT,
       HIL_DDS_EV_REJECT = HIL_EVK_REJECT, HIL_DDS_EV_OVERRUN = HIL_EVK_OVERRUN,
       HIL_DDS_EV_FAULT = HIL_EVK_FAULT, HIL_DDS_EV_WATCHDOG = HIL_EVK_WATCHDOG,
       HIL_DDS_EV_PLANT_ERROR = HIL_EVK_PLANT_ERROR, HIL_DDS_EV_TX_CLAMP = HIL_EVK_TX_CLAMP };

typedef struct hil_dds_opts {
	const char *robot;        /* topic names rt/<robot>/...; required */
	int domain;               /* DDS domain id; < 0: the default domain */
	const char *partition;    /* NULL or "": the default partition */
	const hil_port *out;      /* the plant's output ports: names map to fields */
	size_t n_out;             /* <= HIL_DDS_MAX_PORTS */
	/* Publication rates [Hz] by simulation time; 0 takes the default:
	 * state 100, imu 200, joints 100 (pose, twist follow state), stats 10. */
	double state_hz, imu_hz, joints_hz, stats_hz;
	size_t ring_capacity;     /* state snapshots; 0: 1024 (5 s of 200 Hz topics) */
	int sim_time;             /* stamps in simulated time, and rt/clock (see above) */
	double rate_hz;           /* the loop's rate: an event's or stats' tick to time */
	int rep103;               /* ROS topics in ENU/FLU (see above) */
	/* Per output port (n_out, or NULL): the joint torque per unit of the
	 * port [N m per A] where it is a motor's current, else 0 (the plant's
	 * hil_plant_ops.effort). */
	const double *effort_per_unit;
} hil_dds_opts;

typedef struct hil_dds_report {
	uint64_t pushed;                          /* state snapshots handed over */
	uint64_t dropped;                         /* ... overwritten before publication */
	uint64_t stats_pushed, stats_dropped;
	uint64_t events_pushed, events_dropped;
	uint64_t published[HIL_DDS_N_TOPICS];     /* samples written, per topic */
	uint64_t clock_published;                 /* rt/clock samples */
	uint64_t write_errors;
} hil_dds_report;

typedef struct hil_dds hil_dds;

/* Create the participant, topics, writers and the publisher thread.
 * 0, or a negative errno-style code with a message on stderr. */
int hil_dds_start(hil_dds **d, const hil_dds_opts *o);

/* Loop thread.  y holds the plant outputs in the order of o->out. */
void hil_dds_push_state(hil_dds *d, int64_t tick, double t_s, const double *y, size_t n);
void hil_dds_push_stats(hil_dds *d, const hil_stats *st);
void hil_dds_push_event(hil_dds *d, int64_t tick, int kind, const char *what);

/* Setup time (not the loop): the run manifest, reliable and transient-local. */
int hil_dds_publish_manifest(hil_dds *d, const char *json);

/* Join the publisher thread (after it has drained the rings), delete the
 * entities and free; r (may be NULL) gets the counts. */
void hil_dds_stop(hil_dds *d, hil_dds_report *r);

/* For tests: the publisher thread sleeps `s` seconds before its next
 * drain, as a blocked DDS write would. */
void hil_dds_test_stall(hil_dds *d, double s);

/* Cumulative drop count so far (any thread). */
uint64_t hil_dds_dropped(const hil_dds *d);

/* Setup time: eff[k] for each of c's plant's output ports, its joint torque
 * per unit (hil_plant_ops.effort, on an instance made from c's parameters
 * and destroyed again; all 0 when the plant has none). */
void hil_dds_efforts(const hil_config *c, double eff[HIL_DDS_MAX_PORTS]);

/* The loop's sink (hil_run_opts.sink) onto this publisher's rings. */
hil_sink hil_dds_sink(hil_dds *d);

#endif
