# want: 6:14 no message 'Encoder_L9'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: Encoder_L9
    at_s: 1
