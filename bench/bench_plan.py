"""Planning-core benchmark: coverage, QP assembly, constrained solve, unconstrained reference,
dense check, for real coverage paths of 10^2 .. 10^5 waypoints.

Columns: `qp solve` is the constrained solve (unconstrained banded solve, cuts, dual/primal QP
rounds) without the cut loop's own dense checks, which are `loop chk`; `uncon.ref` is the
unconstrained minimum-jerk spline through every waypoint (one banded solve, no merge); `check`
is the final dense post-check; `total` is coverage planning plus the whole trajectory
optimisation.

    python bench/bench_plan.py [--sizes 100 1000 10000 100000] [--repeat 3]

The same polygon and swath as config/mission.yaml; the waypoint spacing is chosen so the path
has about M waypoints. Every figure is the best of --repeat runs in this process, and the
ratios are taken between figures of the same run. Peak memory is traced by tracemalloc over
one full plan.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
import tracemalloc
from pathlib import Path

import numpy as np
from reference import unconstrained_reference

from mission_manager.core.coverage.lanes import plan_coverage
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.trajectory.optimiser import optimise_trajectory

CONFIG = Path(__file__).resolve().parents[1] / "config" / "mission.yaml"


def best(fn, repeat: int):
    out, t_best = None, math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t0)
    return out, t_best


def run(size: int, merge: bool, repeat: int) -> dict[str, float]:
    cfg = mission_config(load_parameters(CONFIG))
    settings = dataclasses.replace(cfg.trajectory, merge_collinear=merge)
    probe = plan_coverage(cfg.polygon, cfg.swath, 1000.0)
    spacing = probe.path_length / size
    coverage, t_cov = best(lambda: plan_coverage(cfg.polygon, cfg.swath, spacing), repeat)
    traj, t_traj = best(lambda: optimise_trajectory(coverage, settings), repeat)
    (_, _), t_ref = best(lambda: unconstrained_reference(coverage, settings), repeat)
    tracemalloc.start()
    optimise_trajectory(plan_coverage(cfg.polygon, cfg.swath, spacing), settings)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    tm = traj.timings
    return {
        "M": len(coverage.waypoints),
        "segments": len(traj.polynomial.durations),
        "coverage": t_cov,
        "assembly": tm["assembly"],
        "solve": tm["solve"] - tm.get("loop_checks", 0.0),
        "loop_checks": tm.get("loop_checks", 0.0),
        "reference": t_ref,
        "check": tm["check"],
        "total": t_cov + t_traj,
        "cuts": traj.cuts,
        "rounds": traj.cut_rounds,
        "stretch": traj.stretch_rounds,
        "vmax": traj.max_speed,
        "amax": traj.max_acceleration,
        "peak_mb": peak / 2**20,
    }


def table(rows: list[dict[str, float]], title: str) -> None:
    print(f"\n{title}")
    head = (
        f"{'M':>7} {'segs':>6} {'coverage':>9} {'assembly':>9} {'qp solve':>8} {'loop chk':>8} {'uncon.ref':>9} {'check':>8} "
        f"{'total':>8} {'qp/ref':>9} {'(qp+asm)/ref':>15} {'cuts':>5} {'rnds':>4} {'str':>3} "
        f"{'vmax':>6} {'amax':>5} {'peakMB':>7}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['M']:>7d} {r['segments']:>6d} {r['coverage']:>9.4f} {r['assembly']:>9.4f} {r['solve']:>8.4f} {r['loop_checks']:>8.4f} "
            f"{r['reference']:>9.4f} {r['check']:>8.4f} {r['total']:>8.4f} {r['solve'] / r['reference']:>9.2f} "
            f"{(r['solve'] + r['assembly']) / r['reference']:>15.2f} {r['cuts']:>5d} {r['rounds']:>4d} "
            f"{r['stretch']:>3d} {r['vmax']:>6.2f} {r['amax']:>5.2f} {r['peak_mb']:>7.1f}"
        )
    if len(rows) >= 2:
        m = np.log([r["M"] for r in rows])
        for key in ("total", "reference"):
            slope = np.polyfit(m, np.log([r[key] for r in rows]), 1)[0]
            print(f"log-log slope of {key} vs M: {slope:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000, 100000])
    parser.add_argument("--paper-sizes", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    table([run(m, True, args.repeat) for m in args.sizes], "merge_collinear = true (default): times in s")
    table(
        [run(m, False, args.repeat) for m in args.paper_sizes],
        "merge_collinear = false (a segment per waypoint, as in the paper): times in s",
    )


if __name__ == "__main__":
    main()
