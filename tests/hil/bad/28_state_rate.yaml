# expect: 11:25: record.state_rate_hz: 300 Hz is not a whole number of ticks of loop.rate_hz
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: ../../../configs/manta.dbc}
loop: {rate_hz: 1000}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  Encoder_L1: {signals: {L1_Position: enc_counts.L1}}
record: {state_rate_hz: 300}
