# The supply sags: every front motor gets at most 2 V for 2 s, repeated twice
# (at 1 s and 3.5 s); the board's crank loops saturate, the motors survive.
scenario:
  name: manta_supply_sag
  config: ../manta.yaml
  duration_s: 6
  seed: 16
faults:
  - name: sag_l1
    kind: actuator.voltage_limit
    motor: L1
    at_s: 1
    duration_s: 2
    repeat: 2
    every_s: 2.5
    params: {max_v: 2}
  - name: sag_r1
    kind: actuator.voltage_limit
    motor: R1
    at_s: 1
    duration_s: 2
    repeat: 2
    every_s: 2.5
    params: {max_v: 2}
expect:
  - always: abs(motor_v.L1) <= 2
    during: sag_l1
  - always: abs(motor_v.R1) <= 2
    during: sag_r1
  - never: abs(motor_i.L1) > 6
