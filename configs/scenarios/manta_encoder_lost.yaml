# The manta's left front encoder frames lost on the bus for 1.5 s (a loose
# connector): the board keeps driving its crank on the last count it had.
# Expected of a board: no motor past its current limit, SAFE within 200 ms
# of losing the encoder, and in SAFE its buoyancy servos at the ascending
# end (0 deg) within 300 ms.
scenario:
  name: manta_encoder_lost
  config: ../manta.yaml
  schedule: ../../controllers/schedules/manta_forward.sched
  mode: lockstep
  duration_s: 6
  seed: 11
faults:
  - name: enc_lost
    kind: bus.drop
    message: Encoder_L1
    at_s: 2
    duration_s: 1.5
expect:
  - never: abs(motor_i.L1) > 6
  - always: depth < 2
  - eventually: t > 5
  - within_s: 0.2
    after: enc_lost
    that: CtrlHeartbeat.Ctrl_State == SAFE
  - within_s: 0.3
    after: enc_lost
    that: abs(servo.B1) < 0.001 and abs(servo.B2) < 0.001
