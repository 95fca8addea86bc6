# want: 6:12 plant manta has no parameter 'fin.area'
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: plant.param
    param: fin.area
    at_s: 1
