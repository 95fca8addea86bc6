# Four faults whose effect is a number (tests/faults/test_scenarios.sh
# checks each against the same run without faults, effects2_none.yaml), on
# the pitching schedule (the pectoral servos swing +-20 deg at 0.8 Hz):
#   slow:     P1's command rate-limited to 0.5 rad/s from 1 s for 2 s;
#   lash:     0.1 rad of backlash in P2 from 1 s for 2 s;
#   ramp:     the body's drag scale rising 0.5 a second from 1 s for 1 s;
#   miscount: R1's encoder missing a quarter of its counts from 1 s for 1 s.
scenario:
  name: effects2
  config: ../../configs/manta.yaml
  schedule: ../../controllers/schedules/manta_pitch.sched
  duration_s: 3.5
  seed: 9
faults:
  - {name: slow, kind: actuator.servo_slow, servo: P1, at_s: 1, duration_s: 2, params: {rate_radps: 0.5}}
  - {name: lash, kind: actuator.backlash, servo: P2, at_s: 1, duration_s: 2, params: {width_rad: 0.1}}
  - {name: ramp, kind: plant.ramp, param: body_drag.scale, at_s: 1, duration_s: 1, params: {rate: 0.5}}
  - {name: miscount, kind: actuator.encoder_miscount, motor: R1, at_s: 1, duration_s: 1, params: {lost_frac: 0.25}}
expect:
  - eventually: t > 3
