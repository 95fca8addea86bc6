/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * The table of `hil` subcommands, as X-macro rows HIL_CMD(name, function,
 * summary).  A name of two words ("reproduce manta") is matched against the
 * first two arguments.  Each plant's tools add their rows in their own file.
 */
HIL_CMD("run", cmd_run, "run the bridge: a plant against a CAN bus (realtime, lockstep, replay)")
HIL_CMD("test", cmd_test, "scripted faults against a controller board: scenarios, expectations, a verdict (JUnit)")
HIL_CMD("campaign", cmd_campaign, "fault campaigns: a scenario over a matrix of faults, here, on Slurm or GNU parallel; the report")
HIL_CMD("faults", cmd_faults, "the fault registry: every fault kind a scenario may name (--list)")
HIL_CMD("dbc list", cmd_dbc_list, "list a DBC catalog: messages, signals, units, cycle times")
HIL_CMD("dbc encode", cmd_dbc_encode, "encode physical signal values into a frame ID#HEXDATA")
HIL_CMD("dbc decode", cmd_dbc_decode, "decode candump lines (file, stdin or a live interface)")
HIL_CMD("can dump", cmd_can_dump, "print frames from a CAN interface as candump -L lines")
HIL_CMD("can send", cmd_can_send, "send ID#DATA frames on a CAN interface, as cansend")
HIL_CMD("can play", cmd_can_play, "send the frames of a candump log, as canplayer")
HIL_CMD("simulate", cmd_simulate, "synthetic data with a known answer: plant and reference controller in closed loop")
HIL_CMD("explain", cmd_explain, "what the model gets wrong on measured data: the cause, fitted, and the held-out gain")
HIL_CMD("plot", cmd_plot, "SVG plots of a recording's state.csv")
HIL_CMD("bench loop", cmd_bench_loop, "measure the loop: wake-up latency beside cyclictest, compute time, lockstep speed")
HIL_CMD("bench codec", cmd_bench_codec, "measure DBC encode+decode rate on a catalog")
HIL_CMD("bench vcan", cmd_bench_vcan, "measure sustained loss-free send/receive on a CAN interface")
HIL_CMD("bench calls", cmd_bench_calls, "measure what the bus's system calls cost: a receive, a poll, a frame, a round trip")
#include "manta/commands.h"
#include "fish/commands.h"
HIL_CMD("monitor", cmd_monitor, "subscribe to a bridge's DDS topics: live view, CSV or JSON lines")
