# The right rear motor's gearbox seizes at 2 s: its crank stops, no
# back-EMF, the driver's current limit.  The board must see the over-current
# (100 ms over 1.5 A; the heartbeat says so on its next 100 ms cycle)
# and go to SAFE, latched: its motors off, the buoyancy
# servos to the ascending end.
scenario:
  name: manta_rotor_locked
  config: ../manta.yaml
  duration_s: 4
  seed: 31
faults:
  - name: seized
    kind: actuator.locked_rotor
    motor: R2
    at_s: 2
expect:
  - always: true.enc_vel.R2 == 0
    during: seized
  - within_s: 0.3
    after: seized
    that: CtrlHeartbeat.Ctrl_State == SAFE and CtrlHeartbeat.Ctrl_Faults >= 32
  - never: CtrlHeartbeat.Ctrl_State == SAFE and t < 2
  - eventually: t > 3 and motor_mode.L1 == 0 and servo.B1 < 0.01
