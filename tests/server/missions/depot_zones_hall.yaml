# Across the depot hall through the bundled example's 0.3 m/s zone (maps/default/zones/), for
# the speed-zone figure in docs/maps.md "Zones" (run with and without --zones).
timeout: 300
steps:
  - goal: {x: 13.0, y: 7.7, yaw: 0.0}
    timeout: 200
