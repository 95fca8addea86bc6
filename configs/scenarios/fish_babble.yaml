# A babbling node floods id 0x7F0 at 2 kHz toward the board for 2 s, and a
# burst of 20 error frames comes at 3 s: the board keeps running.
scenario:
  name: fish_babble
  config: ../fish.yaml
  duration_s: 5
  seed: 25
faults:
  - name: flood
    kind: bus.babble
    id: 0x7F0
    at_s: 1
    duration_s: 2
    params: {rate_hz: 2000}
  - name: errors
    kind: bus.inject
    id: 0x004
    at_s: 3
    params: {count: 20, error: 1}
expect:
  - never: CtrlHeartbeat.Ctrl_State == SAFE
  - eventually: t > 4.5
