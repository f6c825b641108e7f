"""Terrain following (SPEC section 14) on the paper's Scenario 2: planning over a DEM against the
same area flat, reading the DEM, and the per-setpoint cost of the ground, in one run.

    python bench/bench_terrain.py [--config config/scenario2.yaml] [--repeat 3]

The ground: a 3 % tilt, a 60 m ridge 1.5 km wide across the lanes and a 25 m bowl 600 m across,
written as a 10 m GeoTIFF by ``demo.hills.write_dem`` and read back with ``dem.read_dem`` as
the planner reads it. Goals (issue 23): planning over the DEM <= 2x the flat plan; the ground
per setpoint (the distance computer's tick: ``formation.terrain.on_terrain``) small against
the tick itself.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from mission_manager.core.execution.reference import formation_offsets
from mission_manager.core.formation.terrain import on_terrain
from mission_manager.core.mission.terrain import GridTerrain, Landform
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission
from mission_manager.dem import read_dem, terrain_reach
from mission_manager.demo.hills import SITE, write_dem

ROOT = Path(__file__).resolve().parents[1]
GROUND = Landform(
    slope=(0.02, 0.02),
    ridge=60.0,
    ridge_axis=0.0,
    ridge_at=3000.0,
    ridge_width=1500.0,
    bowl=25.0,
    bowl_at=(1500.0, 3000.0),
    bowl_radius=300.0,
)


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "scenario2.yaml")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    cfg = mission_config(load_parameters(args.config))
    poly = cfg.geometry.polygon
    with tempfile.TemporaryDirectory() as tmp:
        centre = 0.5 * (poly.min(axis=0) + poly.max(axis=0))
        half = float(np.max(poly.max(axis=0) - poly.min(axis=0))) / 2 + terrain_reach(cfg.swath) + 200.0
        shifted = replace(GROUND, bowl_at=tuple(centre - [1500.0, 0.0]), ridge_at=float(centre[0]))
        path = write_dem(Path(tmp) / "s2.tif", SITE, shifted, half_extent=half, pixel=10.0)
        # the DEM is written about the site; the area is placed about it too (its centre on the origin)
        area = poly - centre
        cfg = replace(cfg, geometry=replace(cfg.geometry, polygon=area))
        read_s = best(lambda: read_dem(path, SITE, area, terrain_reach(cfg.swath)), args.repeat)
        ground = GridTerrain.of(read_dem(path, SITE, area, terrain_reach(cfg.swath)))
    over = replace(cfg, geometry=replace(cfg.geometry, terrain=ground))
    flat_s = best(lambda: plan_mission(cfg), args.repeat)
    terrain_s = best(lambda: plan_mission(over), args.repeat)
    plan_flat, plan_over = plan_mission(cfg), plan_mission(over)
    n = cfg.fleet_size
    lengths = np.full(n, cfg.surveillance_length)
    off = formation_offsets(plan_over.flight, 100.0, lengths, np.zeros(n, dtype=bool), 0)
    flat_geo = replace(plan_over.flight.geometry, terrain=cfg.geometry.terrain)
    flat_flight = replace(plan_over.flight, geometry=flat_geo)
    tick_flat = (
        best(
            lambda: [formation_offsets(flat_flight, 100.0, lengths, np.zeros(n, bool), 0) for _ in range(200)],
            args.repeat,
        )
        / 200
    )
    ground_tick = (
        best(lambda: [on_terrain(off, ground, plan_over.flight.geometry.line) for _ in range(200)], args.repeat) / 200
    )
    pts = np.random.default_rng(0).uniform(area.min(axis=0), area.max(axis=0), (100_000, 2))
    per_point = best(lambda: ground.height(pts), args.repeat) / len(pts)
    slow = plan_over.trajectory.ground_slowdowns
    shape = ground.heights.shape
    print(
        f"area: {args.config.name}, {n} UAVs, L = {cfg.swath:.0f} m; DEM {shape[1]} x {shape[0]} at {ground.step:g} m"
    )
    print(f"read the DEM (GeoTIFF -> map grid)   {read_s:.3f} s")
    print(f"plan, flat                          {flat_s:.3f} s  ({plan_flat.flight.duration / 3600:.2f} h of flight)")
    print(
        f"plan, over the DEM                  {terrain_s:.3f} s  ({plan_over.flight.duration / 3600:.2f} h of flight, "
        f"{len(slow)} stretches slowed, down to {min((w.speed for w in slow), default=float('nan')):.2f} m/s)"
    )
    print(f"ratio                               {terrain_s / flat_s:.2f}x  (goal <= 2x)")
    print(f"tick: the line's offsets            {tick_flat * 1e6:.1f} us, the ground on top {ground_tick * 1e6:.1f} us")
    print(f"ground height per point             {per_point * 1e9:.1f} ns (100 000 points at once)")


if __name__ == "__main__":
    main()
