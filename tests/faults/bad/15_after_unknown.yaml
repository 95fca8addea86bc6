# want: 7:12 no fault named 'enc'
scenario:
  config: ../../../configs/manta.yaml
faults: []
expect:
  - within_s: 0.2
    after: enc
    that: depth > 1
