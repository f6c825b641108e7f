"""The setpoint law's tick on a new plan: the first tick against the steady ones.

The distance computer evaluates one instant of the leader's polynomial per tick. Its first tick
on a new plan must cost about what every other tick costs: a cache built over the whole plan
at that moment (once, the coefficients as nested lists: 0.3 s at 18 000 segments) holds the
setpoint stream for that long, beyond the supervisor's stream timeout on a loaded machine.

    python bench/bench_tick.py [--sizes 1000 18000 100000] [--repeat 5]

Per size: the first scalar evaluation of a fresh PiecewisePolynomial (degree 7, 4 axes), the
median of the next 1000, and their ratio (the figure to watch: near 1, never thousands).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from mission_manager.core.trajectory.polynomial import PiecewisePolynomial


def measure(m: int, repeat: int) -> tuple[float, float]:
    """(best first-tick time, median steady-tick time) [s] over ``repeat`` fresh plans of m segments."""
    rng = np.random.default_rng(m)
    durations = rng.uniform(0.5, 2.0, m)
    coefficients = rng.normal(size=(m, 8, 4))
    firsts, steady = [], []
    for _ in range(repeat):
        poly = PiecewisePolynomial(durations.copy(), coefficients.copy())
        t = 0.37 * float(durations.sum())
        start = time.perf_counter()
        poly.evaluate(t)
        firsts.append(time.perf_counter() - start)
        for k in range(1000):
            start = time.perf_counter()
            poly.evaluate(t + 0.05 * k)
            steady.append(time.perf_counter() - start)
    return min(firsts), statistics.median(steady)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 18000, 100000])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print("| segments | first tick (us) | steady tick (us) | first / steady |")
    print("|---|---|---|---|")
    for m in args.sizes:
        first, steady = measure(m, args.repeat)
        print(f"| {m} | {first * 1e6:.0f} | {steady * 1e6:.1f} | {first / steady:.1f} |")


if __name__ == "__main__":
    main()
