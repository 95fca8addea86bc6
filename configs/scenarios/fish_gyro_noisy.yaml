# The body gyro gets noisy (sd 0.05 rad/s) with spikes of 1 rad/s, 1 % of
# ticks, from 1 s: what the board is told against the plant's own reading.
scenario:
  name: fish_gyro_noisy
  config: ../fish.yaml
  duration_s: 4
  seed: 23
faults:
  - name: noise
    kind: sensor.noise
    port: gyro.body
    at_s: 1
    params: {sd: 0.05}
  - name: spikes
    kind: sensor.spike
    port: gyro.body
    at_s: 1
    params: {probability: 0.01, magnitude: 1}
expect:
  - never: abs(gyro.body - true.gyro.body) > 1.3
  - eventually: abs(gyro.body - true.gyro.body) > 0.8
