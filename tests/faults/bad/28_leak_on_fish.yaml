# want: 5:5 plant fish has no parameter 'buoyancy.excess'
scenario:
  config: ../../../configs/fish.yaml
faults:
  - kind: plant.leak
    at_s: 1
