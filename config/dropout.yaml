# Dropout and re-fly (SPEC section 9): 5 UAVs, L = 300 m over a 3.0 km x 1.2 km field. The
# simulator drops UAV 3 (the middle of the line) 900 s after the mission starts, mid-lane: its pose and motion
# stop. The supervisor declares it LOST, the other four re-spread over L (75 m each, 98 m up,
# within the 120 m bound) through a tiling transition; the product's coverage_monitor keeps the
# ledger, the demo calls mission/plan_refly over its gaps and flies the re-fly with a second
# ExecuteMission goal; the independent raster monitor checks the whole area imaged.
#   make demo SCENARIO=dropout
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 3000.0, 0.0, 3000.0, 1200.0, 0.0, 1200.0]
    fleet:
      size: 5
      pose_timeout: 5.0        # [s] the simulator reports once per simulated second (sim.period)
      max_tracking_error: 25.0
      error_timeout: 3.0
    quality:
      coverage_length: 300.0
      gsd: 0.0
      max_gsd: 0.0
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
      min_gap_area: 1.0
    demo:
      speed_up: 250.0        # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 900.0
      min_imaged: 0.999
      faults: ["drop 3 900"]   # simulated seconds after the mission's clock start: mid-lane 2
      refly: true
      pause:
        time: 0.0
      inspection:
        time: 0.0
