"""The simulated survey cameras (SPEC section 13, photo mode; no rclpy): a frame is taken where
the vehicle is when the trigger says it fell due, not where the plan had it.

The simulator keeps its last steps' poses (``PoseHistory``); a trigger stamped t (the instant
the frame fell due, at or before the simulator's time) takes the frame at the vehicle's pose
interpolated at t between the two steps around it (the newest pose for a stamp beyond it, the
oldest kept for one older than the history).
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: steps of poses kept: a trigger is published in the setpoint tick after it fell due, within a
#: few steps of the simulator's time
HISTORY = 64


class PoseHistory:
    """The fleet's positions and headings at the last ``HISTORY`` steps."""

    def __init__(self, size: int = HISTORY) -> None:
        self._steps: deque[tuple[float, np.ndarray, np.ndarray]] = deque(maxlen=size)

    def record(self, t: float, positions: np.ndarray, yaw: np.ndarray, flying: np.ndarray) -> None:
        """The fleet at step time t (newer than the last recorded; an equal time replaces it);
        ``flying``: the vehicles that have spawned."""
        if self._steps and t <= self._steps[-1][0]:
            self._steps.pop()
        self._steps.append(
            (float(t), np.array(positions, dtype=float), np.array(yaw, dtype=float), np.array(flying, dtype=bool))
        )

    def at(self, agent: int, t: float) -> tuple[np.ndarray, float] | None:
        """Agent's (0-based) position (3,) and heading at time t; None before the first step or
        when the vehicle was not flying then (no frame of a vehicle not in the air)."""
        if not self._steps:
            return None
        times = [s[0] for s in self._steps]
        k = int(np.searchsorted(times, t, side="right"))
        if k == 0 or k == len(times):
            _, p, yaw, flying = self._steps[0 if k == 0 else -1]
            return (p[agent].copy(), float(yaw[agent])) if flying[agent] else None
        (t0, p0, y0, f0), (t1, p1, y1, _) = self._steps[k - 1], self._steps[k]
        if not f0[agent]:
            return None
        w = (t - t0) / (t1 - t0)
        dyaw = float(np.remainder(y1[agent] - y0[agent] + np.pi, 2.0 * np.pi) - np.pi)
        return (1.0 - w) * p0[agent] + w * p1[agent], float(y0[agent] + w * dyaw)
