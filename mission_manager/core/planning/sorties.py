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

#: a sortie fits when it needs at most usable * (1 - MARGIN): never decided on the last bit
MARGIN = 1e-6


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
