"""Which planned frames fall due as the mission clock runs (SPEC section 13, photo mode).

The setpoint owner (distance_computer) asks, every tick, which of each UAV's frames have a
planned mission time in (tau of the last tick, tau now]: each is triggered once, in the tick
that passes it. Only while the mission executes; before it, paused (tau stands still) or
holding, nothing is due, and the first tick of a stream that starts mid-mission (a restarted
node) triggers nothing already passed: a frame is never taken twice or late in a burst.
"""

from __future__ import annotations

import math

import numpy as np


class FrameCursor:
    """The frames of one plan, per UAV (their mission times, ascending), and where the clock
    was at the last tick."""

    def __init__(self, times: list[np.ndarray]) -> None:
        self.times = [np.asarray(t, dtype=float) for t in times]
        self.last: float | None = None  # tau of the last tick; None before the first

    def advance(self, tau: float, executing: bool) -> list[np.ndarray]:
        """Per UAV, the indices of the frames due in this tick (empty arrays when none)."""
        empty = [np.zeros(0, dtype=int) for _ in self.times]
        if not executing:
            # a frame exactly at the tau the mission starts from is due at its first tick
            self.last = math.nextafter(tau, -math.inf)
            return empty
        last, self.last = self.last, tau
        if last is None or tau <= last:
            return empty  # the first tick of a stream met mid-mission, or tau stood still
        out = []
        for t in self.times:
            lo, hi = np.searchsorted(t, [last, tau], side="right")
            out.append(np.arange(lo, hi))
        return out
