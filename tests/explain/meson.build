# SPDX-License-Identifier: GPL-3.0-or-later
# The discrepancy engine's hidden-effect tests: a harness hides one term of
# each robot's extension table (or none, or a decoy outside it) in data it
# generates with `hil simulate`, and `hil explain`, in its own process, must
# name it (every 10th case is analysed again with the library shuffled: 14
# such checks, each another whole analysis).  Under the sanitizers the plant
# runs ~10x slower, so the suite runs in the plain build only.
hidden_effect = executable('hidden_effect', 'hidden_effect.c',
  dependencies: [hil_explain_dep, hil_data_dep, hil_dep])
if get_option('b_sanitize') == 'none'
  test('hidden_effect', hidden_effect,
    args: ['--hil', hil_exe, '--configs', meson.project_source_root() / 'configs',
           '--work', meson.current_build_dir() / 'hidden', '--seeds', '10', '--jobs', '2', '--duration', '4',
           '--shuffle-every', '10'],
    suite: 'explain', timeout: 900, is_parallel: false)
  # the tailed robots B, C and D in turn (two of each per class), whose
  # replay restarts from the record's exact readings every 10 ms (multiple
  # shooting: hil/explain/README.md, "Robots with tails")
  test('hidden_effect_tails', hidden_effect,
    args: ['--hil', hil_exe, '--configs', meson.project_source_root() / 'configs',
           '--work', meson.current_build_dir() / 'hidden_tails', '--seeds', '6', '--jobs', '2',
           '--duration', '4', '--class', 'fish', '--fish-variant', 'B,C,D', '--shuffle-every', '10'],
    suite: 'explain', timeout: 600, is_parallel: false)
  # the classes of --classes new, a table of their own with seeds of their
  # own (the two tests above draw exactly what they drew before): two terms
  # at once, a term's other parameters, values near the ends of its range,
  # sensor faults no term models, which must come out unexplained, and
  # records that start mid-run (none must be none, an effect found).  Two
  # seeds a class: ten would add 20 minutes of both cores to the suite
  # (hil/explain/README.md, "More classes").  The fish's two pairs (two
  # effects on its one gyro) are found by the search again with pairs.
  test('hidden_effect_more', hidden_effect,
    args: ['--hil', hil_exe, '--configs', meson.project_source_root() / 'configs',
           '--work', meson.current_build_dir() / 'hidden_more', '--seeds', '2', '--jobs', '2', '--duration', '4',
           '--classes', 'new', '--shuffle-every', '10'],
    suite: 'explain', timeout: 1200, is_parallel: false)
endif
# in four parts that run side by side (under ASan the first three took 260 s).
# Parts 2, 3 and 4 are the engine's answers on more records (the same code
# paths as part 1, simulated again and again): suite 'heavy', which the
# sanitized build leaves out (tools/run-tests).
foreach part : ['1', '2', '3', '4']
  test('explain_cli_' + part, find_program('test_explain_cli.sh'),
    args: [hil_exe, meson.project_source_root(), part],
    suite: part == '1' ? ['explain'] : ['explain', 'heavy'], timeout: 300, priority: 10)
endforeach
# every extension term changes its robot's record, or hil simulate refuses it
# (suite 'heavy' too: under ASan it would only repeat simulations)
test('terms_act', find_program('test_terms_act.sh'), args: [hil_exe, meson.project_source_root()],
  suite: ['explain', 'heavy'], timeout: 300)
