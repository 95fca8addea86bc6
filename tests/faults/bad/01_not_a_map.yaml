# want: 2:1 expected a map
- just a list
