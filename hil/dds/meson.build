# SPDX-License-Identifier: GPL-3.0-or-later
# hil/dds/: the bridge's DDS publisher (Eclipse Cyclone DDS), its IDL
# compiled by idlc at build time.
cyclonedds_dep = dependency('CycloneDDS', method: 'pkg-config', required: false)
if not cyclonedds_dep.found()
  cyclonedds_dep = dependency('CycloneDDS', method: 'cmake', modules: ['CycloneDDS::ddsc'])
endif
idlc = find_program('idlc')

hil_dds_idl_ros2 = custom_target('ros2_msgs_idl',
  input: 'ros2_msgs.idl',
  output: ['ros2_msgs.c', 'ros2_msgs.h'],
  command: [idlc, '-x', 'final', '-o', '@OUTDIR@', '@INPUT@'])
hil_dds_idl_hil = custom_target('hil_msgs_idl',
  input: 'hil_msgs.idl',
  output: ['hil_msgs.c', 'hil_msgs.h'],
  depend_files: files('ros2_msgs.idl'),
  command: [idlc, '-x', 'final', '-I', meson.current_source_dir(), '-o', '@OUTDIR@', '@INPUT@'])

# Only hil.h's types and a few table functions of the bridge are used.
hil_dds_hil_dep = hil_dep.partial_dependency(compile_args: true, includes: true)
hil_dds_lib = static_library('hil_dds',
  files('hil_dds.c', 'wire.c'), hil_dds_idl_ros2, hil_dds_idl_hil,
  dependencies: [hil_dds_hil_dep, cyclonedds_dep, thread_dep, m_dep])
hil_dds_dep = declare_dependency(link_with: [hil_dds_lib, hil_lib],
  sources: [hil_dds_idl_ros2[1], hil_dds_idl_hil[1]],
  include_directories: include_directories('.'),
  dependencies: [hil_dep, cyclonedds_dep, thread_dep, m_dep])
