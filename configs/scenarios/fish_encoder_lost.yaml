# The fish's wheel encoder frames lost from the 500th one on, for 1 s: the
# board must go to SAFE within 200 ms, and unpower the wheel.
scenario:
  name: fish_encoder_lost
  config: ../fish.yaml
  duration_s: 5
  seed: 21
faults:
  - name: enc_lost
    kind: bus.drop
    message: Encoder_Wheel
    after_frames: {message: Encoder_Wheel, count: 500}
    duration_s: 1
expect:
  - within_s: 0.2
    after: enc_lost
    that: CtrlHeartbeat.Ctrl_State == SAFE
  - within_s: 0.25
    after: enc_lost
    that: motor_v.Wheel == 0
