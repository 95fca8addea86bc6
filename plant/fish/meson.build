# SPDX-License-Identifier: GPL-3.0-or-later
# plant/fish: appends its sources to plant_src.
plant_src += files('fish.c', 'fish_exp.c', 'panel.c', 'fish_fit.c')
