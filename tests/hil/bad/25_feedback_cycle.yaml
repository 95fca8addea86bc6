# expect: 10:15: feedback.Encoder_L1: its cycle of 7 ms is not a whole number of ticks
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: cycle.dbc}
loop: {rate_hz: 400}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  Encoder_L1: {signals: {L1_Position: enc_counts.L1}}
