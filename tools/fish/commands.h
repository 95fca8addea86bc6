/* SPDX-License-Identifier: GPL-3.0-or-later */
/* hil subcommands of the fish plant, as X-macro rows: HIL_CMD(name, function, summary). */
HIL_CMD("reproduce fish", cmd_reproduce_fish, "run the fish paper's experiments on robots A-D: table, SVG plots, --json checks")
HIL_CMD("panel", cmd_panel, "2-D unsteady panel method on a prescribed foil motion: CL, CM, circulation vs time")
