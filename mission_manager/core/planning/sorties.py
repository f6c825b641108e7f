"""Splitting the mission time axis into sorties (SPEC section 12), on a grid of mission times.

In: the grid ``taus`` (n,) of mission time and, per UAV i and grid point j, three energies [J]:
``along[i, j]`` of flying its slot of the line from ``taus[0]`` to ``taus[j]`` (non-decreasing
in j), ``enter[i, j]`` of taking off at home and joining the line at ``taus[j]``, and
``leave[i, j]`` of leaving the line there, flying home and landing; and the usable energy of a
flight.
Out: the seams ``0 = j_0 < j_1 < ... < j_K = n - 1`` such that every UAV's whole sortie k —
enter at j_{k-1}, fly the line to j_k, leave — fits the usable energy, with the fewest sorties
K and, among those, the seams where the returns and re-joins cost least in all. Sortie k + 1
starts where sortie k stopped: no gap.

Solved exactly on the grid by dynamic programming over the sortie ends (O(n^2 N), vectorised):
the greedy "fly as long as possible" split gives the fewest sorties only when a later join
never costs more than the line flown meanwhile, which a line moving away from home breaks.
Feasibility is decided with a relative margin (``MARGIN``), so the same inputs give the same
split on any machine.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ...errors import SortieInfeasible
from ..execution.reference import FlightPlan, join_router
from ..formation.join import Join, plan_join
from ..mission.energy import AIRBORNE, EnergyModel

#: a sortie fits when it needs at most usable * (1 - MARGIN): never decided on the last bit
MARGIN = 1e-6
#: the integral over [0, 1] of (ds/du)^2 for the minimum-jerk s(u) = 10u^3 - 15u^4 + 6u^5
#: (900 B(5, 5)): a rest-to-rest leg of length D in time T has the integral of v^2 = (10/7) D^2 / T
MIN_JERK_SPEED_SQUARED = 10.0 / 7.0
#: [s] the landing's last metre at 0.5 m/s (SPEC section 12), hovered on top of the join's descent
LANDING_TAIL = 2.0


@dataclass(frozen=True)
class SortieCosts:
    """The energies of the module docstring on one grid of mission times."""

    taus: np.ndarray  # (n,) [s], increasing
    along: np.ndarray  # (N, n) [J]
    enter: np.ndarray  # (N, n) [J]
    leave: np.ndarray  # (N, n) [J]

    def __post_init__(self) -> None:
        n = len(self.taus)
        if n < 2 or np.any(np.diff(self.taus) <= 0.0):
            raise ValueError("sorties: the grid needs at least two increasing mission times")
        shapes = {a.shape for a in (self.along, self.enter, self.leave)}
        if len(shapes) != 1 or next(iter(shapes))[1:] != (n,) or self.along.ndim != 2:
            raise ValueError(f"sorties: energies of shapes {sorted(shapes)} for {n} mission times")
        if np.any(np.diff(self.along, axis=1) < 0.0):
            raise ValueError("sorties: the energy along the line must not decrease")
        if any(np.any(~(a >= 0.0)) or not np.all(np.isfinite(a)) for a in (self.along, self.enter, self.leave)):
            raise ValueError("sorties: energies must be finite and >= 0")

    def need(self, a: int, b: np.ndarray | int) -> np.ndarray:
        """[J] per UAV (N, ...) of the sortie entering at grid point ``a`` and leaving at ``b``."""
        return (
            self.enter[:, [a]] + self.along[:, np.atleast_1d(b)] - self.along[:, [a]] + self.leave[:, np.atleast_1d(b)]
        )


@dataclass(frozen=True)
class SortieSplit:
    """The seams (grid indices, first 0, last n - 1) and each sortie's energy per UAV."""

    seams: tuple[int, ...]
    taus: tuple[float, ...]  # the seams' mission times
    energy: np.ndarray  # (K, N) [J] of every UAV's whole sortie

    @property
    def count(self) -> int:
        return len(self.seams) - 1


def seam_cost(costs: SortieCosts) -> np.ndarray:
    """[J] (n,) of a seam at each grid point: every UAV's return from it and re-join to it."""
    return (costs.leave + costs.enter).sum(axis=0)


def split(costs: SortieCosts, usable: float) -> SortieSplit:
    """The fewest sorties covering the grid, the cheapest seams among them; one sortie when the
    whole mission fits (or ``usable`` is infinite). Raises SortieInfeasible when some stretch of
    the grid cannot be flown in any sortie."""
    n = len(costs.taus)
    limit = usable * (1.0 - MARGIN) if np.isfinite(usable) else np.inf
    seam = seam_cost(costs)
    # best[b] = (sorties, seam energy) of covering [0, b] with a sortie ending at b
    count = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    energy = np.full(n, np.inf)
    start = np.full(n, -1, dtype=np.int64)
    count[0], energy[0] = 0, 0.0
    base = costs.enter - costs.along  # the sortie entering at a needs base[:, a] + (along + leave)[:, b]
    for b in range(1, n):
        # every energy is >= 0: no sortie entering before ``first`` flies less line than a battery
        first = 0
        if np.isfinite(limit):
            first = max(int(np.searchsorted(row, row[b] - limit, side="left")) for row in costs.along)
        if first >= b:
            continue
        a = np.arange(first, b)
        reachable = count[first:b] < np.iinfo(np.int64).max
        needs = (base[:, first:b] + (costs.along[:, b] + costs.leave[:, b])[:, None]).max(axis=0)
        fits = reachable & (needs <= limit)
        if not fits.any():
            continue
        # a seam at a > 0 adds its return and re-join; the first sortie starts at home anyway
        k = np.where(fits, count[first:b] + 1, np.iinfo(np.int64).max)
        e = np.where(fits, energy[first:b] + np.where(a > 0, seam[first:b], 0.0), np.inf)
        fewest = k.min()
        candidates = np.flatnonzero(k == fewest)
        best = candidates[np.argmin(e[candidates])]
        count[b], energy[b], start[b] = fewest, e[best], first + best
    if start[n - 1] < 0:
        _refuse(costs, limit)
    seams = [n - 1]
    while seams[-1] > 0:
        seams.append(int(start[seams[-1]]))
    seams.reverse()
    per_sortie = np.stack([costs.need(a, b)[:, 0] for a, b in itertools.pairwise(seams)])
    return SortieSplit(tuple(seams), tuple(float(costs.taus[j]) for j in seams), per_sortie)


def _refuse(costs: SortieCosts, limit: float) -> None:
    """The first grid step no sortie can fly, and the energy it lacks: there is one, since
    sorties of one step each would otherwise cover the grid."""
    steps = np.stack([costs.need(j, j + 1)[:, 0] for j in range(len(costs.taus) - 1)])  # (n - 1, N)
    j = int(np.flatnonzero(steps.max(axis=1) > limit)[0])
    i = int(np.argmax(steps[j]))
    need = float(steps[j, i])
    raise SortieInfeasible(
        f"no sortie can fly the line at tau = {costs.taus[j]:.1f}-{costs.taus[j + 1]:.1f} s: UAV {i + 1} needs "
        f"{need:.0f} J there and back, {need - limit:.0f} J more than a battery's usable {limit:.0f} J",
        missing=need - limit,
        tau=float(costs.taus[j]),
    )


def _min_jerk_inverse(s: np.ndarray) -> np.ndarray:
    """u in [0, 1] with 10u^3 - 15u^4 + 6u^5 = s (monotone), by bisection to 1e-12."""
    lo, hi = np.zeros_like(s), np.ones_like(s)
    for _ in range(42):
        mid = 0.5 * (lo + hi)
        below = mid**3 * (10.0 - 15.0 * mid + 6.0 * mid * mid) < s
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def join_energy(join: Join | None, model: EnergyModel, ground: float = 0.0) -> np.ndarray | float:
    """[J] (N,) of every agent over a join, in closed form: each leg is a rest-to-rest
    minimum-jerk move along a straight line (the hover power over its time, the drag power
    over the integral of v^2, the climb power over the height climbed), counted while the
    agent is airborne (above ``ground`` + 0.2 m: a take-off's first and a landing's last
    fraction of a leg are not); 0 for no join."""
    if join is None:
        return 0.0
    pts = join.waypoints()  # (legs + 1, N, 3)
    floor = ground + AIRBORNE
    total = np.zeros(len(join.start))
    for leg, d in enumerate(join.durations):
        if d <= 0.0:
            continue
        z0, z1 = pts[leg, :, 2], pts[leg + 1, :, 2]
        delta = pts[leg + 1] - pts[leg]
        # the share of the leg's time spent airborne, and the height climbed while airborne
        crossing = (np.minimum(z0, z1) < floor) & (np.maximum(z0, z1) > floor)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = _min_jerk_inverse(np.where(crossing, (floor - z0) / np.where(crossing, z1 - z0, 1.0), 0.0))
        share = np.where(crossing, np.where(z1 > z0, 1.0 - u, u), np.where(np.maximum(z0, z1) > floor, 1.0, 0.0))
        climbed = np.where(crossing & (z1 > z0), z1 - floor, np.maximum(delta[:, 2], 0.0) * (share > 0.0))
        horizontal = delta[:, 0] ** 2 + delta[:, 1] ** 2
        total += model.hover_power * d * share
        total += model.drag_power * MIN_JERK_SPEED_SQUARED * horizontal / d * (share > 0.0)
        total += model.climb_power * climbed
    return total


def home_spots(home: np.ndarray, count: int, spacing: float, yaw: float) -> np.ndarray:
    """(N, 3) the UAVs' landing spots on the ground: a row ``spacing`` apart centred on ``home``
    [x, y], across the direction ``yaw`` (the line's first heading), UAV 1 on the left as in
    the line."""
    across = np.array([-np.sin(yaw), np.cos(yaw)])
    k = np.arange(count) - 0.5 * (count - 1)
    out = np.zeros((count, 3))
    out[:, :2] = np.asarray(home, dtype=float)[None, :2] + (-k)[:, None] * spacing * across[None, :]
    return out


def plan_costs(
    plan: FlightPlan,
    tracks: np.ndarray,
    taus: np.ndarray,
    home: np.ndarray,
    model: EnergyModel,
    spacing: float,
    fine: int = 4,
) -> SortieCosts:
    """The sortie energies of a flight plan on the grid ``taus``: ``tracks`` (N, fine * (n - 1)
    + 1, 3) are the line's camera centres at the grid refined ``fine`` times (the energy along
    the line is integrated there, so the chords' speeds stay close to the true ones); each
    grid point's join from ``home`` (N, 3, on the ground) and back as the supervisor plans
    joins (altitude layers, round the no-fly holes)."""
    n = len(taus)
    if tracks.shape[1] != fine * (n - 1) + 1:
        raise ValueError(f"sorties: {tracks.shape[1]} track samples for {n} grid points refined {fine} times")
    t_fine = np.interp(np.arange(tracks.shape[1]) / fine, np.arange(n), taus)
    along = np.stack([model.flown(t_fine, track)[::fine] for track in tracks])
    env, cruise = plan.geometry.envelope, plan.cruise_speed
    router = join_router(plan.geometry)
    slots = tracks[:, ::fine]
    enter = np.empty((len(tracks), n))
    leave = np.empty((len(tracks), n))
    for j in range(n):
        enter[:, j] = join_energy(plan_join(home, slots[:, j], env, cruise, spacing, router), model)
        leave[:, j] = join_energy(plan_join(slots[:, j], home, env, cruise, spacing, router), model)
    leave += model.hover_power * LANDING_TAIL
    return SortieCosts(np.asarray(taus, dtype=float), along, enter, leave)
