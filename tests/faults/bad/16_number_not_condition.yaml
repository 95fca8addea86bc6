# want: 5:22 a number, not a condition
scenario:
  config: ../../../configs/manta.yaml
expect:
  - always: depth + 2
