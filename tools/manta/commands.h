/* SPDX-License-Identifier: GPL-3.0-or-later */
/* hil subcommands of the manta plant, as X-macro rows: HIL_CMD(name, function, summary). */
HIL_CMD("reproduce manta", cmd_reproduce_manta, "run the manta paper's experiments: table, plots, --json")
