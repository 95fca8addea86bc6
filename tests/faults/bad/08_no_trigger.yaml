# want: 5:5 missing: a trigger
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: Encoder_L1
