# CI's no-fly scenario (SPEC section 11): the short mission of demo_short.yaml (1.5 km x 0.6 km,
# L = 200 m, 5 UAVs) with a tilted no-fly hole in the middle (10 m margin), flown over DDS; the
# independent monitor must count no pose within the margin.
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0]
      holes: [600.0, 220.0, 820.0, 260.0, 760.0, 420.0, 620.0, 380.0]
      hole_vertex_counts: [4]
      hole_margin: 10.0
    coverage:
      start: [0.0, 0.0]
    fleet:
      size: 5
      pose_timeout: 5.0
    quality:
      coverage_length: 200.0
      gsd: 0.0
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 2.5
    formation:
      rate: 20.0
    supervisor:
      rate: 20.0
    monitor:
      summary_period: 20.0
      gaps_period: 10.0
    demo:
      speed_up: 250.0        # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 300.0
      min_imaged: 0.99
      pause:
        time: 0.0
      inspection:
        time: 0.0
