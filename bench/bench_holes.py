"""Holes and the sweep (SPEC section 11): planning time and flight against the polygon without
holes and against longest_edge, on several polygons; ratios within one run.

    python bench/bench_holes.py

For each polygon (5 UAVs, L = 300 m, the dropout field's camera and limits): no holes, one
tilted no-fly hole, and that hole with a no-care lake on the border (the polygon beyond 85 % of
its width), and a corridor narrower than the line between two no-fly blocks (flown by a fitted
line: its L in the last column); each with coverage.sweep longest_edge and best. Planning time is the offline
pipeline's (coverage + trajectory, and for best its candidate search), median of 3; flight is
the optimised trajectory's duration and length.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission

ROOT = Path(__file__).resolve().parents[1]

POLYGONS = {
    "rectangle 3.0 x 1.2 km": [0.0, 0.0, 3000.0, 0.0, 3000.0, 1200.0, 0.0, 1200.0],
    "parallelogram": [0.0, 0.0, 2600.0, 0.0, 3200.0, 1500.0, 600.0, 1500.0],
    "irregular quad": [0.0, 0.0, 2800.0, 400.0, 2200.0, 1800.0, 200.0, 1400.0],
}


def holes_for(poly: list[float]) -> dict[str, dict]:
    """Holes placed at fixed fractions of the polygon's bounding box."""
    xy = np.reshape(poly, (-1, 2))
    lo, hi = xy.min(axis=0), xy.max(axis=0)

    def at(fx: float, fy: float) -> np.ndarray:
        return lo + np.array([fx, fy]) * (hi - lo)

    c = at(0.4, 0.5)
    building = [c + d for d in ([-200, -150], [200, -100], [100, 250], [-150, 150])]
    # A lake on the border: the polygon's part beyond 85 % of its width (it touches the edge).
    from shapely.geometry import Polygon, box

    part = Polygon(xy).intersection(box(*at(0.85, -1.0), *at(2.0, 2.0)))
    lake = [np.asarray(part.exterior.coords)[:-1]]
    flat = lambda rings: [float(v) for r in rings for p in r for v in p]  # noqa: E731
    # A corridor across the lanes narrower than the line (its cameras span 240 m at L = 300 m):
    # two blocks 120 m apart, flown by a line fitted to the corridor's cell (core/respace.py).
    gap, depth = 120.0, 0.2 * (hi - lo)[1]
    x0, x1 = at(0.3, 0.0)[0], at(0.6, 0.0)[0]
    mid = at(0.0, 0.5)[1]
    south = [[x0, mid - gap / 2 - depth], [x1, mid - gap / 2 - depth], [x1, mid - gap / 2], [x0, mid - gap / 2]]
    north = [[x0, mid + gap / 2], [x1, mid + gap / 2], [x1, mid + gap / 2 + depth], [x0, mid + gap / 2 + depth]]
    return {
        "no holes": {},
        "corridor (2 no-fly)": {"area.holes": flat([south, north]), "area.hole_vertex_counts": [4, 4]},
        "1 no-fly": {"area.holes": flat([building]), "area.hole_vertex_counts": [4]},
        "no-fly + no-care": {
            "area.holes": flat([building, *lake]),
            "area.hole_vertex_counts": [4, len(lake[0])],
            "area.hole_kinds": ["no_fly", "no_care"],
        },
    }


def main() -> None:
    base = load_parameters(ROOT / "config" / "dropout.yaml")
    base = {k: v for k, v in base.items() if not k.startswith("demo.")}
    print(
        "| polygon | holes | sweep | plan time | flight | flown length | cells / fill lanes | vs no holes | best gains "
        "| unimaged outside the band | fitted L | lane directions / turns |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, poly in POLYGONS.items():
        free = None
        for holes, extra in holes_for(poly).items():
            longest = None
            for sweep in ("longest_edge", "best"):
                values = {**base, "area.polygon": poly, "coverage.sweep": sweep, **extra}
                times, plan = [], None
                for _ in range(3):
                    t0 = time.perf_counter()
                    plan = plan_mission(mission_config(values))
                    times.append(time.perf_counter() - t0)
                dur, length = plan.trajectory.duration, plan.trajectory.length
                cells = plan.area.cells
                shape = f"{cells.layout} {len(cells.cells)} / {cells.fill_lanes}" if cells else "-"
                if sweep == "longest_edge":
                    longest = dur
                    if holes == "no holes":
                        free = dur
                vs_free = f"{dur / free:.2f}x" if free else "-"
                gain = f"{(1.0 - dur / longest) * 100:.1f} %" if sweep == "best" else "-"
                fitted = sorted({round(v, 1) for v in plan.coverage.lane_swaths if v != plan.config.geometry.swath})
                left = f"{cells.residual.area:.0f} m²" if cells else "-"
                cov = plan.coverage
                dirs = f"{', '.join(f'{v:g}°' for v in cov.lane_directions)} / {cov.turns}"
                print(
                    f"| {name} | {holes} | {sweep} | {statistics.median(times):.2f} s | {dur:.0f} s | "
                    f"{length / 1000:.2f} km | {shape} | {vs_free} | {gain} | {left} | "
                    f"{', '.join(f'{v:g} m' for v in fitted) or '-'} | {dirs} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
