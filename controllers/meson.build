# SPDX-License-Identifier: GPL-3.0-or-later
# controllers/: reference controller nodes, each its own process on a CAN bus.
# They use can/ (and libc/libm) only.
ctrl_lib = static_library('ctrl',
  files('ctrl_sched.c', 'ctrl_law.c', 'ctrl_keys.c', 'ctrl_board.c', 'ctrl_bind.c', 'ctrl_node.c'),
  dependencies: [can_dep, m_dep])
ctrl_dep = declare_dependency(link_with: ctrl_lib,
  include_directories: include_directories('.'), dependencies: [can_dep, m_dep])
manta_ctrl_exe = executable('manta-ctrl', 'manta_ctrl.c', dependencies: ctrl_dep, install: true)
fish_ctrl_exe = executable('fish-ctrl', 'fish_ctrl.c', dependencies: ctrl_dep, install: true)
