# expect: 7:74: signal unit 'V' does not convert to port servo.P1's unit 'rad'
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {alive: L1_Alive, tick: L1_Tick, signals: {L1_VoltageCmd: servo.P1}}
feedback:
  Encoder_L1: {alive: L1_Alive, signals: {L1_Position: enc_counts.L1, L1_Velocity: enc_vel.L1, L1_Current: motor_i.L1}}
