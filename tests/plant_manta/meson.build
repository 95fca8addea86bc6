# SPDX-License-Identifier: GPL-3.0-or-later
# tests/plant_manta: the manta plant's tests (suite 'plant') and its benchmark.
foreach t : ['linkage', 'invariants', 'symmetry', 'convergence', 'ext', 'sensors', 'paper']
  test('manta_' + t,
    executable('test_manta_' + t, 'test_' + t + '.c', dependencies: plant_dep),
    suite: 'plant', timeout: 120)
endforeach
# Not a test: `bench_manta [sim-seconds]` prints us per step and the real-time factor,
# and the step after a sleep of 0, 100 and 1000 us (caches left cold).
executable('bench_manta', 'bench_manta.c', dependencies: plant_dep)
# Not a test: `design_g2` searches a design of the rear group G2 of its own (MODEL.md, "The design of the links").
executable('design_g2', 'design_g2.c', dependencies: [plant_dep, gsl_dep])
