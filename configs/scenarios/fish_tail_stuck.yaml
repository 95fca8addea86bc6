# Robot D's passive tail hinges jam (passive_tail.free to 0: a rigid foil)
# from 1.5 s for 2 s, then come free again; the wheel loop carries on and
# the hinge angles stand still while they are jammed.
scenario:
  name: fish_tail_stuck
  config: ../fish.yaml
  duration_s: 5
  seed: 26
faults:
  - name: jam
    kind: plant.param
    param: passive_tail.free
    at_s: 1.5
    duration_s: 2
    params: {value: 0}
expect:
  - always: true.gyro.tail1 == true.gyro.body
    during: jam
  - eventually: abs(true.gyro.tail1 - true.gyro.body) > 0.1 and t > 3.6
  - never: CtrlHeartbeat.Ctrl_State == SAFE
  - eventually: t > 4.5
