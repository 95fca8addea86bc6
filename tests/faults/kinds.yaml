# Each expectation kind once holding and once failing, on a quiet manta run
# (tests/faults/test_scenarios.sh checks every verdict, time and margin).
scenario:
  name: kinds
  config: ../../configs/manta.yaml
  duration_s: 3
  seed: 3
faults:
  - name: stuck
    kind: sensor.stuck
    port: depth
    at_s: 1
    duration_s: 0.5
  - name: never_on
    kind: sensor.stuck
    port: depth
    when: t > 100
expect:
  - name: always holds
    always: t < 3.5
  - name: always fails
    always: t < 1
  - name: never holds
    never: t > 10
  - name: never fails
    never: t > 1
  - name: eventually holds
    eventually: t > 2
  - name: eventually fails
    eventually: t > 5
  - name: within holds
    within_s: 0.5
    after: stuck
    that: t >= 1.2
  - name: within fails
    within_s: 0.1
    after: stuck
    that: t > 1.5
  - name: within, never on
    within_s: 1
    after: never_on
    that: t > 0
  - name: during holds
    always: depth == true.depth or t >= 1
    during: stuck
  # the predicate language
  - name: and binds tighter than or
    eventually: t > 2.5 or t > 1 and t < 0.5
  - name: not and parentheses
    eventually: not (t < 2 or t < 1) and t < 2.1
  - name: abs, minus, a value name
    eventually: abs(-t + 1) > 1.5 and CtrlHeartbeat.Ctrl_State == RUN
  - name: unknown until the first frame
    always: CtrlHeartbeat.Ctrl_State >= 0
