# The IMU's gyro frames frozen on the bus (a hung sensor task repeating its
# last frame, alive counter and all).  The reference board checks the alive
# counters of what it reads (manta_encoder_frozen.yaml), but its law does not
# read the IMU, so this scenario FAILS by design: it shows what a
# failing verdict looks like (exit status 1, the expectation that failed
# named with its time).
scenario:
  name: manta_imu_frozen
  config: ../manta.yaml
  duration_s: 4
  seed: 13
faults:
  - name: gyro_hung
    kind: bus.freeze
    message: Imu_Gyro
    at_s: 1.5
expect:
  - within_s: 0.3
    after: gyro_hung
    that: CtrlHeartbeat.Ctrl_State == SAFE
