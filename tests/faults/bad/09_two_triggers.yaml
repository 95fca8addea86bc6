# want: 8:14 one trigger a fault
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: Encoder_L1
    at_s: 1
    at_tick: 5
