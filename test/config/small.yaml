# A small, fast mission for the DDS tests: 1.2 km x 0.6 km, L = 200 m, 5 UAVs. The leader brakes
# and starts at 5 m/s^2 (a pause from cruise takes 2 s, not 4 s at the 2.5 of the scenarios): the
# wall-clock tests wait through every ramp they command, and none of them is about its length
# (the ramps' bounds are the core's tests: test_clock, test_supervisor).
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 1200.0, 0.0, 1200.0, 600.0, 0.0, 600.0]
    fleet:
      size: 5
    quality:
      coverage_length: 200.0
      gsd: 0.0
    limits:
      cruise_speed: 10.0
      max_speed: 12.0
      max_acceleration: 5.0
      max_agent_acceleration: 7.5   # the line's share above the leader's, within sim.max_acceleration = 8
    formation:
      k_alpha: 2.0
      k_beta: 2.0
      rate: 20.0
    supervisor:
      rate: 20.0
      # two graphs share two cores under make test: a process starved for half a second is
      # load, not a dead stream (the kill -9 tests hold the stream dead for 2 s)
      stream_timeout: 1.0
