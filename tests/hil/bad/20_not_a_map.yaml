# expect: 2:1: expected a map of sections
- robot
- manta
