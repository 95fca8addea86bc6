/* SPDX-License-Identifier: GPL-3.0-or-later */
/* hil subcommands of the manta plant, as X-macro rows: HIL_CMD(name, function, summary). */
