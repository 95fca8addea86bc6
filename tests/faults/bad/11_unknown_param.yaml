# want: 8:14 has no parameter 'rate'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: Encoder_L1
    at_s: 1
    params: {rate: 2}
