# SPDX-License-Identifier: GPL-3.0-or-later
#
# A momentum-wheel fish on the bridge (robot D: trapezoid + triangle tail;
# variant A..D selects the robot).  The plant is planar, on the surface: the
# IMU's specific force is gravity alone and its roll and pitch are zero.
robot: fish

plant:
  model: fish
  variant: D
  fidelity: reduced     # or panel: the panel method's circulatory loads (plant/fish/MODEL.md)
  params: {}            # extension terms, e.g. passive_tail.free: 0 (a rigid foil)

bus:
  iface: vcan0
  dbc: fish.dbc

loop:
  mode: realtime
  rate_hz: 1000
  overrun: skip
  cpu: -1
  seed: 1
  duration_s: 20
  lockstep_timeout_s: 2

stale:
  window_ms: 50
  alive_frames: 5
  response: coast

record:
  state_rate_hz: 100

sync: {message: PlantSync, tick: Sync_Tick, period: Sync_Period, alive: Sync_Alive}

commands:
  CtrlHeartbeat: {alive: Ctrl_Alive, signals: {}}   # the board itself: stale when it stops
  MotorCmd_Wheel: {alive: Wheel_Alive, tick: Wheel_Tick, signals: {Wheel_VoltageCmd: motor_v.Wheel, Wheel_Mode: motor_mode.Wheel}}

feedback:
  Encoder_Wheel: {alive: Wheel_Alive, signals: {Wheel_Position: enc_counts.Wheel, Wheel_Velocity: enc_vel.Wheel, Wheel_Current: motor_i.Wheel}}
  Imu_Accel:  {alive: Imu_AccAlive, const: {Imu_Fx: 0, Imu_Fy: 0, Imu_Fz: -9.81}}
  Imu_Gyro:   {alive: Imu_GyroAlive, signals: {Imu_R: gyro.body}, const: {Imu_P: 0, Imu_Q: 0}}
  Imu_Attitude: {alive: Imu_AttAlive, signals: {Imu_Yaw: heading}, const: {Imu_Roll: 0, Imu_Pitch: 0, Imu_TempBoard: 28}}
  TailGyro1:  {alive: Tail1_Alive, signals: {Tail1_R: gyro.tail1, Tail1_Angle: hinge.tail1}, const: {Tail1_Present: 1}}
  TailGyro2:  {alive: Tail2_Alive, signals: {Tail2_R: gyro.tail2, Tail2_Angle: hinge.tail2}, const: {Tail2_Present: 1}}
  Depth:      {alive: Depth_Alive, const: {Depth_Pressure: 101815, Depth_Depth: 0.05, Depth_WaterTemp: 21}}
  Temps:      {alive: Temp_Alive, const: {Temp_Wheel: 30, Temp_Battery: 28, Temp_Cabin: 29, Temp_BattVoltage: 7.4}}
  PlantStatus: {alive: Plant_Alive, signals: {Plant_SimTime: t, Plant_Rejects: bridge.rejects}, const: {Plant_State: 1, Plant_Faults: 0}}
