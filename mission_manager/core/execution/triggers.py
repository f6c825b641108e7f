"""Which planned frames fall due as the mission clock runs (SPEC section 13, photo mode).

The setpoint owner (distance_computer) asks, every tick, which of each UAV's frames have a
planned mission time in (tau of the last tick it ran, tau now]: each is triggered once, in the
tick that passes it. The clock runs the mission from the goal on (executing, pausing, and the
tick that finds it complete, returning home or aborted, whose tau the line flew to); before
the goal and while joining it is not the mission's, and nothing is due. The first tick of a
stream that starts mid-mission (a restarted node) triggers nothing already passed: a frame is
never taken twice or late in a burst.

An inspection in photo mode lays a stretch of every UAV's frames anew (``slowdown.as_flown``):
the cursor follows the schedule as flown, so a frame's sequence is its index there, and a laid
frame's position is the formation's at its time rather than the plan's.
"""

from __future__ import annotations

import math

import numpy as np

from .slowdown import as_flown
from .snapshot import SlowDown


class FrameCursor:
    """The frames of one plan, per UAV (their mission times, ascending), and where the clock
    was at the last tick. Made when the plan arrives, before its frames are laid (a worker
    lays them): until ``lay`` gives them, a running clock is not followed, so the frames it
    passes meanwhile fall due at the first tick after (the mission may start the moment the
    plan arrives)."""

    def __init__(self, times: list[np.ndarray] | None = None) -> None:
        self.times: list[np.ndarray] | None = None
        self.last: float | None = None  # tau of the last tick; None before the first
        if times is not None:
            self.lay(times)

    def lay(self, times: list[np.ndarray]) -> None:
        self.times = [np.asarray(t, dtype=float) for t in times]

    def advance(self, tau: float, running: bool) -> list[np.ndarray]:
        """Per UAV, the indices of the frames due in this tick (empty arrays when none);
        ``running``: tau is the mission's (see the module)."""
        empty = [np.zeros(0, dtype=int) for _ in self.times or ()]
        if not running:
            if self.last is None:
                # before the goal: a frame exactly at the tau it starts from is due at its first tick
                self.last = math.nextafter(tau, -math.inf)
            return empty
        if self.last is None:
            self.last = tau  # the first tick of a stream met mid-mission: nothing already passed
            return empty
        if self.times is None or tau <= self.last:
            return empty  # the frames not laid yet (they will be due then), or tau stood still
        last, self.last = self.last, tau
        out = []
        for t in self.times:
            lo, hi = np.searchsorted(t, [last, tau], side="right")
            out.append(np.arange(lo, hi))
        return out


class FlownFrames:
    """A cursor over the frames as flown: the plan's times (per UAV) with the slow-downs of the
    mission state applied; ``planned[i][k]`` is frame k's index in the plan's schedule, -1 for a
    frame a slow-down laid."""

    def __init__(self, trigger_interval: float) -> None:
        self.trigger_interval = trigger_interval
        self.cursor = FrameCursor()
        self.plan_times: list[np.ndarray] | None = None
        self.slowdowns: tuple[SlowDown, ...] = ()
        self.planned: list[np.ndarray] = []

    def lay(self, times: list[np.ndarray]) -> None:
        self.plan_times = [np.asarray(t, dtype=float) for t in times]
        self._apply()

    def follow(self, slowdowns: tuple[SlowDown, ...]) -> None:
        """Take the mission state's slow-downs (a new one re-lays the schedule from the plan)."""
        if slowdowns != self.slowdowns:
            self.slowdowns = slowdowns
            self._apply()

    def _apply(self) -> None:
        if self.plan_times is None:
            return
        flown = [as_flown(t, self.slowdowns, self.trigger_interval) for t in self.plan_times]
        self.planned = [p for _, p in flown]
        self.cursor.lay([t for t, _ in flown])

    def time(self, agent: int, k: int) -> float:
        return float(self.cursor.times[agent][k])
