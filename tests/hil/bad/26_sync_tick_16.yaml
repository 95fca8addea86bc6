# expect: 6:34: sync.tick: Sync_Tick16 must be an unsigned integer of 32 bits or more
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: cycle.dbc}
loop: {rate_hz: 1000}
sync: {message: PlantSync, tick: Sync_Tick16}
commands:
  MotorCmd_L1: {signals: {L1_VoltageCmd: motor_v.L1}}
feedback: {}
