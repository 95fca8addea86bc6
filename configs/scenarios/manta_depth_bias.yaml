# The depth sensor reads 0.3 m deeper than the robot is from 1 s on (a
# pressure offset).  The board's depth hold believes it and rises: the true
# depth ends shallower than what the board is told.
scenario:
  name: manta_depth_bias
  config: ../manta.yaml
  duration_s: 6
  seed: 14
faults:
  - name: bias
    kind: sensor.bias
    port: depth
    at_s: 1
    params: {offset: 0.3}
expect:
  - always: abs(depth - true.depth - 0.3) < 1e-9
    during: bias
  - eventually: true.depth < depth - 0.29
