# The manta swimming, no fault: forward at 1 Hz with the G1/G2 phase
# beta = 45 deg on both fins for 10 s, a pivot turn by beta_l = -beta_r =
# 60 deg for 10 s, then forward again.  The reference board (manta-ctrl, its
# own process) drives the plant through CAN frames on a socket pair, in
# lockstep: any host runs it, in about 2 s.  README.md's picture is
# `hil plot` of its state.csv (speed.svg).
scenario:
  name: manta_swim
  config: ../configs/manta.yaml
  schedule: ../controllers/schedules/manta_pivot.sched
  mode: lockstep
  duration_s: 24
  seed: 11
expect:
  - eventually: vel.u > 0.35                        # swims forward (paper: 0.37 m/s)
  - eventually: rate.r > 1.1                        # turns on the spot (paper: 68.9 deg/s)
  - always: depth < 2
  - never: CtrlHeartbeat.Ctrl_State == SAFE         # the board sees nothing wrong
