"""One round of the leader's time allocation (``optimiser``'s stretching loop): the speed profile
within the round's caps, the knots it keeps and the knot problem with the derivatives pinned
(rest at the ends and at the rest waypoints, merged straight runs at one speed), and how an
offending segment is slowed for the next round."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..coverage.lanes import CoveragePlan
from .knots import KnotConstraints, KnotProblem
from .settings import TrajectorySettings
from .timing import segment_durations, select_knots, speed_profile


@dataclass(frozen=True)
class Allocation:
    """One round's time allocation: the knots, the speed profile it came from and the knot
    problem (positions pinned, rest at the ends and at ``rest``, merged runs at constant speed)."""

    knots: np.ndarray  # waypoint index of every knot
    merged: np.ndarray  # (knots - 1,) which knot segments are merged straight runs
    speeds: np.ndarray  # passing speed at every waypoint [m/s]
    problem: KnotProblem
    cruise: float  # the cruise speed [m/s]

    def agent_speeds(self, bound: float) -> np.ndarray:
        """A bound of every agent's speed on each knot segment [m/s]: on a merged run, an exact
        straight line at one speed and heading, every agent flies the run's speed; elsewhere
        the agents' speed bound (it covers the line's ends swinging round in the heading frame)."""
        run = np.maximum(self.speeds[self.knots[:-1]], self.speeds[self.knots[1:]]) * (1.0 + 1e-9)
        return np.where(self.merged, run, bound)

    def slow_down(self, offending: np.ndarray, factor: float, caps: np.ndarray, longer: np.ndarray) -> None:
        """Lengthen every offending knot segment by at least ``factor`` for the next round,
        through the allocation so its neighbours stay consistent: the passing speed at its
        waypoints (and one beyond each end) is capped at 1/factor of this round's, so the
        speed profile brakes into it and accelerates out of it at a_max / 2 and a merged run
        at cruise re-forms only where the speed is back; a waypoint segment already at rest at
        both ends has no speed to lower and its duration grows by ``factor`` instead. Each round
        so lengthens the offending segments geometrically; a region slowed to rest is flown
        from rest to rest, where the closed-form durations meet the limits
        (``timing.rest_to_rest_duration``)."""
        last = len(self.speeds) - 1
        for j in np.unique(offending):
            a, b = int(self.knots[j]), int(self.knots[j + 1])
            # A merged run at cruise breaks at its ends, not in its middle; one the ground
            # slowed (SPEC section 14) climbs too fast all along it: it slows as a whole.
            ends = self.merged[j] and self.speeds[a + 1] >= self.cruise * (1.0 - 1e-12)
            span = np.array([a, b]) if ends else np.arange(a, b + 1)
            span = np.unique(np.clip(np.concatenate([span, [a - 1, b + 1]]), 0, last))
            caps[span] = np.minimum(caps[span], self.speeds[span] / factor)
            seg = np.arange(max(a - 1, 0), min(b + 1, last))
            at_rest = (self.speeds[seg] <= 0.0) & (self.speeds[seg + 1] <= 0.0)
            longer[seg[at_rest]] *= factor


def allocate(
    plan: CoveragePlan, settings: TrajectorySettings, rest: np.ndarray, caps: np.ndarray, longer: np.ndarray
) -> Allocation:
    """The knot problem of one round: speed profile (within ``caps``), knots, durations (rest-to-
    rest ones times ``longer``), and the pinned derivatives."""
    r = settings.order
    speeds, arc = speed_profile(plan.waypoints, settings, rest, caps)
    knots, merged = select_knots(plan, settings, speeds, rest)
    at = np.searchsorted(knots, rest)
    base = segment_durations(speeds, arc, settings) * longer
    cum = np.concatenate([[0.0], np.cumsum(base)])
    durations = np.diff(cum[knots])
    along, across = plan.frame.to_local(plan.waypoints[knots])
    pinned = np.zeros((len(knots), 2, r), dtype=bool)
    pinned[0] = pinned[-1] = True  # start and end at rest
    # Merged straight runs are flown at constant speed: at both ends the cross-track
    # derivatives are zero and the along-track velocity is the run's mean, so the run's single
    # segment is an exact straight line at cruise speed through every dropped waypoint.
    runs = np.flatnonzero(merged)
    pinned[runs] = pinned[runs + 1] = True
    pinned[at] = True
    values = np.zeros((len(knots), 2, r))
    run_speed = np.diff(along)[runs] / durations[runs]
    values[runs, 0, 0] = run_speed
    values[runs + 1, 0, 0] = run_speed
    values[at] = 0.0
    problem = KnotProblem(KnotConstraints(np.stack([along, across], axis=1), pinned, values), durations)
    return Allocation(knots, merged, speeds, problem, settings.cruise_speed)
