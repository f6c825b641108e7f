# CI's dropout scenario (SPEC section 9): the short mission of demo_short.yaml without pause and
# inspection; UAV 2 drops out mid-lane at t = 100 s (pose and motion stop). The supervisor
# re-forms the line with 4, the monitor's gaps go to mission/plan_refly, the re-fly is flown.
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
      gaps_period: 10.0
    demo:
      speed_up: 250.0        # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 300.0
      min_imaged: 0.999
      faults: ["drop 2 100"]
      refly: true
      pause:
        time: 0.0
      inspection:
        time: 0.0
