# The fault layer's cost (tests/faults/bench/run): the manta forward for 10 s
# in lockstep, 20 faults active from the start, each leaving its values as they are (probability 0, offset 0, factor 1, ...) so that the run is the same and only the engine works; the same expectations.
scenario:
  name: bench_f20
  config: ../../../configs/manta.yaml
  duration_s: 10
  seed: 1
faults:
  - name: f0
    kind: bus.drop
    message: Encoder_L1
    at_s: 0
    params: {probability: 0}
  - name: f1
    kind: bus.drop
    message: all
    direction: rx
    at_s: 0
    params: {probability: 0}
  - name: f2
    kind: bus.corrupt
    message: Imu_Gyro
    at_s: 0
    params: {probability: 0}
  - name: f3
    kind: bus.duplicate
    message: Depth
    at_s: 0
    params: {probability: 0}
  - name: f4
    kind: bus.delay
    message: Encoder_R1
    at_s: 0
    params: {delay_s: 0}
  - name: f5
    kind: bus.freeze
    message: Temps
    at_s: 0
  - name: f6
    kind: sensor.bias
    port: depth
    at_s: 0
    params: {offset: 0}
  - name: f7
    kind: sensor.scale
    port: imu_w.x
    at_s: 0
    params: {factor: 1}
  - name: f8
    kind: sensor.noise
    port: imu_w.y
    at_s: 0
    params: {sd: 0}
  - name: f9
    kind: sensor.drift
    port: imu_w.z
    at_s: 0
    params: {rate: 0}
  - name: f10
    kind: sensor.drift
    port: att.roll
    at_s: 0
    params: {rate: 0}
  - name: f11
    kind: sensor.spike
    port: att.pitch
    at_s: 0
    params: {probability: 0}
  - name: f12
    kind: sensor.bias
    port: pressure
    at_s: 0
    params: {offset: 0}
  - name: f13
    kind: sensor.scale
    port: imu_f.x
    at_s: 0
    params: {factor: 1}
  - name: f14
    kind: actuator.voltage_limit
    motor: L1
    at_s: 0
    params: {max_v: 1000}
  - name: f15
    kind: actuator.voltage_limit
    motor: R2
    at_s: 0
    params: {max_v: 1000}
  - name: f16
    kind: actuator.backlash
    servo: P1
    at_s: 0
    params: {width_rad: 0}
  - name: f17
    kind: actuator.servo_slow
    servo: B1
    at_s: 0
    params: {rate_radps: 100}
  - name: f18
    kind: sensor.scale
    port: enc_counts.L2
    at_s: 0
    params: {factor: 1}
  - name: f19
    kind: sensor.bias
    port: enc_vel.R1
    at_s: 0
    params: {offset: 0}
expect:
  - never: abs(motor_i.L1) > 6
  - always: true.depth < 2
  - eventually: t > 9
  - never: CtrlHeartbeat.Ctrl_State == SAFE
