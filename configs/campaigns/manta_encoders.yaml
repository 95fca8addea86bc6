# Qualify the manta board against a lost encoder: three ways an encoder's
# frames stop saying anything (lost on the bus, not sent, frozen with its
# alive counter), on a front and a rear motor, early and late in the swim,
# two seeds: 24 lockstep runs of configs/scenarios/manta_encoder_lost.yaml.
# The board must be in SAFE within 200 ms of each (the base's own
# expectations hold too).
#   hil campaign plan configs/campaigns/manta_encoders.yaml
#   hil campaign run configs/campaigns/manta_encoders.yaml --jobs 2
campaign:
  name: manta_encoders
  scenario: ../scenarios/manta_encoder_lost.yaml
  fault: enc_lost
  detect: CtrlHeartbeat.Ctrl_State == SAFE
  detect_within_s: 0.2
  timeout_s: 120
matrix:
  kind: [bus.drop, sensor.dropout, bus.freeze]
  message: [Encoder_L1, Encoder_R2]
  at_s: [1.5, 3]
  seed: {from: 1, count: 2}
