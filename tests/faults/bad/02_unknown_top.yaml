# want: 4:1 unknown key 'fault'
scenario:
  config: ../../../configs/manta.yaml
fault: []
