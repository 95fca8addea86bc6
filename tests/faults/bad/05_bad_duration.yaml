# want: 4:15 scenario.duration_s
scenario:
  config: ../../../configs/manta.yaml
  duration_s: -3
