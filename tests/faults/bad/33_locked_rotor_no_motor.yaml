# want: 7:12 plant manta has no motor 'X9'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: actuator.locked_rotor
    at_s: 1
    motor: X9
