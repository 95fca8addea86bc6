# SPDX-License-Identifier: GPL-3.0-or-later
# tests/dds/: the DDS publisher against the monitor as an independent
# subscriber process, over loopback on the host (suite 'dds').
dds_monitor_exe = executable('dds_monitor',
  files('monitor_main.c', '../../tools/cmd_monitor.c'),
  include_directories: include_directories('../../tools'),
  dependencies: [hil_dds_dep])
dds_harness = static_library('dds_harness', files('harness.c'),
  dependencies: [hil_dds_dep, thread_dep, m_dep])
test_dds_exe = executable('test_dds', files('test_dds.c'),
  link_with: dds_harness, dependencies: [hil_dds_dep, thread_dep, m_dep])
bench_dds_exe = executable('bench_dds', files('bench_dds.c'),
  link_with: dds_harness, dependencies: [hil_dds_dep, thread_dep, m_dep])

dds_xml = meson.project_source_root() / 'configs' / 'cyclonedds-local.xml'
# the delivery test runs 30 s in the plain build; under the sanitizers, which
# are there for memory and undefined behaviour, 10 s (the same >= 99.9 %)
rate_s = get_option('b_sanitize') == 'none' ? '30' : '10'
foreach t : [['roundtrip', [], 30], ['late', [], 30], ['rate_' + rate_s + 's', ['rate', rate_s], 90],
             ['kill', [], 30], ['stall', [], 30]]
  test('dds_' + t[0], test_dds_exe,
    args: [dds_monitor_exe, dds_xml] + (t[1].length() > 0 ? t[1] : [t[0]]),
    suite: 'dds', timeout: t[2], is_parallel: false)
endforeach
# ROS 2 conventions: simulated time on rt/clock and in the stamps, REP 103
# frames, joint efforts in N m and absent values absent
test_ros_exe = executable('test_ros', files('test_ros.c'),
  link_with: dds_harness, dependencies: [hil_dds_dep, thread_dep, m_dep])
test('dds_ros', test_ros_exe, args: [dds_xml], suite: 'dds', timeout: 60, is_parallel: false)
