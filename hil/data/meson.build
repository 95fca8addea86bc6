# SPDX-License-Identifier: GPL-3.0-or-later
# hil/data/: measured data in (candump logs through a DBC, channel CSVs),
# irregularities reported, resampling onto a uniform grid, and the open-loop
# replay of measured commands through a config's plant (residuals).
hil_data_lib = static_library('hil_data', files('hil_data.c', 'hil_replay.c'),
  dependencies: [hil_dep, can_dep, m_dep])
hil_data_dep = declare_dependency(link_with: hil_data_lib,
  include_directories: include_directories('.'), dependencies: [hil_dep, can_dep, m_dep])
