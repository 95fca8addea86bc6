# expect: 6:13: stale.response: expected one of hold, zero, coast, brake
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
stale:
  response: freewheel
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {alive: L1_Alive, tick: L1_Tick, signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  Encoder_L1: {alive: L1_Alive, signals: {L1_Position: enc_counts.L1, L1_Velocity: enc_vel.L1, L1_Current: motor_i.L1}}
