# Holding 0.75 m on the buoyancy servos, the depth sensor starts to drift
# at 2 s (2 cm a second: a fouled pressure port).  Every frame is fresh and
# every value plausible: the reference board cannot tell, holds the drifting
# reading, and the robot rises away from its depth as the reading drifts.  This scenario FAILS by
# design: it shows what a failing verdict looks like (exit status 1, the
# expectations that failed named with their times), and what a board with a
# second depth cue (the IMU's vertical, a model) would have to catch.
scenario:
  name: manta_depth_drift
  config: ../manta.yaml
  schedule: ../../controllers/schedules/manta_depth.sched
  duration_s: 8
  seed: 13
faults:
  - name: fouled
    kind: sensor.drift
    port: depth
    at_s: 2
    params: {rate: 0.02}
expect:
  - within_s: 3
    after: fouled
    that: CtrlHeartbeat.Ctrl_State == SAFE
  - always: abs(depth - true.depth) < 0.05     # the reading is the truth
