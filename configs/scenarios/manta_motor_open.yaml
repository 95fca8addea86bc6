# The left front motor's driver opens for 1 s: no current flows, the crank
# coasts.  The board is not told; what the plant got is checked.
scenario:
  name: manta_motor_open
  config: ../manta.yaml
  duration_s: 5
  seed: 15
faults:
  - name: open
    kind: actuator.open_circuit
    motor: L1
    at_s: 2
    duration_s: 1
expect:
  - always: motor_mode.L1 == 0
    during: open
  - always: abs(motor_i.L1) < 6
  - eventually: t > 4.5 and abs(enc_vel.L1) > 1
