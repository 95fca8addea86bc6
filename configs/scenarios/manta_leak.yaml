# The manta's hull takes on water from 1 s: its net buoyancy falls by 1 % of
# its weight a second (buoyancy.excess from 0 down to its range's end,
# -0.05, at 6 s), and the drag of its body doubles for 2 s from 2 s (a net
# caught on it).  The board's depth hold has to fight both.
scenario:
  name: manta_leak
  config: ../manta.yaml
  duration_s: 8
  seed: 19
faults:
  - name: leak
    kind: plant.leak
    at_s: 1
    params: {rate: 0.01}
  - name: net
    kind: plant.param
    param: body_drag.scale
    at_s: 2
    duration_s: 2
    params: {value: 2}
expect:
  - always: true.depth < 1.5
  - never: abs(motor_i.L1) > 6
