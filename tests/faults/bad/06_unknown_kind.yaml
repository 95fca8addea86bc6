# want: 5:11 no fault kind 'bus.explode'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.explode
    message: Encoder_L1
    at_s: 1
