# want: 11:13 during goes with always or never
scenario:
  config: ../../../configs/manta.yaml
faults:
  - name: s
    kind: sensor.stuck
    port: depth
    at_s: 1
expect:
  - eventually: depth > 1
    during: s
