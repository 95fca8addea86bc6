# SPDX-License-Identifier: GPL-3.0-or-later
# can/: SocketCAN transport, DBC catalog and codec, candump logs.  libc only.
can_lib = static_library('can',
  files('dbc_lex.c', 'dbc.c', 'codec.c', 'log.c', 'socket.c'),
  dependencies: m_dep)
can_dep = declare_dependency(link_with: can_lib,
  include_directories: include_directories('.'), dependencies: m_dep)
