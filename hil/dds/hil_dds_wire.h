/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_dds_wire.h - what the publisher and its subscribers (hil monitor,
 * the tests) must agree on: type descriptors, topic names and QoS.
 */
#ifndef HIL_DDS_WIRE_H
#define HIL_DDS_WIRE_H

#include <stddef.h>

#include <dds/dds.h>

#include "hil_dds.h"
#include "hil_msgs.h"
#include "ros2_msgs.h"

const dds_topic_descriptor_t *hil_dds_topic_desc(hil_dds_topic t);

/* "rt/<robot>/<suffix>" into buf; -ENAMETOOLONG when it does not fit. */
int hil_dds_topic_name(char *buf, size_t n, const char *robot, hil_dds_topic t);

/* A new QoS for topic t, writer (reader == 0) or reader side; free with
 * dds_delete_qos.  Both sides request what the other offers (see README). */
dds_qos_t *hil_dds_topic_qos(hil_dds_topic t, int reader);

/* High-rate state topics (best-effort, deadline monitored). */
int hil_dds_topic_is_state(hil_dds_topic t);

#define HIL_DDS_CLOCK_TOPIC "rt/clock"  /* ROS 2's /clock: simulated time */
#define HIL_DDS_WRITER_DEADLINE_MS 500  /* writers promise a sample at least this often */
#define HIL_DDS_READER_DEADLINE_MS 1000 /* a monitor calls a topic late past this */
#define HIL_DDS_LIVELINESS_MS 1000

#endif
