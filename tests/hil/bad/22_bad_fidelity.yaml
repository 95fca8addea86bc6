# expect: 3:44: plant.fidelity: 'exact': reduced (the default) or panel
robot: fish
plant: {model: fish, variant: B, fidelity: exact}
bus: {iface: vcan0, dbc: ../../../configs/fish.dbc}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_Wheel: {alive: Wheel_Alive, tick: Wheel_Tick, signals: {Wheel_VoltageCmd: motor_v.Wheel}}
feedback:
  Encoder_Wheel: {alive: Wheel_Alive, signals: {Wheel_Position: enc_counts.Wheel, Wheel_Velocity: enc_vel.Wheel, Wheel_Current: motor_i.Wheel}}
