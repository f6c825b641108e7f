"""Photo mode's frames (SPEC section 13) on the paper's Scenario 2: the time to lay every UAV's
frames, against the time to plan the mission itself, and the monitor's frame ledger (every
frame added, the union, the gaps and the overlaps measured) per frame, in one run.

    python bench/bench_frames.py [--config config/scenario2.yaml] [--repeat 3]

Photo settings: 75 % front and 60 % side overlap, one frame every 2 s (a photogrammetry
survey). Goals (issue 22): <= 1 s to schedule on Scenario 2 (10^4 - 10^5 frames), <= 20 us a frame in
the ledger.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.frames import frame_schedule
from mission_manager.core.planning.plan import plan_mission
from mission_manager.monitor.frames import FrameLedger
from mission_manager.monitor.grid import CameraModel

ROOT = Path(__file__).resolve().parents[1]
PHOTO = {
    "camera.mode": "photo",
    "quality.front_overlap": 0.75,
    "quality.side_overlap": 0.6,
    "camera.trigger_interval": 2.0,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "scenario2.yaml")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    values = {**load_parameters(args.config), **PHOTO}
    start = time.perf_counter()
    plan = plan_mission(mission_config(values))
    planning = time.perf_counter() - start
    best = float("inf")
    for _ in range(args.repeat):
        start = time.perf_counter()
        frames = frame_schedule(plan.flight.geometry, plan.flight)
        best = min(best, time.perf_counter() - start)
    count = sum(e.count for e in frames)
    cam = plan.config.geometry.camera
    # the frames as the monitor gets them: plain floats (from the triggers and poses' messages)
    rows = [(e.agent - 1, e.samples.tolist()) for e in frames]
    start = time.perf_counter()
    ledger = FrameLedger(plan.config.polygon, CameraModel(cam.horizontal_fov, cam.vertical_fov, cam.image_width_px))
    for agent, samples in rows:
        for t, x, y, z, yaw in samples:
            ledger.add(agent, t, x, y, z, yaw)
    summary = ledger.summary()
    gaps = ledger.gaps()
    ledger_time = time.perf_counter() - start
    print(f"{args.config.name}: {plan.flight.geometry.fleet_size} UAVs, {plan.flight.duration / 3600:.2f} h")
    print(f"| frames | schedule (s, best of {args.repeat}) | per frame (us) | plan (s) | schedule / plan |")
    print("|---|---|---|---|---|")
    print(f"| {count} | {best:.3f} | {best / count * 1e6:.1f} | {planning:.3f} | {best / planning:.2f} |")
    print()
    print("| ledger: frames | add + union + summary + gaps (s) | per frame (us) | imaged | front / side min |")
    print("|---|---|---|---|---|")
    fo, so = summary["front_overlap"]["min"], summary["side_overlap"]["min"]
    print(
        f"| {ledger.count} | {ledger_time:.3f} | {ledger_time / ledger.count * 1e6:.1f} | "
        f"{summary['imaged_fraction'] * 100:.3f} % ({len(gaps)} gaps) | {fo:.3f} / {so:.3f} |"
    )


if __name__ == "__main__":
    main()
