# want: 4:9 scenario.mode
scenario:
  config: ../../../configs/manta.yaml
  mode: fast
