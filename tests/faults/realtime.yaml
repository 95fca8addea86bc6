# A realtime scenario with no room for a missed deadline (miss_budget 0):
# the verdict must be "invalid" exactly when the run overran, and then pass
# nothing (tests/faults/test_scenarios.sh checks it against the manifest).
scenario:
  name: realtime
  config: ../../configs/manta.yaml
  mode: realtime
  duration_s: 1
  seed: 5
  miss_budget: 0
faults:
  - name: bias
    kind: sensor.bias
    port: depth
    at_s: 0.5
    params: {offset: 0.1}
expect:
  - eventually: t > 0.9
