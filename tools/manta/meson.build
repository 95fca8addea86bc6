# SPDX-License-Identifier: GPL-3.0-or-later
# tools/manta: appends the manta subcommands to hil_cmd_src.
