# SPDX-License-Identifier: GPL-3.0-or-later
# A manta whose L1 command is an IEEE float: NaN and infinities must be rejected.
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: float.dbc}
loop: {duration_s: 1}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {alive: L1_Alive, signals: {L1_VoltageF: motor_v.L1}}
feedback: {}
