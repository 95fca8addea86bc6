# Robot D turning on its wheel in a gusty current of 0.05 m/s to the east
# from 1 s: it is set east while it turns.  Nothing the board reads says so:
# it keeps running, and what the plant did is checked: set 0.11 m east in
# the 7 s (the same run without the current ends 0.03 m east).
scenario:
  name: fish_cross_current
  config: ../fish.yaml
  schedule: ../../controllers/schedules/fish_turn.sched
  duration_s: 8
  seed: 45
faults:
  - name: stream
    kind: plant.current
    at_s: 1
    params: {n_mps: 0, e_mps: 0.05, gust_mps: 0.01, gust_tau_s: 2}
expect:
  - eventually: true.pos.y > 0.1      # without the current it ends at 0.03 m
  - never: CtrlHeartbeat.Ctrl_State == SAFE
