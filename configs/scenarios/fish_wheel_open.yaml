# The wheel motor's driver opens at a seeded random time between 1 and 3 s
# for 0.5 s: no current, the wheel coasts; the board's PI keeps trying.
scenario:
  name: fish_wheel_open
  config: ../fish.yaml
  duration_s: 5
  seed: 22
faults:
  - name: open
    kind: actuator.open_circuit
    motor: Wheel
    random_at_s: [1, 3]
    duration_s: 0.5
expect:
  - always: abs(motor_i.Wheel) < 1e-9
    during: open
  - eventually: t > 4.5
