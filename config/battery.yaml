# A battery fault ends a sortie early (SPEC section 12): `make demo SCENARIO=battery`. The short
# 1.5 km x 0.6 km mission (5 UAVs, L = 200 m, 8.6 min of line) on a 63 Wh battery, planned as two
# sorties from a home beside the area. UAV 3's pack drains 1.5 times the model from 150 s after
# the start: its battery reports end sortie 1 early (the reason names UAV 3), the fleet lands and
# swaps, sortie 2 flies on from where sortie 1 stopped to the planned seam, sortie 3 to the end;
# the monitor finds the area imaged across both seams. CI flies this file (test_sorties_e2e.py).
/**:
  ros__parameters:
    area:
      polygon: [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0]
    fleet:
      size: 5
      pose_timeout: 5.0        # [s] the simulator reports once per simulated second (sim.period)
      home: [-40.0, 300.0]
    energy:
      battery_wh: 63.0
      swap_time: 30.0
    mission:
      auto_swap: true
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
      timeout: 300.0
      min_imaged: 0.999
      faults: ["battery 3 150 1.5"]
      pause:
        time: 0.0
      inspection:
        time: 0.0
