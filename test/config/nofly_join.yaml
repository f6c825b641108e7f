# A small area with a no-fly hole between the plan's start and its far end (SPEC section 11),
# for the DDS test of a join routed round the hole: 200 m x 100 m, L = 50 m, 5 UAVs.
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 200.0, 0.0, 200.0, 100.0, 0.0, 100.0]
      holes: [85.0, 30.0, 115.0, 30.0, 115.0, 70.0, 85.0, 70.0]
      hole_vertex_counts: [4]
      hole_margin: 3.0
    coverage:
      start: [0.0, 0.0]
    fleet:
      size: 5
    quality:
      coverage_length: 50.0
      gsd: 0.0
    limits:
      cruise_speed: 15.0
      max_speed: 17.0
      max_acceleration: 3.0
      max_agent_speed: 22.0
      max_agent_acceleration: 5.0
    mission:
      join_layer_spacing: 3.0
    formation:
      rate: 20.0
    supervisor:
      rate: 20.0
