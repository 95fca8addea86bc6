# SPDX-License-Identifier: GPL-3.0-or-later
# plant/: the physics.  libm only (GSL only in the fitting part).
plant_src = files('rng.c')
plant_inc = include_directories('.')
subdir('manta')
subdir('fish')
plant_lib = static_library('plant', plant_src,
  include_directories: plant_inc,
  dependencies: m_dep)
plant_dep = declare_dependency(link_with: plant_lib, include_directories: plant_inc,
  dependencies: m_dep)
