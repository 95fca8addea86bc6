# want: 5:5 missing: the hinge plant.hinge_stuck acts on
scenario:
  config: ../../../configs/fish.yaml
faults:
  - kind: plant.hinge_stuck
    at_s: 1
