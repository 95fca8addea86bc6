# SPDX-License-Identifier: GPL-3.0-or-later
# tools/: the command-line faces.  `hil` is the one executable users meet.
hil_cmd_src = files('hil.c', 'cmd_dbc.c', 'cmd_can.c', 'cmd_bench_can.c', 'cmd_run.c', 'svg.c', 'cmd_plot.c', 'cmd_bench_loop.c', 'cmd_simulate.c', 'closed_loop.c', 'cmd_explain.c', 'cmd_test.c', 'cmd_campaign.c')
hil_cmd_deps = [can_dep, thread_dep, hil_dep, ctrl_dep, hil_data_dep, hil_explain_dep, hil_faults_dep,
  dependency('libcjson')]
hil_cmd_src += files('cmd_monitor.c')
hil_cmd_deps += [hil_dds_dep]
subdir('manta')
subdir('fish')
hil_exe = executable('hil', hil_cmd_src,
  c_args: ['-DHIL_VERSION="' + meson.project_version() + '"'],
  include_directories: include_directories('.'),
  dependencies: hil_cmd_deps,
  install: true)
