# want: 6:12 no motor 'L9'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: actuator.short
    motor: L9
    at_s: 1
