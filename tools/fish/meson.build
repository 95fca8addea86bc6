# SPDX-License-Identifier: GPL-3.0-or-later
# tools/fish: appends the fish subcommands to hil_cmd_src.
