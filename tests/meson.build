# SPDX-License-Identifier: GPL-3.0-or-later
subdir('can')
subdir('plant_manta')
subdir('plant_fish')
