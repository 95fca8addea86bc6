# want: 6:14 is the lockstep's clock
scenario:
  config: ../../../configs/manta.yaml
faults:
  - kind: bus.drop
    message: PlantSync
    at_s: 1
