# SPDX-License-Identifier: GPL-3.0-or-later
# Scripted fault injection (hil test): the example scenarios, the
# expectation kinds, bad scenario files, and a seeded random campaign, all on
# a socket pair with the reference boards (the host, ASan included).
test('frame_bits', executable('test_bits', 'test_bits.c', dependencies: hil_faults_dep),
  suite: 'faults')
test('plant_faults', executable('test_plant_faults', 'test_plant_faults.c', dependencies: plant_dep),
  suite: 'faults')
test('hil_test_scenarios', find_program('test_scenarios.sh'),
  args: [hil_exe, meson.project_source_root()],
  depends: [manta_ctrl_exe, fish_ctrl_exe],
  suite: 'faults', timeout: 300)
test('hil_campaign', find_program('test_campaign.sh'),
  args: [hil_exe, meson.project_source_root()],
  depends: [manta_ctrl_exe, fish_ctrl_exe],
  suite: 'faults', timeout: 300)
# (suite 'heavy' too: under ASan it would repeat hil_campaign's runs and
# its collect; the sanitized build leaves it out, tools/run-tests)
test('hil_campaign_slurm', find_program('test_slurm.sh'),
  args: [hil_exe, meson.project_source_root()],
  depends: [manta_ctrl_exe, fish_ctrl_exe],
  suite: ['faults', 'heavy'], timeout: 400)
test('fault_campaign', find_program('random_campaign.py'),
  args: [hil_exe, meson.project_source_root(), '100', '2026'],
  depends: [manta_ctrl_exe, fish_ctrl_exe],
  suite: 'faults', timeout: 600)
if in_sandbox_ok
  test('hil_test_vcan', vcan_sandbox,
    args: ['--timeout', '240', '--', files('test_vcan.sh'), hil_exe, meson.project_source_root()],
    depends: [manta_ctrl_exe, fish_ctrl_exe],
    suite: 'vcan', timeout: 300, is_parallel: false)
endif
