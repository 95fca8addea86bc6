# bus.reorder on the depth frames the bridge sends (50 Hz) for 0.5 s:
# tests/faults/test_scenarios.sh reads their alive counters in can.log,
# swapped in pairs while the fault is on and in order outside it.
scenario:
  name: reorder
  config: ../../configs/manta.yaml
  duration_s: 2
  seed: 3
faults:
  - {name: swap, kind: bus.reorder, message: Depth, at_s: 1, duration_s: 0.5}
expect:
  - eventually: t > 1.9
