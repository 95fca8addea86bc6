# SPDX-License-Identifier: GPL-3.0-or-later
#
# The robotic manta on the bridge: its plant, bus, loop, and the binding of
# configs/manta.dbc's signals to the plant's ports (`hil run --ports manta`).
# Units convert at the binding (deg <-> rad, deg/s <-> rad/s).
robot: manta

plant:
  model: manta
  params: {}            # extension terms by TERM.PARAM, e.g. delay.tau_s: 0.02

bus:
  iface: vcan0
  dbc: manta.dbc        # relative to this file

loop:
  mode: realtime        # realtime | lockstep | replay
  rate_hz: 1000
  overrun: skip         # skip | catch_up
  cpu: -1               # -1: no affinity
  seed: 1
  duration_s: 20
  lockstep_timeout_s: 2

stale:
  window_ms: 50         # a command missing this long is stale
  alive_frames: 5       # ... or its alive counter frozen this many frames
  response: coast       # hold | zero | coast (motors unpowered, servos hold)

record:
  state_rate_hz: 100

sync: {message: PlantSync, tick: Sync_Tick, period: Sync_Period, alive: Sync_Alive}

commands:
  CtrlHeartbeat: {alive: Ctrl_Alive, signals: {}}   # the board itself: stale when it stops
  MotorCmd_L1: {alive: L1_Alive, tick: L1_Tick, signals: {L1_VoltageCmd: motor_v.L1, L1_Mode: motor_mode.L1}}
  MotorCmd_L2: {alive: L2_Alive, tick: L2_Tick, signals: {L2_VoltageCmd: motor_v.L2, L2_Mode: motor_mode.L2}}
  MotorCmd_R1: {alive: R1_Alive, tick: R1_Tick, signals: {R1_VoltageCmd: motor_v.R1, R1_Mode: motor_mode.R1}}
  MotorCmd_R2: {alive: R2_Alive, tick: R2_Tick, signals: {R2_VoltageCmd: motor_v.R2, R2_Mode: motor_mode.R2}}
  ServoCmd_P1: {alive: P1_Alive, signals: {P1_AngleCmd: servo.P1}}
  ServoCmd_P2: {alive: P2_Alive, signals: {P2_AngleCmd: servo.P2}}
  ServoCmd_B1: {alive: B1_Alive, signals: {B1_AngleCmd: servo.B1}}
  ServoCmd_B2: {alive: B2_Alive, signals: {B2_AngleCmd: servo.B2}}
  ServoCmd_T:  {alive: T_Alive,  signals: {T_AngleCmd: servo.T}}

feedback:
  Encoder_L1: {alive: L1_Alive, signals: {L1_Position: enc_counts.L1, L1_Velocity: enc_vel.L1, L1_Current: motor_i.L1}}
  Encoder_L2: {alive: L2_Alive, signals: {L2_Position: enc_counts.L2, L2_Velocity: enc_vel.L2, L2_Current: motor_i.L2}}
  Encoder_R1: {alive: R1_Alive, signals: {R1_Position: enc_counts.R1, R1_Velocity: enc_vel.R1, R1_Current: motor_i.R1}}
  Encoder_R2: {alive: R2_Alive, signals: {R2_Position: enc_counts.R2, R2_Velocity: enc_vel.R2, R2_Current: motor_i.R2}}
  ServoFb_P1: {alive: P1_Alive, signals: {P1_Angle: servo_pos.P1}, const: {P1_Current: 0.1, P1_Moving: 0}}
  ServoFb_P2: {alive: P2_Alive, signals: {P2_Angle: servo_pos.P2}, const: {P2_Current: 0.1, P2_Moving: 0}}
  ServoFb_B1: {alive: B1_Alive, signals: {B1_Angle: servo_pos.B1}, const: {B1_Current: 0.1, B1_Moving: 0}}
  ServoFb_B2: {alive: B2_Alive, signals: {B2_Angle: servo_pos.B2}, const: {B2_Current: 0.1, B2_Moving: 0}}
  ServoFb_T:  {alive: T_Alive,  signals: {T_Angle: servo_pos.T},   const: {T_Current: 0.1, T_Moving: 0}}
  Imu_Accel:  {alive: Imu_AccAlive, signals: {Imu_Fx: imu_f.x, Imu_Fy: imu_f.y, Imu_Fz: imu_f.z}}
  Imu_Gyro:   {alive: Imu_GyroAlive, signals: {Imu_P: imu_w.x, Imu_Q: imu_w.y, Imu_R: imu_w.z}}
  Imu_Attitude: {alive: Imu_AttAlive, signals: {Imu_Roll: att.roll, Imu_Pitch: att.pitch, Imu_Yaw: att.yaw}, const: {Imu_TempBoard: 31.5}}
  Depth:      {alive: Depth_Alive, signals: {Depth_Pressure: pressure, Depth_Depth: depth}, const: {Depth_WaterTemp: 21.0}}
  Temps:      {alive: Temp_Alive, const: {Temp_L1: 35, Temp_L2: 35, Temp_R1: 35, Temp_R2: 35, Temp_Battery: 30, Temp_Cabin: 31, Temp_BattVoltage: 29.6}}
  PlantStatus: {alive: Plant_Alive, signals: {Plant_SimTime: t, Plant_Rejects: bridge.rejects}, const: {Plant_State: 1, Plant_Faults: 0}}
