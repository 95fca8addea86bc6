# want: 8:27 faults[0].params.probability
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: Encoder_L1
    at_s: 1
    params: {probability: 2}
