# SPDX-License-Identifier: GPL-3.0-or-later
# hil/explain/: the discrepancy engine (residuals, diagnosis, candidate
# scores over the plants' extension tables, GSL fits, blocked
# cross-validation) and its report writers.  It lives beside the replay it
# builds on: it needs the config's bindings to map measured channels onto
# plant ports.  The engine's stages share explain_internal.h.
hil_explain_lib = static_library('hil_explain',
  files('explain_sim.c', 'explain_observe.c', 'explain_score.c', 'explain_fit.c', 'explain_run.c',
        'explain_visibility.c', 'explain_report.c'),
  dependencies: [hil_data_dep, gsl_dep, thread_dep, m_dep])
hil_explain_dep = declare_dependency(link_with: hil_explain_lib,
  include_directories: include_directories('.'),
  dependencies: [hil_data_dep, gsl_dep, thread_dep, m_dep])
