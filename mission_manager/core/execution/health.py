"""Vehicle health from the pose stream (SPEC section 9): OK, LAGGING or LOST per UAV.

The supervisor feeds every received ``uav_<i>/pose`` with the node-clock time it arrived and its
stamp, and at its own rate measures each agent's distance to where the formation law had it at
that stamp (so delivery latency is not tracking error); ``classify`` then says, per agent, what
the mission may rely on:

    LOST     no pose for ``pose_timeout`` (counted from the first pose of any agent for an
             agent that never reported), or the tracking error above ``max_tracking_error``
             for ``error_timeout`` without a break;
    LAGGING  the error is above ``max_tracking_error`` but not for long enough yet, or the
             last pose is older than half ``pose_timeout``;
    OK       otherwise.

LOST is a verdict of the supervisor, not of the stream: an agent classified OK again after
LOST is *recovered*, and the supervisor decides when it rejoins (``supervisor``). Arrival time
rather than the pose's stamp measures age, so a bridge whose clock is off by seconds is not
declared lost. Before the first pose of any agent the fleet is open loop: every agent OK.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ...parameters import default

MAX_DELAY = 60.0  # [s] a pose stamped longer ago than this is judged at its arrival time
GROUP = 0.05  # [s] poses this close in time are checked against one evaluation of the law (0.5 m at 10 m/s)


class Health(IntEnum):
    """Values shared with formation_msgs MissionState.HEALTH_*."""

    OK = 0
    LAGGING = 1
    LOST = 2


@dataclass(frozen=True)
class HealthSettings:
    """fleet.pose_timeout, fleet.max_tracking_error, fleet.error_timeout (SPEC section 9)."""

    pose_timeout: float = default("fleet.pose_timeout")
    max_tracking_error: float = default("fleet.max_tracking_error")
    error_timeout: float = default("fleet.error_timeout")


@dataclass(frozen=True)
class FleetHealth:
    """One classification of the whole fleet."""

    health: np.ndarray  # (N,) Health values
    reasons: tuple[str, ...]  # per agent, "" when OK
    closed_loop: bool  # at least one pose has been received

    def lost(self) -> np.ndarray:
        return self.health == Health.LOST

    def ok(self) -> np.ndarray:
        return self.health == Health.OK


@dataclass
class HealthMonitor:
    """Pose arrivals and tracking errors of N agents; classifies on demand."""

    size: int
    settings: HealthSettings = field(default_factory=HealthSettings)

    def __post_init__(self) -> None:
        self.arrival = np.full(self.size, -math.inf)  # node time of the last pose
        self.position = np.full((self.size, 3), np.nan)  # last reported camera centre
        self.error = np.zeros(self.size)  # distance to the setpoint at the last pose [m]
        self.error_since = np.full(self.size, math.nan)  # since when the error is above the bound
        self.closed_since: float | None = None  # node time of the first pose of any agent
        self.taken = np.full(self.size, math.nan)  # node time each last pose describes
        self.updated = False  # poses arrived since the last measure

    def pose(self, agent: int, now: float, position: np.ndarray, stamp: float | None = None) -> None:
        """Record a pose of agent (0-based) received at node time ``now``, stamped ``stamp``
        (None: taken at ``now``)."""
        if not 0 <= agent < self.size:
            return
        position = np.asarray(position, dtype=float)
        if not np.isfinite(position).all():
            return  # a NaN pose says nothing about the vehicle: it ages like a missing one
        if self.closed_since is None:
            self.closed_since = now
        self.arrival[agent] = now
        self.position[agent] = position
        # the error is measured at the pose's own time (a late delivery is not a tracking
        # error), unless its stamp cannot be from this clock (ahead of it, or older than
        # MAX_DELAY: a bridge with a clock of its own): then at its arrival
        plausible = stamp is not None and now - MAX_DELAY <= stamp <= now + self.settings.pose_timeout
        t = stamp if plausible else now
        self.taken[agent] = t
        self.updated = True

    def measure(self, now: float, expected_at: Callable[[float], np.ndarray] | None) -> None:
        """Tracking errors at node time ``now``: every agent's last pose against where the
        formation law had it at the time of that pose (``expected_at(t)`` -> (N, 3); None: no
        plan, nothing to track). Poses within ``GROUP`` of each other share one evaluation."""
        self.updated = False
        if expected_at is None or self.closed_since is None:
            self.error[:] = 0.0
            self.error_since[:] = math.nan
            return
        expected = np.full((self.size, 3), np.nan)
        # poses taken within GROUP of each other share one evaluation (at their latest time)
        bins = np.floor(self.taken / GROUP)
        for b in np.unique(bins[np.isfinite(bins)]):
            sel = bins == b
            expected[sel] = np.asarray(expected_at(float(self.taken[sel].max())), dtype=float)[sel]
        err = np.linalg.norm(self.position - expected, axis=1)
        err = np.where(np.isfinite(err), err, 0.0)
        self.error = err
        above = err > self.settings.max_tracking_error
        self.error_since = np.where(above, np.where(np.isnan(self.error_since), now, self.error_since), math.nan)

    def fresh(self, now: float) -> np.ndarray:
        """(N,) bool: a pose arrived within ``pose_timeout``."""
        return now - self.arrival <= self.settings.pose_timeout

    def classify(self, now: float) -> FleetHealth:
        s = self.settings
        health = np.full(self.size, int(Health.OK), dtype=np.uint8)
        reasons = [""] * self.size
        if self.closed_since is None:
            return FleetHealth(health, tuple(reasons), False)
        for i in range(self.size):
            never = not math.isfinite(self.arrival[i])
            age = now - (self.closed_since if never else self.arrival[i])
            above = now - self.error_since[i] if not math.isnan(self.error_since[i]) else -1.0
            if age > s.pose_timeout:
                health[i] = Health.LOST
                reasons[i] = (
                    f"no pose for {age:.1f} s since the fleet reported"
                    if never
                    else f"last pose {age:.1f} s old (> {s.pose_timeout:g} s)"
                )
            elif above >= s.error_timeout:
                health[i] = Health.LOST
                reasons[i] = (
                    f"{self.error[i]:.1f} m from its setpoint for {above:.1f} s "
                    f"(> {s.max_tracking_error:g} m for {s.error_timeout:g} s)"
                )
            elif above >= 0.0:
                health[i] = Health.LAGGING
                reasons[i] = f"{self.error[i]:.1f} m from its setpoint (> {s.max_tracking_error:g} m)"
            elif age > 0.5 * s.pose_timeout:
                health[i] = Health.LAGGING
                reasons[i] = f"last pose {age:.1f} s old"
        return FleetHealth(health, tuple(reasons), True)
