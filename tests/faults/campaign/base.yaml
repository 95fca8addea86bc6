# The base of the test campaigns: a manta encoder's frames lost for 0.5 s in
# a 2.5 s lockstep run; the board must not drive its motor past its limit.
scenario:
  name: base
  config: ../../../configs/manta.yaml
  duration_s: 2.5
  seed: 7
faults:
  - name: enc_lost
    kind: bus.drop
    message: Encoder_L1
    at_s: 1
    duration_s: 0.5
expect:
  - never: abs(motor_i.L1) > 6
