# on_event triggers: the L1 command frames dropped for 0.5 s from 1 s make
# the bridge find MotorCmd_L1 stale (its 50 ms window); that stale event
# starts a depth bias; a wrong length on MotorCmd_R1 from 2 s makes the
# bridge reject it (its first reject of the kind is an event), and that starts
# a gyro bias (tests/faults/test_scenarios.sh checks the ticks).
scenario:
  name: events
  config: ../../configs/manta.yaml
  duration_s: 3
  seed: 4
faults:
  - name: cut
    kind: bus.drop
    message: MotorCmd_L1
    at_s: 1
    duration_s: 0.5
  - name: on_stale
    kind: sensor.bias
    port: depth
    on_event: {kind: stale, what: MotorCmd_L1}
    duration_s: 0.2
    params: {offset: 0.1}
  - name: short_r1
    kind: bus.corrupt
    message: MotorCmd_R1
    at_s: 2
    duration_s: 0.1
    params: {bits: 0, dlc: 2}
  - name: on_reject
    kind: sensor.bias
    port: imu_w.z
    on_event: {kind: reject, what: wrong_dlc}
    params: {offset: 0.01}
expect:
  - within_s: 0.002
    after: on_stale
    that: depth == true.depth + 0.1
