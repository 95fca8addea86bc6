# The bus goes down for half a second at 2 s (a connector shaken loose, a
# transceiver reset), in real time: no frame crosses either way.  The bridge
# sees the board's commands go stale and coasts the motors; when the link
# comes back, the board (stale itself meanwhile) and the bridge pick up.
# With hil test --iface vcan0 as root the interface itself goes down and up
# (ip link set); elsewhere the fault layer loses every frame itself.
scenario:
  name: manta_link_down
  config: ../manta.yaml
  mode: realtime
  duration_s: 4
  seed: 43
faults:
  - name: unplugged
    kind: bus.link_down
    at_s: 2
    duration_s: 0.5
expect:
  - within_s: 0.15
    after: unplugged
    that: motor_mode.L1 == 0
  - eventually: CtrlHeartbeat.Ctrl_State == RUN and motor_mode.L1 == 1 and t > 2.6
