# expect: 7:59: commands.MotorCmd_L1: message MotorCmd_L1 has no signal 'L1_Volts'
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {alive: L1_Alive, tick: L1_Tick, signals: {L1_Volts: motor_v.L1}}
feedback:
  Encoder_L1: {alive: L1_Alive, signals: {L1_Position: enc_counts.L1, L1_Velocity: enc_vel.L1, L1_Current: motor_i.L1}}
