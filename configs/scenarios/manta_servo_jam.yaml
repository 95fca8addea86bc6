# The tail servo jams when the robot first passes 0.05 m of depth: its
# command held where the servo was; the robot stays in its depth band.
scenario:
  name: manta_servo_jam
  config: ../manta.yaml
  duration_s: 6
  seed: 17
faults:
  - name: jam
    kind: actuator.servo_jam
    servo: T
    when: true.depth > 0.05
expect:
  - eventually: t > 5
  - always: true.depth < 2
