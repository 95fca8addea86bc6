# Robot D: the rear tail hinge's stop breaks at 1 s (the segment swings to
# 80 deg, against the body) and the wheel's bearing wears from 2.5 s (viscous
# and dry friction).  The board's wheel loop carries on; the hinge goes past
# its stop.
scenario:
  name: fish_hinge_broken
  config: ../fish.yaml
  duration_s: 5
  seed: 39
faults:
  - name: broken
    kind: plant.hinge_broken
    hinge: tail2
    at_s: 1
  - name: worn
    kind: plant.bearing_friction
    at_s: 2.5
    params: {viscous_nms: 0.0005, coulomb_nm: 0.003}
expect:
  - never: abs(true.hinge.tail2) > 1.3961
  - eventually: abs(true.hinge.tail2) > 1.2
  - never: CtrlHeartbeat.Ctrl_State == SAFE
