"""Sortie planning benchmarks (SPEC section 12); ratios within one run.

    python bench/bench_sorties.py

1. The split of Scenario 2 (config/mission.yaml: 7 UAVs, 2.5 h) on batteries from unlimited
   down to the smallest that reaches its far end from the first waypoint, with the time of each
   part: the line's energy (the tracks and their integral), the joins there and back at every
   grid point, and the dynamic programme (issue 21's goal: the whole split within 1 s).
2. The energy integral per sample (EnergyModel.flown) against the number of samples.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from mission_manager.core.mission.energy import EnergyModel
from mission_manager.core.planning.config import load_parameters, mission_config, sortie_settings
from mission_manager.core.planning.plan import plan_mission, surveillance_tracks
from mission_manager.core.planning.sorties import (
    home_spots,
    mission_grid,
    plan_costs,
    plan_sorties,
    split,
)
from mission_manager.errors import SortieInfeasible

ROOT = Path(__file__).resolve().parents[1]


def best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def scenario_2() -> None:
    values = load_parameters(ROOT / "config" / "mission.yaml")
    plan = plan_mission(mission_config(values), 10.0)
    settings = sortie_settings(values)  # the demo's home, spacing and layers
    flight = plan.flight
    home = settings.home_for(plan.coverage.waypoints[0, :2], flight.geometry.origin)
    taus = mission_grid(flight.duration)
    t_fine = np.interp(np.arange(4 * (len(taus) - 1) + 1) / 4, np.arange(len(taus)), taus)
    tracks_time = best(lambda: surveillance_tracks(flight.geometry, flight, t_fine))
    tracks, yaw = surveillance_tracks(flight.geometry, flight, t_fine)
    spots = home_spots(home, flight.geometry.fleet_size, settings.home_spacing, float(yaw[0]))
    model = settings.model
    costs_time = best(lambda: plan_costs(flight, tracks, taus, spots, model, settings.layer_spacing))
    costs = plan_costs(flight, tracks, taus, spots, model, settings.layer_spacing)
    print(f"Scenario 2: {flight.duration:.0f} s of mission, {len(taus)} grid points, 7 UAVs, home {home.tolist()}")
    print(f"  line tracks              {tracks_time * 1000:8.1f} ms")
    print(f"  energies (line + joins)  {costs_time * 1000:8.1f} ms")
    print(f"{'battery Wh':>11} {'sorties':>8} {'split ms':>9} {'plan_sorties ms':>16} {'total h':>8}")
    for wh in (0.0, 1000.0, 600.0, 400.0, 300.0, 200.0, 180.0):  # 180 Wh: config/mission.yaml's, the demo's
        battery = dataclasses.replace(model, battery_wh=wh)
        try:
            result = plan_sorties(flight, battery, home, settings.home_spacing, settings.layer_spacing)
        except SortieInfeasible as exc:
            print(f"{wh:11.0f}  refused: about {exc.missing_m:.0f} m beyond a battery's reach")
            continue
        dp = best(lambda m=battery: split(costs, m.usable))
        whole = best(lambda m=battery: plan_sorties(flight, m, home, settings.home_spacing, settings.layer_spacing))
        print(
            f"{wh:11.0f} {len(result.sorties):8d} {dp * 1000:9.1f} {whole * 1000:16.1f} {result.total_time / 3600:8.2f}"
        )


def energy_per_sample() -> None:
    model = EnergyModel()
    print("\nEnergyModel.flown per sample")
    for m in (1_000, 10_000, 100_000, 1_000_000):
        t = np.linspace(0.0, m * 0.1, m)
        p = np.column_stack([np.sin(t), np.cos(t), 10.0 + t * 0.01])
        dt = best(lambda t=t, p=p: model.flown(t, p))
        print(f"  {m:9d} samples  {dt * 1e9 / m:7.1f} ns per sample")


if __name__ == "__main__":
    scenario_2()
    energy_per_sample()
