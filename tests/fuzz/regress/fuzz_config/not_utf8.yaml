robot: mÿanta
