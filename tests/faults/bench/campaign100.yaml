# The campaign throughput benchmark (tests/faults/bench/campaign): 100
# lockstep runs of f0.yaml's 10 s manta scenario, one a seed.
campaign:
  name: bench100
  scenario: f0.yaml
  detect: ""
matrix:
  seed: {from: 1, count: 100}
