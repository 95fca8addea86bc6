# want: 5:5 plant.current does not act on plant fish
scenario:
  config: ../../../configs/fish.yaml
faults:
  - kind: plant.current
    at_s: 1
    params: {n_mps: 0.2}
