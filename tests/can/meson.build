# SPDX-License-Identifier: GPL-3.0-or-later
bad_dbc = files(run_command('sh', '-c', 'ls bad/*.dbc', check: true).stdout().strip().split('\n'))
test('dbc_malformed', executable('test_dbc_bad', 'test_dbc_bad.c', dependencies: can_dep),
  args: bad_dbc, suite: 'can')
test('codec_golden_identity', executable('test_codec', 'test_codec.c', dependencies: can_dep),
  args: [files('golden.dbc'), meson.project_source_root() / 'configs' / 'manta.dbc',
         meson.project_source_root() / 'configs' / 'fish.dbc'], suite: 'can')
test('candump_log', executable('test_log', 'test_log.c', dependencies: can_dep), suite: 'can')
test('tx_policy', executable('test_txpolicy', 'test_txpolicy.c', dependencies: can_dep), suite: 'can')
executable('bench_dbc', 'bench_dbc.c', dependencies: can_dep)
