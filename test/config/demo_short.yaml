# A short scenario for CI's end-to-end demo test: 1.5 km x 0.6 km, L = 200 m, 5 UAVs, an
# inspection on the first lane and a pause; about 8 simulated minutes.
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0]
    fleet:
      size: 5
      pose_timeout: 5.0        # [s] the simulator reports once per simulated second (sim.period)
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
    demo:
      speed_up: 250.0        # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 240.0
      pause:
        time: 20.0
        duration: 10.0
      inspection:
        time: 40.0
        ahead: 450.0
        offset: 80.0       # area 60 m wide reaching 10 m past the swath's right edge (L/2 = 100 m)
        length: 60.0
        count: 3
