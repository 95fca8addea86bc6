# SPDX-License-Identifier: GPL-3.0-or-later
project('hil-bridge', 'c',
  version: '0.1.0',
  license: 'GPL-3.0-or-later',
  meson_version: '>= 1.0',
  default_options: [
    'c_std=c17',
    'warning_level=3',
    'werror=true',
    'buildtype=debugoptimized',
    'b_ndebug=if-release',
  ])

cc = meson.get_compiler('c')
add_project_arguments('-D_GNU_SOURCE', '-Wshadow', '-Wstrict-prototypes',
  '-Wmissing-prototypes', '-Wvla', language: 'c')
m_dep = cc.find_library('m')
thread_dep = dependency('threads')
gsl_dep = dependency('gsl')

subdir('can')
subdir('plant')
subdir('controllers')
subdir('hil')
subdir('tools')
subdir('tests')
