# want: 6:11 no output port 'dpeth'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: sensor.bias
    port: dpeth
    at_s: 1
