# want: 9:13 repeat of a timed trigger needs every_s
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: sensor.stuck
    port: depth
    at_s: 1
    duration_s: 1
    repeat: 3
