# SPDX-License-Identifier: GPL-3.0-or-later
# tests/data/: the readers of measured data (hil/data) and `hil simulate`.
bad_data = files(run_command('sh', '-c', 'ls bad/*.csv bad/*.log', check: true).stdout().strip().split('\n'))
test('data', executable('test_data', 'test_data.c', dependencies: [hil_data_dep, hil_dep]),
  args: [hil_exe, meson.project_source_root()] + bad_data,
  suite: 'data', timeout: 120)
