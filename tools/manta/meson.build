# SPDX-License-Identifier: GPL-3.0-or-later
# tools/manta: appends the manta subcommands to hil_cmd_src.
hil_cmd_src += files('cmd_reproduce_manta.c', 'manta_repro.c')
hil_cmd_deps += [plant_dep]
