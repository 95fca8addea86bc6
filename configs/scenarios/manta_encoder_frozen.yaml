# The left front encoder's node hangs at 2 s for 1 s: the bus keeps carrying
# its last frame, the same position and the same alive counter, on its
# cycle.  The frames come but say nothing new: the board must see the alive
# counter stand still, take the encoder as lost (SAFE, Ctrl_Faults bits 4
# and 8) and come back to RUN when it counts again.
scenario:
  name: manta_encoder_frozen
  config: ../manta.yaml
  duration_s: 5
  seed: 41
faults:
  - name: frozen
    kind: bus.freeze
    message: Encoder_L1
    at_s: 2
    duration_s: 1
expect:
  - within_s: 0.2
    after: frozen
    that: CtrlHeartbeat.Ctrl_State == SAFE and CtrlHeartbeat.Ctrl_Faults >= 256
  - never: CtrlHeartbeat.Ctrl_State == SAFE and t < 2
  - eventually: CtrlHeartbeat.Ctrl_State == RUN and t > 3.3
