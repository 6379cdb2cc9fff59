# Benchmark mission: the Fig. 3 waypoints across the whole bundled depot map (about 40 m of
# route), from its most open point. `time safenav-mission --offline` on it measures the offline
# speed end to end (process start, map load, roadmap, simulation, report).
timeout: 900
steps:
  - goal: {x: 12.0, y: 9.5, yaw: 0.0}
  - goal: {x: 24.0, y: 9.6, yaw: 0.0}
  - goal: {x: 28.4, y: 4.0, yaw: -1.57}
  - goal: {x: 4.0, y: 12.0, yaw: 3.14}
  - goal: {x: 3.5, y: 4.5, yaw: 3.14}
