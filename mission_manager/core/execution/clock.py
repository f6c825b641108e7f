"""The mission clock tau(t): mission time as a function of the node clock (SPEC section 8).

The leader reference is sigma(tau) with tau in [0, T]; tau advances at a rate r in [0, 1]. A
pause, an abort or a resume ramps r linearly, so one ``MissionClock`` segment (start time,
tau and r there, the target rate and the ramp's duration) gives tau at any time exactly: a
consumer of mission/state extrapolates with it between messages, also during a ramp.

Ramps respect the leader's acceleration limit: with p(t) = sigma(tau(t)),
p'' = sigma''(tau) r^2 + sigma'(tau) r', so ``plan_ramp`` picks the shortest ramp (and, from a
steady rate, the shortest delay before it) whose dense check of ||p''|| stays within a_max.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Derivatives of the reference at mission times: tau (k,) -> velocity (k, d), acceleration (k, d).
Derivatives = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class MissionClock:
    """tau(t) on one segment: from ``start`` (node time) the rate ramps linearly from
    ``rate_from`` to ``rate_to`` over ``ramp`` seconds, then stays; tau is clamped to
    [0, ``limit``]. Before ``start`` the rate is ``rate_from`` (so a segment may start later
    than it is announced). r in [0, 1], so tau never runs backwards."""

    start: float
    mission_time: float
    rate_from: float = 0.0
    rate_to: float = 0.0
    ramp: float = 0.0
    limit: float = math.inf

    def __post_init__(self) -> None:
        for name in ("rate_from", "rate_to"):
            value = getattr(self, name)
            if not (0.0 <= value <= 1.0):
                raise ValueError(f"clock {name} = {value}: must be in [0, 1]")
        if not (self.ramp >= 0.0 and math.isfinite(self.ramp)):
            raise ValueError(f"clock ramp = {self.ramp}: must be finite and >= 0")

    @classmethod
    def hold(cls, now: float, mission_time: float, limit: float = math.inf) -> MissionClock:
        """Stopped at ``mission_time``."""
        return cls(now, float(min(max(mission_time, 0.0), limit)), 0.0, 0.0, 0.0, limit)

    def _raw(self, t: float | np.ndarray) -> np.ndarray | float:
        if isinstance(t, (float, int)):  # one instant (every tick): plain floats, the same bits
            return self._raw_one(float(t))
        s = np.asarray(t, dtype=float) - self.start
        r0, r1, d = self.rate_from, self.rate_to, self.ramp
        if d <= 0.0:
            return self.mission_time + np.where(s < 0.0, r0 * s, r1 * s)
        inside = np.clip(s, 0.0, d)
        value = r0 * inside + (r1 - r0) * inside * inside / (2.0 * d)
        return self.mission_time + np.where(s < 0.0, r0 * s, value + r1 * np.maximum(s - d, 0.0))

    def _raw_one(self, t: float) -> float:
        """``_raw`` of one instant, the same operations in the same order on plain floats."""
        s = t - self.start
        r0, r1, d = self.rate_from, self.rate_to, self.ramp
        if d <= 0.0:
            return self.mission_time + (r0 * s if s < 0.0 else r1 * s)
        if s < 0.0:
            return self.mission_time + r0 * s
        inside = min(s, d)
        value = r0 * inside + (r1 - r0) * inside * inside / (2.0 * d)
        return self.mission_time + (value + r1 * max(s - d, 0.0))

    def tau(self, t: float | np.ndarray) -> float | np.ndarray:
        """Mission time at node time(s) t."""
        if isinstance(t, (float, int)):
            return min(max(self._raw_one(float(t)), 0.0), self.limit)
        out = np.clip(self._raw(t), 0.0, self.limit)
        return float(out) if np.ndim(out) == 0 else out

    def rate(self, t: float | np.ndarray) -> float | np.ndarray:
        """d tau / dt at node time(s) t (0 once tau has reached the limit)."""
        if isinstance(t, (float, int)):
            s = float(t) - self.start
            if self.ramp > 0.0:
                r = self.rate_from + (self.rate_to - self.rate_from) * min(max(s / self.ramp, 0.0), 1.0)
            else:
                r = self.rate_from if s < 0.0 else self.rate_to
            return 0.0 if self._raw_one(float(t)) >= self.limit else r
        s = np.asarray(t, dtype=float) - self.start
        if self.ramp > 0.0:
            r = self.rate_from + (self.rate_to - self.rate_from) * np.clip(s / self.ramp, 0.0, 1.0)
        else:
            r = np.where(s < 0.0, self.rate_from, self.rate_to)
        r = np.where(self._raw(t) >= self.limit, 0.0, r)
        return float(r) if np.ndim(r) == 0 else r

    def rate_slope(self, t: float) -> float:
        """d r / dt at node time t."""
        s = t - self.start
        return (self.rate_to - self.rate_from) / self.ramp if self.ramp > 0.0 and 0.0 <= s < self.ramp else 0.0

    @property
    def ramp_end(self) -> float:
        """Node time at which the rate reaches ``rate_to``."""
        return self.start + self.ramp

    def time_of(self, mission_time: float) -> float:
        """First node time at which tau reaches ``mission_time`` (inf if it never does)."""
        target = mission_time - self.mission_time
        if target <= 0.0:
            return self.start if self.rate_from == 0.0 else self.start + target / self.rate_from
        r0, r1, d = self.rate_from, self.rate_to, self.ramp
        in_ramp = d * (r0 + r1) / 2.0
        if d > 0.0 and target <= in_ramp:
            a = (r1 - r0) / (2.0 * d)
            if abs(a) < 1e-15:
                return self.start + target / r0
            disc = max(r0 * r0 + 4.0 * a * target, 0.0)
            return self.start + (-r0 + math.sqrt(disc)) / (2.0 * a)
        if r1 <= 0.0:
            return math.inf
        return self.start + d + (target - (in_ramp if d > 0.0 else 0.0)) / r1

    def ramped(self, now: float, target: float, duration: float, delay: float = 0.0) -> MissionClock:
        """A new segment: from the state at ``now`` (steady for ``delay`` seconds) ramp to
        ``target`` over ``duration`` seconds."""
        start = now + delay
        return MissionClock(
            start, float(self._raw(start)), float(self.rate(now)), float(target), float(duration), self.limit
        )


def ramp_acceleration(
    derivatives: Derivatives, tau0: float, rate_from: float, rate_to: float, duration: float, limit: float
) -> float:
    """Largest ||sigma''(tau) r^2 + sigma'(tau) r'|| over a linear rate ramp (dense check,
    samples at most 20 ms apart), the leader acceleration the ramp produces."""
    clock = MissionClock(0.0, tau0, rate_from, rate_to, duration, limit)
    n = max(65, math.ceil(duration / 0.02) + 1)
    t = np.linspace(0.0, duration, n)
    tau = np.asarray(clock.tau(t))
    r = np.asarray(clock.rate(t))
    slope = (rate_to - rate_from) / duration if duration > 0.0 else 0.0
    vel, acc = derivatives(tau)
    total = acc * (r * r)[:, None] + vel * slope
    return float(np.linalg.norm(total, axis=1).max())


def plan_ramp(
    derivatives: Derivatives,
    tau0: float,
    rate_from: float,
    rate_to: float,
    max_acceleration: float,
    limit: float,
    steady: bool = True,
) -> tuple[float, float, float]:
    """(delay, duration, peak acceleration) of the shortest linear ramp of r from ``rate_from``
    to ``rate_to`` starting at mission time ``tau0`` whose leader acceleration stays within
    ``max_acceleration``. From a ``steady`` rate the ramp may start after a delay (e.g. to leave
    a turn flown at the acceleration limit); mid-ramp it starts at once. When no tried ramp
    meets the bound (a turn at the limit all along), the one with the smallest peak is returned
    and its peak reported."""
    if abs(rate_to - rate_from) < 1e-12:
        return 0.0, 0.0, 0.0
    speed = float(np.linalg.norm(derivatives(np.array([tau0]))[0], axis=1).max())
    base = max(abs(rate_to - rate_from) * speed / max_acceleration, 0.2)
    best = (math.inf, 0.0, 0.0)
    delays = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0) if steady else (0.0,)
    for delay in delays:
        tau_start = min(limit, tau0 + rate_from * delay)
        duration = base
        for _ in range(20):
            peak = ramp_acceleration(derivatives, tau_start, rate_from, rate_to, duration, limit)
            if peak <= max_acceleration * (1.0 + 1e-6):
                return delay, duration, peak
            if peak < best[0]:
                best = (peak, delay, duration)
            duration *= 1.35
    return best[1], best[2], best[0]
