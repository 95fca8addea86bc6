# SPDX-License-Identifier: GPL-3.0-or-later
test('fish_panel', executable('test_fish_panel', 'test_panel.c', dependencies: plant_dep),
  suite: 'plant', timeout: 120)
test('fish_plant', executable('test_fish_plant', 'test_fish.c', dependencies: plant_dep),
  suite: 'plant', timeout: 60)
test('fish_targets', executable('test_fish_targets', 'test_targets.c', dependencies: plant_dep),
  suite: 'plant', timeout: 120)
# benchmark, not a test: `build/tests/plant_fish/bench_fish`
executable('bench_fish', 'bench_fish.c', dependencies: plant_dep)
test('fish_panel_hydro', executable('test_fish_panel_hydro', 'test_fish_panel_hydro.c',
  dependencies: plant_dep), suite: 'plant', timeout: 120)
# the long tests that may share the machine start first (priority), so the
# short ones fill in beside them before the tests that run alone
# (suite 'heavy': the fish's calibration fit again and again; the sanitized
# build leaves it out, as tools/run-tests says)
test('fish_reproduce_cli', find_program('test_reproduce_cli.sh'), args: [hil_exe],
  suite: ['plant', 'heavy'], timeout: 300, priority: 10)
# diagnostic, not a test: `build/tests/plant_fish/swim_phase B --stop-scale 2`
executable('swim_phase', 'swim_phase.c', dependencies: plant_dep)
# diagnostic, not a test: `build/tests/plant_fish/panel_turn A --speed`
executable('panel_turn', 'panel_turn.c', dependencies: plant_dep)
