# SPDX-License-Identifier: GPL-3.0-or-later
# Every command README.md shows still runs (or, where it needs root, vcan, a
# terminal or minutes, names a subcommand and flags that exist): suite 'docs',
# and 'heavy' (the sanitized build leaves it out: its commands repeat runs the
# other tests make under the sanitizers).
test('readme', find_program('test_readme.sh'),
  args: [hil_exe, meson.project_source_root()],
  depends: [manta_ctrl_exe, fish_ctrl_exe],
  suite: ['docs', 'heavy'], timeout: 120)
