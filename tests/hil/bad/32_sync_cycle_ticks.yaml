# expect: 6:33: loop.rate_hz: the sync cycle 5 ms is not a whole number of ticks (3 ms at 333.333 Hz)
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
sync: {message: PlantSync, tick: Sync_Tick}
loop: {mode: lockstep, rate_hz: 333.333333333333333}
commands:
  MotorCmd_L1: {signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  Encoder_L1: {alive: L1_Alive, signals: {L1_Position: enc_counts.L1, L1_Velocity: enc_vel.L1, L1_Current: motor_i.L1}}
