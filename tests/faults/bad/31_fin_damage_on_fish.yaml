# want: 7:11 plant fish has no fin side 'L' for plant.fin_damage
scenario:
  config: ../../../configs/fish.yaml
faults:
  - kind: plant.fin_damage
    at_s: 1
    side: L
