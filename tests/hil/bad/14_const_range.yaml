# expect: 9:88: feedback.ServoFb_P1.const.P1_Current: 99 is outside the signal's range
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {alive: L1_Alive, tick: L1_Tick, signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  ServoFb_P1: {alive: P1_Alive, signals: {P1_Angle: servo_pos.P1}, const: {P1_Current: 99, P1_Moving: 0}}
