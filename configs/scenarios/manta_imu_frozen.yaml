# The IMU's gyro frames frozen on the bus (a hung sensor task repeating its
# last frame, alive counter and all).  The reference board watches the IMU's
# frames as it does the encoders' (its law does not use them, but a robot
# without attitude is not safe): their alive counter stands still, so it
# goes to SAFE (Ctrl_Faults bits 4 and 8).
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
    that: CtrlHeartbeat.Ctrl_State == SAFE and CtrlHeartbeat.Ctrl_Faults >= 256
