# SPDX-License-Identifier: GPL-3.0-or-later
# tools/fish: appends the fish subcommands to hil_cmd_src.
hil_cmd_src += files('cmd_reproduce_fish.c', 'cmd_panel.c', 'fish_svg.c')
hil_cmd_deps += [plant_dep, gsl_dep]
