"""Coverage ledger and re-fly benchmarks (SPEC section 9); ratios within one run.

    python bench/bench_ledger.py

1. The ledger (exact polygons) against the raster monitor on the same poses: the ideal
   surveillance flight of config/mission.yaml (7 UAVs, 2.5 h) sampled every second, as the
   simulator reports it; per-pose cost of each and the cost of one gaps() call at the end.
2. Re-fly planning time against the number of gaps (exact order up to 8, greedy beyond), with
   the plan's transit against file order.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mission_manager.core.coverage.lanes import sweep_frame
from mission_manager.core.coverage.order import transit
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission
from mission_manager.core.planning.refly import gap_lanes, order_gaps, plan_refly
from mission_manager.monitor.grid import CameraModel, CoverageGrid
from mission_manager.monitor.ledger import CoverageLedger

ROOT = Path(__file__).resolve().parents[1]


def ledger_vs_grid() -> None:
    values = load_parameters(ROOT / "config" / "mission.yaml")
    cfg = mission_config(values)
    plan = plan_mission(cfg, sample_dt=1.0)
    cam = CameraModel(cfg.camera.horizontal_fov, cfg.camera.vertical_fov, cfg.camera.image_width_px)
    poses = [(a.id - 1, s) for a in plan.agents for s in a.samples]
    poses.sort(key=lambda p: p[1][0])
    rows = []
    for name, make in (
        ("raster (grid)", lambda: CoverageGrid(cfg.polygon, cam)),
        ("ledger (shapely)", lambda: CoverageLedger(cfg.polygon, cam, 0.05, 1.0, 0.2)),
    ):
        obj = make()
        t0 = time.perf_counter()
        for agent, (_, x, y, z, yaw) in poses:
            obj.add(agent, x, y, z, yaw)
        t1 = time.perf_counter()
        if isinstance(obj, CoverageLedger):
            gaps = obj.gaps()
            summary = obj.summary()
            extra = f"gaps() {1000 * (time.perf_counter() - t1):.0f} ms, {len(gaps)} gaps, imaged {summary['imaged_fraction'] * 100:.3f} %"
        else:
            extra = f"imaged {obj.summary(1.0)['imaged_fraction'] * 100:.3f} %"
        rows.append((name, (t1 - t0) / len(poses) * 1e6, extra))
    print(f"{len(poses)} poses ({len(plan.agents)} UAVs, {plan.flight.duration:.0f} s at 1 Hz)")
    print("| monitor | per pose (us) | ratio to raster | at the end |")
    print("|---|---|---|---|")
    for name, us, extra in rows:
        print(f"| {name} | {us:.1f} | {us / rows[0][1]:.2f} | {extra} |")


def refly_scaling() -> None:
    values = load_parameters(ROOT / "config" / "dropout.yaml")
    cfg = mission_config(values)
    frame = sweep_frame(cfg.polygon)
    rng = np.random.default_rng(0)
    print("\n| gaps | order | plan_refly (ms) | order_gaps (ms) | transit (m) | file order (m) |")
    print("|---|---|---|---|---|---|")
    for k in (1, 2, 4, 8, 12, 24):
        rings = []
        for _ in range(k):
            x, y = rng.uniform(100, 2700), rng.uniform(50, 1100)
            rings.append(np.array([[x, y], [x + 150, y], [x + 150, y + 40], [x, y + 40]]))
        lanes = [gap_lanes(r, frame, 40.0) for r in rings]
        t0 = time.perf_counter()
        order = order_gaps(lanes)
        t1 = time.perf_counter()
        plan_refly(values, rings)
        t2 = time.perf_counter()
        print(
            f"| {k} | {'exact' if k <= 8 else 'greedy'} | {1000 * (t2 - t1):.0f} | {1000 * (t1 - t0):.1f} | "
            f"{transit(order, lanes):.0f} | {transit([(i, False) for i in range(k)], lanes):.0f} |"
        )


if __name__ == "__main__":
    ledger_vs_grid()
    refly_scaling()
