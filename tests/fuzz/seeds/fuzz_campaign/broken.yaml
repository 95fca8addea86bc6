# The reference board, a controller that crashes and one that hangs (never
# answers a PlantSync): each run reported as what it was, and the campaign
# completes (tests/faults/test_campaign.sh).
campaign:
  scenario: base.yaml
  timeout_s: 6
matrix:
  ctrl: [default, "sleep 0.3; kill -SEGV $$", "exec sleep 600"]
