# expect: 4:11: invalid leading UTF-8 octet (byte 0xFF at offset
robot: manta
plant:
  model: mÿanta
