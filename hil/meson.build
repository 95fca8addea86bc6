# SPDX-License-Identifier: GPL-3.0-or-later
# hil/: the bridge (config and binding, the loop, recording and replay).
yaml_dep = dependency('yaml-0.1')
hil_lib = static_library('hil',
  files('yaml_tree.c', 'config.c', 'plants.c', 'record.c', 'loop.c'),
  c_args: ['-DHIL_VERSION_STR="' + meson.project_version() + '"'],
  dependencies: [can_dep, plant_dep, yaml_dep, thread_dep, m_dep])
hil_dep = declare_dependency(link_with: hil_lib, include_directories: include_directories('.'),
  dependencies: [can_dep, plant_dep, yaml_dep, thread_dep])
subdir('dds')
subdir('data')
subdir('explain')
subdir('faults')
