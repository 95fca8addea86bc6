# want: 9:11 names faults[0] already
scenario:
  config: ../../../configs/manta.yaml
faults:
  - name: a
    kind: sensor.stuck
    port: depth
    at_s: 1
  - name: a
    kind: sensor.stuck
    port: depth
    at_s: 2
