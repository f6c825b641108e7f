"""Lock-step simulated time (no rclpy): the simulator advances only when every consumer of the
poses has processed every pose of the last step (SPEC section 9's health timeouts are in
simulated time, so a consumer that falls behind on a busy machine must slow the simulation, not
see its vehicles' poses age).

Two sides of one protocol over ``sim/ack`` (formation_msgs/PoseAck: per UAV, the stamp of the
newest pose a consumer has processed):

- ``AckWave`` (consumer): when to say so — at once when a step's wave of poses is complete
  (every UAV that reported in the last wave has reported in this one: a UAV that went silent
  drops out after one wave), else on the consumer's next timer tick.
- ``LockstepGate`` (simulator): whether the step may advance — every consumer it waits for has
  acknowledged, for every UAV published at the last step, a stamp at least that step's; a
  consumer silent for ``timeout`` of wall time is given up (logged by the caller), so a dead
  process cannot freeze the simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


class AckWave:
    """A consumer's record of the newest pose stamp processed per UAV, and when it is worth
    acknowledging (``seen`` returns True when the wave of the newest stamp is complete)."""

    def __init__(self, size: int) -> None:
        self.stamps = [0.0] * size
        self._current = -math.inf  # newest stamp seen
        self._previous = -math.inf  # the wave before it
        self.dirty = False  # something processed that was not acknowledged yet

    def resize(self, size: int) -> None:
        """A bigger fleet (a plan for more UAVs): the new ones have reported nothing yet."""
        self.stamps += [0.0] * max(0, size - len(self.stamps))

    def seen(self, uav: int, stamp: float) -> bool:
        """UAV ``uav`` (0-based)'s pose stamped ``stamp`` is processed; True when every UAV that
        reported in the previous wave has now reported the newest stamp (ack now)."""
        if uav >= len(self.stamps):
            self.resize(uav + 1)
        self.stamps[uav] = max(self.stamps[uav], stamp)
        if stamp > self._current:
            self._previous, self._current = self._current, stamp
        self.dirty = True
        return all(s >= self._current for s in self.stamps if s >= self._previous)

    def taken(self) -> list[float]:
        """The stamps to acknowledge (and nothing is pending any more)."""
        self.dirty = False
        return list(self.stamps)


@dataclass
class LockstepGate:
    """The simulator's side: ``consumers`` by node name, each with its acknowledged stamps and
    the wall time of its last acknowledgement."""

    consumers: tuple[str, ...]
    timeout: float  # [s] of wall time without an ack before a consumer is given up
    acked: dict[str, list[float]] = field(default_factory=dict)
    last_ack: dict[str, float] = field(default_factory=dict)
    given_up: set[str] = field(default_factory=set)

    def ack(self, node: str, stamps: list[float], wall: float) -> bool:
        """Take an acknowledgement; True when it brings back a consumer that was given up."""
        if node not in self.consumers:
            return False
        self.acked[node] = list(stamps)
        self.last_ack[node] = wall
        if node in self.given_up:
            self.given_up.discard(node)
            return True
        return False

    def waiting_for(self, published: list[int], stamp: float, wall: float) -> list[str]:
        """The consumers that have not processed every pose of the step at ``stamp`` (UAVs
        ``published``, 0-based) and are not given up; the ones silent for ``timeout`` since
        ``wall`` of their last ack are given up now (the caller logs ``given_up``)."""
        late = []
        for name in self.consumers:
            if name in self.given_up:
                continue
            stamps = self.acked.get(name, [])
            done = all(i < len(stamps) and stamps[i] >= stamp - 1e-9 for i in published)
            if done:
                continue
            if wall - self.last_ack.get(name, wall) > self.timeout:
                self.given_up.add(name)
                continue
            late.append(name)
        return late

    def start(self, wall: float) -> None:
        """Lock-step begins (the simulation leaves real time): every consumer's silence is
        counted from now."""
        for name in self.consumers:
            self.last_ack.setdefault(name, wall)


def lockstep_offset(now: float, epoch: float | None, period: float) -> float:
    """The first lock-step advance from ``now``: up to the next whole period after ``epoch`` (the
    mission's clock start), so every later step lands on ``epoch + k period`` and the same
    mission is simulated at the same mission times on every run; a whole period without one."""
    if epoch is None:
        return period
    rest = (epoch - now) % period
    return rest if rest > 1e-6 * period else period
