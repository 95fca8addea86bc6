# want: 6:14 bus.freeze repeats one message's last frame
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.freeze
    message: all
    direction: tx
    at_s: 1
