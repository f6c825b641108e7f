# Holes and no-fly zones (SPEC section 11): 5 UAVs, L = 300 m over the 3.0 km x 1.2 km field of
# the dropout scenario, with a no-fly zone (a tilted building block, 10 m margin) and a no-care
# lake. The planner cuts the field into cells or strips cut at the hole, adds fill lanes where
# the line's cameras stop short of the tilted edges, routes the transits round the margin; the
# optimiser keeps every camera centre out of it; the independent monitor counts the poses that
# come within the margin (0, or the demo fails) and measures the area minus the holes imaged.
#   make demo SCENARIO=nofly
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 3000.0, 0.0, 3000.0, 1200.0, 0.0, 1200.0]
      holes: [1000.0, 400.0, 1400.0, 450.0, 1300.0, 800.0, 1050.0, 700.0,
              2000.0, 200.0, 2400.0, 200.0, 2400.0, 500.0, 2000.0, 500.0]
      hole_vertex_counts: [4, 4]
      hole_kinds: ["no_fly", "no_care"]
      hole_margin: 10.0
    coverage:
      start: [0.0, 0.0]      # the launch site: the plan starts at the nearest corner
    fleet:
      size: 5
      pose_timeout: 5.0
    quality:
      coverage_length: 300.0
      gsd: 0.0
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 2.5
      min_altitude: 10.0
      max_altitude: 120.0
    formation:
      rate: 20.0
    supervisor:
      rate: 20.0
    mission:
      autostart: false
    monitor:
      summary_period: 30.0
      gaps_period: 10.0
    demo:
      speed_up: 250.0        # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 900.0
      min_imaged: 0.995       # the margin band the cameras cannot reach from outside is not imaged
      pause:
        time: 0.0
      inspection:
        time: 0.0
