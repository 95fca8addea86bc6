# want: - scenario.config: .*no_such.yaml: cannot open
scenario:
  config: ../../../configs/no_such.yaml
