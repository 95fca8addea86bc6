# SPDX-License-Identifier: GPL-3.0-or-later
# A manta whose encoder feedback is a 64-byte CAN FD frame.
robot: manta
plant: {model: manta}
bus: {iface: vcan0, dbc: fd.dbc}
loop: {duration_s: 1}
sync: {message: PlantSync, tick: Sync_Tick}
commands:
  MotorCmd_L1: {signals: {L1_VoltageCmd: motor_v.L1}}
feedback:
  EncoderFD_L1: {signals: {L1_Position: enc_counts.L1}, const: {L1_Spare: 7}}
