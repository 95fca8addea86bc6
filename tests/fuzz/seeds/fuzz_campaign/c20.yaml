# 20 short lockstep runs: two ways to lose an encoder, two motors, five
# trigger times (tests/faults/test_campaign.sh runs it four ways).
campaign:
  scenario: base.yaml
  detect_within_s: 0.2
matrix:
  kind: [bus.drop, bus.freeze]
  message: [Encoder_L1, Encoder_R2]
  at_s: {from: 0.6, to: 1.4, step: 0.2}
