# want: 8:13 is outside the range of body_drag.scale
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: plant.param
    param: body_drag.scale
    at_s: 1
    params: {value: 50}
