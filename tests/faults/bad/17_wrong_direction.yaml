# want: 7:16 direction tx
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: sensor.dropout
    message: Depth
    direction: rx
    at_s: 1
