# SPDX-License-Identifier: GPL-3.0-or-later
#
# Suites: can, plant (unit and validation, on the host), fuzz, sandbox and vcan
# (real SocketCAN inside tools/vcan-sandbox, with can-utils as the peer).
#
# AddressSanitizer cannot run inside user-mode-linux (the guest's address
# space ends below ASan's shadow range), so an ASan build leaves out the
# suites that run in the sandbox; `.ci/run` runs them in an UBSan build.
vcan_sandbox = find_program(meson.project_source_root() / 'tools' / 'vcan-sandbox')
in_sandbox_ok = not get_option('b_sanitize').contains('address')

subdir('can')
subdir('plant_manta')
subdir('plant_fish')
subdir('controllers')
subdir('hil')
subdir('data')
if in_sandbox_ok
  subdir('sandbox')
  test('vcan_interop', vcan_sandbox,
    args: ['--timeout', '240', '--', files('can/test_vcan_interop.sh'), hil_exe,
           meson.project_source_root()],
    workdir: meson.project_source_root(),
    suite: 'vcan', timeout: 300, is_parallel: false)
endif
subdir('dds')
subdir('explain')
subdir('faults')
subdir('docs')

# libFuzzer on every parser and on the bridge's receive path, bounded: each
# harness runs its regression inputs, then 12 s of exploring (built with
# clang on its own: tests/fuzz/run).  Once, in the unsanitized build (the
# harnesses carry ASan and UBSan themselves); `tests/fuzz/run --seconds
# 3600` runs them long.  Its time is bounded by the clock, not by the work,
# so it runs beside the other tests (beside one it explores fewer inputs in
# the same seconds; alone it held a core idle for 100 s of the suite).
if not get_option('b_sanitize').contains('address') and get_option('b_sanitize') == 'none'
  test('fuzz', find_program('fuzz/run'),
    args: ['--seconds', '12', '--out', meson.project_build_root() / 'fuzz'],
    suite: 'fuzz', timeout: 600, priority: 5)
endif
