# The fault layer's cost (tests/faults/bench/run): the manta forward for 10 s
# in lockstep, no faults; the same expectations.
scenario:
  name: bench_f0
  config: ../../../configs/manta.yaml
  duration_s: 10
  seed: 1
faults: []
expect:
  - never: abs(motor_i.L1) > 6
  - always: true.depth < 2
  - eventually: t > 9
  - never: CtrlHeartbeat.Ctrl_State == SAFE
