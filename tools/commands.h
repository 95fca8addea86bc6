/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * The table of `hil` subcommands, as X-macro rows HIL_CMD(name, function,
 * summary).  A name of two words ("reproduce manta") is matched against the
 * first two arguments.  Each plant's tools add their rows in their own file.
 */
HIL_CMD("dbc list", cmd_dbc_list, "list a DBC catalog: messages, signals, units, cycle times")
HIL_CMD("dbc encode", cmd_dbc_encode, "encode physical signal values into a frame ID#HEXDATA")
HIL_CMD("dbc decode", cmd_dbc_decode, "decode candump lines (file, stdin or a live interface)")
#include "manta/commands.h"
#include "fish/commands.h"
