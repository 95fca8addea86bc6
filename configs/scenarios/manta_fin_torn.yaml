# Half of the left pectoral film tears away at 1 s and a 0.15 m/s current
# from the east with gusts sets in at 2 s: the robot, swimming north, yaws
# and is set to the west.  Nothing the board reads is implausible, so it
# keeps running: what the plant did is checked.
scenario:
  name: manta_fin_torn
  config: ../manta.yaml
  duration_s: 8
  seed: 35
faults:
  - name: torn
    kind: plant.fin_damage
    side: L
    at_s: 1
    params: {area_lost: 0.5}
  - name: flow
    kind: plant.current
    at_s: 2
    params: {n_mps: 0, e_mps: -0.15, gust_mps: 0.05, gust_tau_s: 1}
expect:
  - never: CtrlHeartbeat.Ctrl_State == SAFE
  - eventually: abs(true.att.yaw) > 0.3
  - eventually: true.pos.e < -0.3
