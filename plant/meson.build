# SPDX-License-Identifier: GPL-3.0-or-later
# plant/: the physics.  libm only (GSL only in the fitting part).
plant_src = files('rng.c')
plant_inc = include_directories('.')
subdir('manta')
subdir('fish')
plant_lib = static_library('plant', plant_src,
  override_options: ['optimization=3'],  # the plant steps in the 1 kHz loop: bench_manta
  include_directories: plant_inc,
  # GSL's headers for the fitting part (fish/fish_fit.c): a target that uses
  # fish/fish_fit.h links GSL itself (gsl_dep); the plant's others need only libm
  dependencies: [m_dep, gsl_dep.partial_dependency(compile_args: true, includes: true)])
plant_dep = declare_dependency(link_with: plant_lib, include_directories: plant_inc,
  dependencies: m_dep)
