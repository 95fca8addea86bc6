# On the pitching schedule (the horizontal DOF swings the pectoral fins by
# +-20 deg), the left pectoral servo P1 jams at 2 s where it stands.  Its
# feedback stops following the command: the board must call it a stuck servo
# and go to SAFE within a second.
scenario:
  name: manta_pectoral_jam
  config: ../manta.yaml
  schedule: ../../controllers/schedules/manta_pitch.sched
  duration_s: 4
  seed: 33
faults:
  - name: jam
    kind: actuator.servo_jam
    servo: P1
    at_s: 2
expect:
  - within_s: 1
    after: jam
    that: CtrlHeartbeat.Ctrl_State == SAFE and CtrlHeartbeat.Ctrl_Faults >= 128
  - never: CtrlHeartbeat.Ctrl_State == SAFE and t < 2
