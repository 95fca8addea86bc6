# want: 7:12 plant manta has no tail hinge 'tail1' for plant.hinge_broken
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: plant.hinge_broken
    at_s: 1
    hinge: tail1
