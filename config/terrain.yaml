# A survey over hills (SPEC section 14): 5 UAVs over a 600 m x 400 m field on the repository's
# own DEM (out/dem/hills.tif, written by scripts/make_dem.py at set-up: a 3 % tilt, a 24 m ridge
# 300 m wide across the lanes and a 10 m bowl). Every UAV follows the ground under its own
# footprint, so the footprints still meet on the ground and the GSD holds; over the ridge's
# flanks the leader slows so no UAV climbs or descends faster than the ground's share of the
# limits. The coverage monitor reads the DEM itself and measures the footprints on the ground.
#   make demo SCENARIO=terrain
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 600.0, 0.0, 600.0, 400.0, 0.0, 400.0]
      origin: [47.397742, 8.545594, 488.0]   # map frame origin: PX4 SITL's default home
      terrain_file: out/dem/hills.tif        # heights above mean sea level, as the origin's altitude
    fleet:
      size: 5
    quality:
      coverage_length: 200.0   # L [m]: 40 m per UAV, 52 m above the ground
      gsd: 0.0
      max_gsd: 0.0
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 2.5
      min_altitude: 10.0       # above the ground (SPEC section 14)
      max_altitude: 120.0      # above the ground: the usual legal cap
      max_climb_rate: 3.0      # the ground may take half of each (TERRAIN_RATE_SHARE)
      max_descent_rate: 2.0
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
      timeout: 600.0
      min_imaged: 0.999
      refly: false
      pause:
        time: 0.0
