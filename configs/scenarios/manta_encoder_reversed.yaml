# The left front encoder's counts run backwards from 2 s (A and B swapped by a
# bad connector): the frames keep coming, so a board that only watches for
# missing frames cannot tell; the current stays bounded.
scenario:
  name: manta_encoder_reversed
  config: ../manta.yaml
  duration_s: 5
  seed: 18
faults:
  - name: swapped
    kind: actuator.encoder_miscount
    motor: L1
    at_s: 2
    params: {reverse: 1, lost_frac: 0}
expect:
  - never: abs(motor_i.L1) > 8
  - always: true.depth < 2
