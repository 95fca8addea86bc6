/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * wire.c - topic names, types and QoS shared by publisher and subscribers.
 */
#include "hil_dds_wire.h"

#include <errno.h>
#include <stdio.h>

static const char *const suffix[HIL_DDS_N_TOPICS] = {
	"imu", "pose", "twist", "joint_states", "state", "loop_stats", "can_stats", "events", "manifest",
};

const char *hil_dds_topic_suffix(hil_dds_topic t)
{
	return (unsigned)t < HIL_DDS_N_TOPICS ? suffix[t] : "?";
}

const dds_topic_descriptor_t *hil_dds_topic_desc(hil_dds_topic t)
{
	switch (t) {
	case HIL_DDS_IMU: return &sensor_msgs_msg_dds__Imu__desc;
	case HIL_DDS_POSE: return &geometry_msgs_msg_dds__PoseStamped__desc;
	case HIL_DDS_TWIST: return &geometry_msgs_msg_dds__TwistStamped__desc;
	case HIL_DDS_JOINTS: return &sensor_msgs_msg_dds__JointState__desc;
	case HIL_DDS_STATE: return &hil_msg_dds__State__desc;
	case HIL_DDS_LOOP_STATS: return &hil_msg_dds__LoopStats__desc;
	case HIL_DDS_CAN_STATS: return &hil_msg_dds__CanStats__desc;
	case HIL_DDS_EVENTS: return &hil_msg_dds__Event__desc;
	case HIL_DDS_MANIFEST: return &hil_msg_dds__Manifest__desc;
	default: return NULL;
	}
}

int hil_dds_topic_name(char *buf, size_t n, const char *robot, hil_dds_topic t)
{
	int w = snprintf(buf, n, "rt/%s/%s", robot, hil_dds_topic_suffix(t));
	return w < 0 || (size_t)w >= n ? -ENAMETOOLONG : 0;
}

int hil_dds_topic_is_state(hil_dds_topic t)
{
	return t <= HIL_DDS_STATE;
}

dds_qos_t *hil_dds_topic_qos(hil_dds_topic t, int reader)
{
	dds_qos_t *q = dds_create_qos();
	if (!q)
		return NULL;
	if (hil_dds_topic_is_state(t)) {
		/* Fresh beats complete: a lost sample is superseded within ms.
		 * A reader keeps a few so that a burst from one drain survives
		 * until it takes them. */
		dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
		dds_qset_history(q, DDS_HISTORY_KEEP_LAST, reader ? 1024 : 8);
		dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
		dds_qset_deadline(q, DDS_MSECS(reader ? HIL_DDS_READER_DEADLINE_MS : HIL_DDS_WRITER_DEADLINE_MS));
	} else if (t == HIL_DDS_LOOP_STATS || t == HIL_DDS_CAN_STATS) {
		/* Low rate, and a monitor wants each one; never worth blocking for. */
		dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
		dds_qset_history(q, DDS_HISTORY_KEEP_LAST, reader ? 16 : 4);
		dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
		dds_qset_deadline(q, DDS_MSECS(reader ? HIL_DDS_READER_DEADLINE_MS : HIL_DDS_WRITER_DEADLINE_MS));
	} else {
		/* Events and the manifest: a late subscriber must get them. */
		dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
		dds_qset_history(q, DDS_HISTORY_KEEP_LAST, t == HIL_DDS_MANIFEST ? 1 : 256);
		dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
		/* what a late joiner gets is bounded by the durability service's
		 * history (default: the last one), not by the writer's */
		int depth = t == HIL_DDS_MANIFEST ? 1 : 256;
		dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
					    DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
	}
	if (!reader)
		dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(HIL_DDS_LIVELINESS_MS));
	return q;
}
