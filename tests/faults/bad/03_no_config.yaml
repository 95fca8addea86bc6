# want: 3:3 scenario.config
scenario:
  name: x
