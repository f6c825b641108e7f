# A photogrammetry survey (SPEC section 13): 5 UAVs with survey cameras over a 900 m x 460 m
# field at 3 cm/px, 75 % front and 60 % side overlap (the usual settings), one frame every 2 s
# at most. The plan lays every UAV's frames and flies no faster than they allow (the trigger
# rule: (1 - f) w / 2 s); distance_computer triggers each frame when it falls due, and the
# independent coverage_monitor builds its ledger from the frames alone (each at its UAV's pose
# at the trigger), measures the overlaps and must find the whole area in frames. The inspection
# on lane 0 lowers 3 UAVs: the mission clock slows through its window so their shorter frames
# keep the front overlap (SPEC section 13).
#   make demo SCENARIO=photo
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 900.0, 0.0, 900.0, 460.0, 0.0, 460.0]
    fleet:
      size: 5
      pose_timeout: 5.0        # [s] the simulator reports once per simulated second (sim.period)
    camera:
      mode: photo
      trigger_interval: 2.0    # [s] JPEG on a common survey drone
      exposure_time: 0.001
    quality:
      coverage_length: 0.0
      gsd: 0.03                # [m/px] 3 cm/px: 57.6 m footprints, L = 5 x 0.4 x 57.6 = 115.2 m
      max_gsd: 0.0
      side_overlap: 0.6
      front_overlap: 0.75
      max_blur_px: 0.5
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
      speed_up: 250.0          # at most: lock-step makes any speed-up safe, the CPU sets the pace
      timeout: 900.0
      min_imaged: 0.999        # of the area in frames (the monitor's frame ledger)
      refly: false
      pause:
        time: 0.0
      inspection:              # photo mode slows the clock through it (SPEC section 13)
        time: 60.0             # mission time of the request [s]
        ahead: 350.0           # area centre this far ahead of the leader on its lane [m]
        offset: 0.0            # ... on the lane's centre line
        length: 45.0           # l_insp [m]: 3 UAVs at 15 m each, footprints 37.5 m instead of 57.6 m
        count: 3
