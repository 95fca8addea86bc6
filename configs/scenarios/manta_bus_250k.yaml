# The manta's bus at 250 kbit/s instead of 1 Mbit/s from 0.5 s.  Its catalog
# needs a third of a 1 Mbit/s bus (two thirds of a 500 kbit/s one): at 250 k
# the bus is full, frames wait in arbitration (the lowest ids first), the
# high-id feedback starves, and the board must go to SAFE within 300 ms.
scenario:
  name: manta_bus_250k
  config: ../manta.yaml
  duration_s: 3
  seed: 27
faults:
  - name: slow_bus
    kind: bus.bitrate
    at_s: 0.5
    params: {bitrate: 250000}
expect:
  - within_s: 0.3
    after: slow_bus
    that: CtrlHeartbeat.Ctrl_State == SAFE
  - never: abs(motor_i.L1) > 6
