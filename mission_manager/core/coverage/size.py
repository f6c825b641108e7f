"""The size of a coverage plan before it is built, and the bound it must stay within.

A plan's memory and time grow with its waypoints and its lanes (every lane adds turns, so
trajectory segments, to the optimiser's banded QP), never with the area as such. A 1000 km
square at L = 200 m would be 5 000 lanes of 45 000 waypoints each: built, that is gigabytes
before the first check. So the planner estimates the plan from the area's geometry alone (its
extent across the lanes and its area, O(vertices)) and refuses, with the numbers, what would
exceed ``MAX_WAYPOINTS`` or ``MAX_LANES``.

Measured on this project's planner (``mission-plan``, `bench/bench_plan.py` style runs): 45 480
waypoints on 60 lanes 160 MB and 1.4 s; 25 250 on 250 lanes 300 MB and 3.1 s; so at the bounds
about 1 GB and a few tens of seconds. The default mission (2.5 h of flight) has 2 030 waypoints
on 13 lanes: the bounds are some 50 times it (over 100 hours of flight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import PlanTooLarge
from .lanes import SweepFrame

MAX_WAYPOINTS = 100_000  # waypoints of one plan
MAX_LANES = 1_000  # lanes of one plan


@dataclass(frozen=True)
class CoverageSize:
    """An estimate of a plan's size (within a few per cent of the built plan's for the scenarios of config/)."""

    lanes: int
    waypoints: int


def _area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def coverage_size(
    polygon: np.ndarray, holes: list[np.ndarray], swath: float, spacing: float, frame: SweepFrame
) -> CoverageSize:
    """The plan's size in ``frame``: one lane per ``swath`` of the area's extent across track,
    each piece of a lane cut every ``spacing`` (the area over swath x spacing) plus a station at
    both ends of every piece (a hole may split each lane it crosses in two)."""
    poly = np.asarray(polygon, dtype=float)
    across = (poly - frame.origin) @ frame.across
    lanes = math.floor((float(across.max()) - float(across.min())) / swath) + 1
    inner = sum(_area(np.asarray(h, dtype=float)) for h in holes)
    area = max(_area(poly) - inner, 0.0)
    pieces = lanes * (1 + len(holes))
    return CoverageSize(lanes, math.ceil(area / (swath * spacing)) + 2 * pieces)


def check_size(size: CoverageSize, swath: float, spacing: float) -> None:
    """Refuse (PlanTooLarge, with the numbers and what to change) a plan above the bounds."""
    if size.waypoints <= MAX_WAYPOINTS and size.lanes <= MAX_LANES:
        return
    raise PlanTooLarge(
        f"the area needs about {size.waypoints:,} waypoints on {size.lanes:,} lanes (L = {swath:g} m, waypoint "
        f"spacing {spacing:g} m): more than one plan may hold ({MAX_WAYPOINTS:,} waypoints, {MAX_LANES:,} lanes, "
        "about 1 GB to plan); split the area into missions, or raise quality.coverage_length or "
        "grid.waypoint_spacing"
    )
