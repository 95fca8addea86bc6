# The wheel commands reach the bridge 30 ms late (plus up to 10 ms of seeded
# jitter, order kept) from 1 s on: the wheel still spins up.
scenario:
  name: fish_command_delay
  config: ../fish.yaml
  duration_s: 5
  seed: 24
faults:
  - name: slow_bus
    kind: bus.delay
    message: MotorCmd_Wheel
    direction: rx
    at_s: 1
    params: {delay_s: 0.03, jitter_s: 0.01}
expect:
  - never: CtrlHeartbeat.Ctrl_State == SAFE
  - eventually: abs(enc_vel.Wheel) > 5
