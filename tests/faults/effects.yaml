# Each sensor fault on a port the manta's board's law does not read (so the
# plant runs as without it; the board watches the IMU's frames, so the NaN,
# which keeps its frame from going out, and the dropout last 50 ms, under
# its 100 ms window), a dropout and a duplicate of a frame,
# and two actuator faults; tests/faults/test_scenarios.sh compares the
# recording with tests/faults/effects_none.yaml's (the same run without
# faults) column by column and frame by frame.
scenario:
  name: effects
  config: ../../configs/manta.yaml
  duration_s: 2
  seed: 8
faults:
  - {name: stuck, kind: sensor.stuck, port: imu_f.x, at_s: 0.5, duration_s: 0.5}
  - {name: bias, kind: sensor.bias, port: imu_f.y, at_s: 0.5, duration_s: 0.5, params: {offset: 0.25}}
  - {name: drift, kind: sensor.drift, port: imu_f.z, at_s: 0.5, duration_s: 0.5, params: {rate: 2}}
  - {name: scale, kind: sensor.scale, port: imu_w.x, at_s: 0.5, duration_s: 0.5, params: {factor: 3}}
  - {name: quant, kind: sensor.quantize, port: att.roll, at_s: 0.5, duration_s: 0.5, params: {step: 0.01}}
  - {name: nan, kind: sensor.nan, port: imu_w.z, at_s: 0.5, duration_s: 0.05}
  - {name: noise, kind: sensor.noise, port: imu_w.y, at_s: 0.5, duration_s: 0.5, params: {sd: 0.1}}
  - {name: gone, kind: sensor.dropout, message: Imu_Attitude, at_s: 1.2, duration_s: 0.05}
  - {name: twice, kind: bus.duplicate, message: Temps, direction: tx, at_s: 0.2}
  - {name: short, kind: actuator.short, motor: R2, at_s: 1.5, duration_s: 0.2}
  - {name: dead_enc, kind: actuator.encoder_loss, motor: L2, at_s: 1.5, duration_s: 0.2}
expect:
  - always: motor_mode.R2 == 2
    during: short
  - always: enc_vel.L2 == 0
    during: dead_enc
