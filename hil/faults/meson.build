# SPDX-License-Identifier: GPL-3.0-or-later
# hil/faults/: scripted fault injection (the registry, scenarios, triggers,
# the seams' hooks, expectations and verdicts).
hil_faults_lib = static_library('hil_faults', files('faults.c'),
  include_directories: include_directories('..'),
  dependencies: [hil_dep, m_dep])
hil_faults_dep = declare_dependency(link_with: hil_faults_lib,
  include_directories: include_directories('.', '..'), dependencies: [hil_dep])
