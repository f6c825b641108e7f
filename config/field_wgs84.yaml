# A field drawn on a map (config/field.geojson, WGS84) flown by 3 UAVs under a 120 m airspace cap:
# the README's worked example from GeoJSON to QGroundControl .plan files and the MAVLink bridge.
# One file feeds every node (/**) and `mission-plan`. Units: metres, radians, seconds;
# frame: map (REP-103 ENU) about area.origin.
/**:
  ros__parameters:
    area:
      file: config/field.geojson          # WGS84, drawn on a map (relative to the working directory)
      origin: [47.397742, 8.545594, 488.0] # map frame origin [lat, lon, alt]: PX4 SITL's default home
    camera:
      horizontal_fov: 0.7330382858376184   # 42 deg: what the paper's tables were computed with
      vertical_fov: 0.42
      image_width_px: 1920
      image_height_px: 1080
    fleet:
      size: 3
    quality:
      coverage_length: 240.0   # L [m]: 80 m per UAV, flown at 104 m
      gsd: 0.0                 # [m/px]; 0 to use quality.coverage_length
      max_gsd: 0.0             # 0 = no bound
    grid:
      waypoint_spacing: 0.0    # 0 = along-track footprint w at the surveillance altitude
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 2.5
      min_altitude: 10.0
      max_altitude: 120.0      # a real airspace cap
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
    supervisor:
      rate: 10.0
      stream_timeout: 0.5
    monitor:
      summary_period: 60.0
