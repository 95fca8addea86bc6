# SPDX-License-Identifier: GPL-3.0-or-later
bad_cfg = files(run_command('sh', '-c', 'ls bad/*.yaml', check: true).stdout().strip().split('\n'))
test('config_malformed', executable('test_config_bad', 'test_config_bad.c', dependencies: hil_dep),
  args: bad_cfg + files('../../configs/manta.yaml', '../../configs/fish.yaml'), suite: 'hil')
test('run_errors', executable('test_run_errors', 'test_run_errors.c', dependencies: hil_dep),
  args: files('../../configs/fish.yaml', 'fd.yaml'), suite: 'hil', timeout: 60)
if in_sandbox_ok
  test('bridge_vcan', vcan_sandbox,
    args: ['--timeout', '240', '--', files('test_bridge_vcan.sh'), hil_exe,
           meson.project_source_root()],
    workdir: meson.project_source_root(),
    suite: 'vcan', timeout: 300, is_parallel: false)
endif
if in_sandbox_ok
  test('closed_loop_vcan', vcan_sandbox,
    args: ['--timeout', '400', '--', files('test_closed_loop_vcan.sh'), hil_exe, manta_ctrl_exe,
           fish_ctrl_exe, meson.project_source_root()],
    workdir: meson.project_source_root(),
    suite: 'vcan', timeout: 450, is_parallel: false)
endif
if in_sandbox_ok
  test('fish_demo_vcan', vcan_sandbox,
    args: ['--timeout', '240', '--', files('test_fish_demo_vcan.sh'), meson.project_source_root(),
           meson.project_build_root()],
    workdir: meson.project_source_root(),
    suite: 'vcan', timeout: 300, is_parallel: false)
endif
# hil plot: the track seen from above on one scale, the depth profile, the
# heading unwrapped, from a state CSV whose path is known
test('plot', find_program('test_plot.sh'), args: [hil_exe], suite: 'hil', timeout: 60)
test('bad_files', find_program('test_bad_files.sh'), args: [hil_exe, meson.project_source_root()],
  suite: 'hil', timeout: 60)
test('motor_modes', executable('test_motor_modes', 'test_motor_modes.c', dependencies: hil_dep),
  args: files('../../configs/manta.yaml', '../../configs/fish.yaml'), suite: 'hil')
# hil bench loop's output (labels, alternating rounds, valid JSON), not its figures
test('bench_loop_output', find_program('test_bench_loop.sh'), args: [hil_exe, meson.project_source_root()],
  suite: 'hil', timeout: 120)
# lockstep with each side polling for the other before it sleeps
# (loop.lockstep_spin_us): the same run, line for line; bad values refused
test('lockstep_spin', find_program('test_lockstep_spin.sh'), args: [hil_exe, meson.project_source_root()],
  suite: 'hil', timeout: 120)
