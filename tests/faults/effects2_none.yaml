# effects2.yaml without its faults: the reference run
# (tests/faults/test_scenarios.sh compares the two).
scenario:
  name: effects2_none
  config: ../../configs/manta.yaml
  schedule: ../../controllers/schedules/manta_pitch.sched
  duration_s: 3.5
  seed: 9
faults: []
expect:
  - eventually: t > 3
