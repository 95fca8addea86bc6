# SPDX-License-Identifier: GPL-3.0-or-later
# tests/controllers: the reference controllers.  Suite 'controllers' runs on the
# host (pure parts, bindings, the command line, the manta law closing the loop
# on the plant in-process); suite 'vcan' runs the real processes on vcan in the
# sandbox, with can-utils and `hil` as the plant side.
ctrl_dbc_manta = meson.project_source_root() / 'configs' / 'manta.dbc'
ctrl_dbc_fish = meson.project_source_root() / 'configs' / 'fish.dbc'
test('ctrl_sched', executable('test_ctrl_sched', 'test_sched.c', dependencies: ctrl_dep),
  suite: 'controllers')
test('ctrl_law', executable('test_ctrl_law', 'test_law.c', dependencies: ctrl_dep),
  suite: 'controllers')
test('ctrl_bind', executable('test_ctrl_bind', 'test_bind.c', dependencies: ctrl_dep),
  args: [ctrl_dbc_manta, ctrl_dbc_fish], suite: 'controllers')
test('ctrl_cli', find_program('sh'),
  args: [files('test_cli.sh'), manta_ctrl_exe, fish_ctrl_exe, meson.project_source_root()],
  suite: 'controllers')
test('ctrl_closed_loop', executable('test_ctrl_closed_loop', 'test_closed_loop.c',
    dependencies: [ctrl_dep, plant_dep]),
  suite: 'controllers', timeout: 120)
if in_sandbox_ok
  test('ctrl_vcan_lockstep', vcan_sandbox,
    args: ['--timeout', '240', '--', files('test_ctrl_vcan.sh'), manta_ctrl_exe, fish_ctrl_exe,
           hil_exe, meson.project_source_root()],
    workdir: meson.project_source_root(),
    suite: 'vcan', timeout: 300, is_parallel: false)
endif
