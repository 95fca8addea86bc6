# want: 5:21 unexpected
scenario:
  config: ../../../configs/manta.yaml
expect:
  - always: depth < < 2
