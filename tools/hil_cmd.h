/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * hil_cmd.h - the contract between the `hil` front door and its subcommands.
 *
 * A subcommand is   int fn(int argc, char **argv);
 * argv[0] is the full command name as typed ("hil dbc list"), argv[1..] its
 * arguments.  It returns the process exit status: 0 success, 1 runtime
 * failure, 2 bad input (the message names the file, line and field).
 * Every subcommand answers --help with a text that teaches its use.
 */
#ifndef HIL_CMD_H
#define HIL_CMD_H

typedef int (*hil_cmd_fn)(int argc, char **argv);

#define HIL_EXIT_OK 0
#define HIL_EXIT_RUNTIME 1
#define HIL_EXIT_BADINPUT 2

/* An option's number: the whole of s, finite, within [lo, hi].  0 or -1. */
int hil_cmd_num(const char *s, double lo, double hi, double *v);

#define HIL_CMD(name, fn, summary) int fn(int argc, char **argv);
#include "commands.h"
#undef HIL_CMD

#endif
