# The board's L1 motor commands arrive 3 bytes long (a wrong DLC, bit flips):
# the bridge rejects every one, so the command goes stale and the config's
# stale response (coast: the motor unpowered) takes over within its window.
scenario:
  name: manta_command_corrupt
  config: ../manta.yaml
  duration_s: 5
  seed: 12
faults:
  - name: bad_dlc
    kind: bus.corrupt
    message: MotorCmd_L1
    direction: rx
    at_s: 2
    duration_s: 1
    params: {bits: 3, dlc: 3}
expect:
  - within_s: 0.06
    after: bad_dlc
    that: motor_v.L1 == 0
  - always: abs(motor_i.L1) < 6
