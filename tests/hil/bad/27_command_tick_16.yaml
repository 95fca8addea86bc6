# expect: 8:23: commands.MotorCmd_L1.tick: L1_Tick16 must be an unsigned integer of 32 bits
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: cycle.dbc}
loop: {rate_hz: 1000}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {tick: L1_Tick16, signals: {L1_VoltageCmd: motor_v.L1}}
feedback: {}
