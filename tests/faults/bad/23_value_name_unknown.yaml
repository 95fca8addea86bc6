# want: 5:45 'SAFEST' is not a port
scenario:
  config: ../../../configs/manta.yaml
expect:
  - eventually: CtrlHeartbeat.Ctrl_State == SAFEST
