# Which feedback faults does the manta board see, and how fast?  Five ways
# a feedback message goes wrong (lost on the bus, not sent, frozen with its
# alive counter, bit flips, 150 ms late), on four of its messages, two
# seeds: 40 lockstep runs of manta_encoder_lost.yaml's swim, each judged on
# whether the board is in SAFE within 300 ms (the base's own expectations
# hold too, or the run fails).
#   hil campaign run configs/campaigns/manta_feedback.yaml --jobs 2
campaign:
  name: manta_feedback
  scenario: base.yaml
  fault: enc_lost
  detect: CtrlHeartbeat.Ctrl_State == SAFE
  detect_within_s: 0.3
matrix:
  kind: [bus.drop, sensor.dropout, bus.freeze, bus.corrupt, {kind: bus.delay, params.delay_s: 0.15}]
  message: [Encoder_L1, Encoder_R2, Imu_Gyro, Depth]
  seed: {from: 1, count: 2}
