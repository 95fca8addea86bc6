# want: 4:1 did not find expected
scenario:
  config: [unclosed
