# Default mission: the paper's Scenario 2 surveillance (L = 500 m, N = 7, alpha = 42 deg) over a 6.6 km x 6.4 km area,
# with its small inspection (l_insp = 135 m, 5 UAVs) requested on the first lane.
# One file feeds every node (/**) and `mission-plan`. Units: metres, radians, seconds;
# frame: map (REP-103 ENU).
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 6200.0, 0.0, 6600.0, 5400.0, 2800.0, 6400.0, -300.0, 4800.0]
    camera:
      horizontal_fov: 0.7330382858376184   # 42 deg: what the paper's tables were computed with
      vertical_fov: 0.42
      image_width_px: 1920
      image_height_px: 1080
    fleet:
      size: 7
      pose_timeout: 5.0        # [s] simulated: the lock-step simulator reports once a simulated second (sim.period)
      home: [3100.0, 3100.0]   # take-off, landing and swaps near the area's centre (the corners are out of reach)
    quality:
      coverage_length: 500.0   # L [m]; 0 to use quality.gsd
      gsd: 0.0                 # [m/px]; 0 to use quality.coverage_length
      max_gsd: 0.0             # 0 = no bound
    grid:
      waypoint_spacing: 0.0    # 0 = along-track footprint w at the surveillance altitude
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 2.5
      min_altitude: 10.0
      # the paper's Scenario 2 needs 250.7 m: its 2 unassigned UAVs cover 385 m of swath (a real airspace caps 120 m)
      max_altitude: 260.0
      max_climb_rate: 3.0
      max_descent_rate: 2.0
      max_agent_speed: 15.0
      max_agent_acceleration: 4.0
    trajectory:
      degree: 7
      samples_per_segment: 50
      merge_collinear: true
      keep_segments: 2
      max_stretch_rounds: 8
    formation:
      frame: lane_axis
      gap_rule: true
      transition: smooth
      rate: 20.0
    inspection:
      lead_distance: 50.0     # reach the inspection layout 50 m (5 s) before the area: the vehicles settle
    mission:
      autostart: false         # the demo starts the mission with an ExecuteMission goal
      auto_swap: true          # between sorties: take off again energy.swap_time after the landing
    energy:                    # SPEC section 12: a 2-3 kg survey quadcopter (core/mission/energy.py)
      battery_wh: 180.0        # about 25 min aloft at cruise with energy.reserve 0.2 left on landing
      reserve: 0.2
      swap_time: 300.0         # [s] on the ground to swap the batteries
    supervisor:
      rate: 10.0
      stream_timeout: 0.5
    monitor:
      summary_period: 60.0
    demo:
      speed_up: 250.0        # simulated seconds per wall second (at most; 2 cores give about 140)
      timeout: 1800.0
      min_imaged: 0.999      # exit non-zero below this imaged fraction
      pause:                 # mission/pause at this mission time, mission/resume after the duration
        time: 150.0            # in sortie 1 (its 64 kJ to spare cover the minute of hover; in a sortie
                               # planned to the last kJ a pause would end it early: the battery rule)
        duration: 60.0
      inspection:               # requested by a real call of mission/request_inspection
        time: 60.0             # mission time of the request [s] (in sortie 1, which has the energy to spare)
        ahead: 1500.0          # area centre this far ahead of the leader on its lane [m]; the
                               # transition is timed by the climb and descent limits
        offset: 202.5         # ... and this far right of the lane centre line [m]
        length: 135.0          # l_insp [m]
        count: 5
