# Robot D's wheel seizes on its bearing at 2 s: it turns with the body.  The
# board drives it and sees no rate: a stall, SAFE (latched) within 0.4 s.
scenario:
  name: fish_wheel_locked
  config: ../fish.yaml
  duration_s: 4
  seed: 37
faults:
  - name: seized
    kind: actuator.locked_rotor
    motor: Wheel
    at_s: 2
expect:
  - always: true.enc_vel.Wheel == 0
    during: seized
  - within_s: 0.4
    after: seized
    that: CtrlHeartbeat.Ctrl_State == SAFE and CtrlHeartbeat.Ctrl_Faults >= 32
  - never: CtrlHeartbeat.Ctrl_State == SAFE and t < 2
