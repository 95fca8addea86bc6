/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * monitor_main.c - `hil monitor` as a program of its own, so that the dds
 * tests run the real monitor as an independent subscriber process.
 */
#include "hil_cmd.h"

int cmd_monitor(int argc, char **argv); /* a row of commands.h once `hil` has it */

int main(int argc, char **argv)
{
	static char name[] = "hil monitor";
	argv[0] = name;
	return cmd_monitor(argc, argv);
}
