# SPDX-License-Identifier: GPL-3.0-or-later
# The vcan sandbox itself (user-mode-linux, or a network namespace where the kernel has vcan).
test('sandbox', find_program('test_sandbox.sh'),
  args: [meson.project_source_root() / 'tools' / 'vcan-sandbox'],
  suite: 'sandbox',
  timeout: 300,
  is_parallel: false)
