# want: 5:13 'dpeth' is not a port
scenario:
  config: ../../../configs/manta.yaml
expect:
  - always: dpeth < 2
