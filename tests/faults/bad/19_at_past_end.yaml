# want: 8:11 faults[0].at_s
scenario:
  config: ../../../configs/manta.yaml
  duration_s: 3
faults:
  - kind: sensor.stuck
    port: depth
    at_s: 5
