# tests/faults/effects.yaml without its faults: the run the faulted one is
# compared with.
scenario:
  name: effects_none
  config: ../../configs/manta.yaml
  duration_s: 2
  seed: 8
faults: []
