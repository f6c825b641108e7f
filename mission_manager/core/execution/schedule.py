"""The sortie split as the supervisor flies it (SPEC section 12): the trajectory optimiser owns
the split and publishes it on mission/sorties; ``schedule_from_document`` reads that document
once into a ``SortieSchedule`` — the planned sortie ends, the landing spots, the energy model
and, per sortie, every UAV's energy to take off and join the line at each grid time and to fly
on from there to the sortie's end, return and land."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..formation.join import Join
from ..mission.energy import WH, EnergyModel
from ..trajectory.profile import PEAK_SPEED

#: [s] of mission time within which a planned end counts as reached
EPS_TAU = 1e-6
#: [s] of node time a battery report counts as measured (the model's prediction after)
BATTERY_FRESH = 10.0
#: a pack's drain against the model is judged once the model has used this share of it
RATIO_AFTER = 0.05
#: the most a pack's drain is taken to exceed the model by (and never below it: conservative)
RATIO_MAX = 10.0
#: [m] the landing's last stretch, flown slowly on its own (SPEC section 12: the last metre at 0.5 m/s)
LAST_METRE = 1.0
LAST_METRE_SPEED = 0.5  # [m/s], the peak speed of that stretch
#: [s] the last metre as a rest-to-rest minimum-jerk move peaking at LAST_METRE_SPEED (1.875 D / T)
LAST_METRE_TIME = PEAK_SPEED * LAST_METRE / LAST_METRE_SPEED


def last_metre(spots: np.ndarray) -> Join:
    """The landing's final leg: every UAV straight down from LAST_METRE above its spot."""
    spots = np.asarray(spots, dtype=float)
    above = spots + np.array([0.0, 0.0, LAST_METRE])
    return Join(above, spots, above[:, 2].copy(), np.array([0.0, 0.0, LAST_METRE_TIME]))


@dataclass(frozen=True)
class SortieSchedule:
    """The optimiser's split of one plan, as the supervisor flies it."""

    plan_id: str
    ends: tuple[float, ...]  # [s] planned sortie ends, increasing, the last the plan's duration
    spots: np.ndarray  # (N, 3) landing spots on the ground
    model: EnergyModel
    grids: tuple[np.ndarray, ...]  # per planned sortie: its grid of mission times
    enter: tuple[np.ndarray, ...]  # per planned sortie (N, n_k) [J]: take off, join the line there
    need: tuple[np.ndarray, ...]  # per planned sortie (N, n_k) [J]: fly on to its end, return, land

    @property
    def capacity(self) -> float:
        """[J] a full battery."""
        return self.model.battery_wh * WH

    @property
    def reserve(self) -> float:
        """[J] never planned for."""
        return self.capacity * self.model.reserve

    def planned(self, tau: float) -> int:
        """0-based index of the planned sortie that flies on from mission time ``tau``."""
        k = int(np.searchsorted(np.asarray(self.ends), tau + EPS_TAU, side="right"))
        return min(k, len(self.ends) - 1)

    def reached_in(self, tau: float) -> int:
        """1-based number of the planned sortie that reached mission time ``tau`` (the one that
        ended at it, when it is a seam)."""
        return 1 + sum(1 for e in self.ends if e < tau - EPS_TAU)

    def end_after(self, tau: float) -> float:
        return self.ends[self.planned(tau)]

    def left_after(self, tau: float) -> int:
        """Planned sorties still to fly from ``tau`` (the one flying on from it included)."""
        return sum(1 for e in self.ends if e > tau + EPS_TAU)

    def _at(self, table: tuple[np.ndarray, ...], tau: float) -> np.ndarray:
        k = self.planned(tau)
        grid = self.grids[k]
        return np.array([np.interp(tau, grid, row) for row in table[k]])

    def need_at(self, tau: float) -> np.ndarray:
        """(N,) [J] to fly the line from ``tau`` to the sortie's end, return and land."""
        return self._at(self.need, tau)

    def enter_at(self, tau: float) -> np.ndarray:
        """(N,) [J] to take off from the spots and join the line at ``tau``."""
        return self._at(self.enter, tau)


def schedule_from_document(doc: dict[str, Any], fleet_size: int) -> SortieSchedule | None:
    """The schedule of the optimiser's mission/sorties document; None for an unlimited battery
    (one flight, the paper's behaviour). Raises ValueError saying what is wrong."""
    if not isinstance(doc, dict) or not isinstance(doc.get("plan_id"), str):
        raise ValueError("the sorties document has no plan_id")
    if doc.get("usable_energy_j") is None:
        return None
    try:
        model = EnergyModel(**doc["energy_model"])
        spots = np.asarray(doc["home_spots"], dtype=float)
        sorties = doc["sorties"]
        ends = tuple(float(s["tau_end"]) for s in sorties)
        grids = tuple(np.asarray(s["grid_tau"], dtype=float) for s in sorties)
        enter = tuple(np.asarray([a["enter_j"] for a in s["agents"]], dtype=float) for s in sorties)
        need = tuple(np.asarray([a["need_j"] for a in s["agents"]], dtype=float) for s in sorties)
    except (KeyError, TypeError) as exc:
        raise ValueError(f"the sorties document lacks {exc}") from None
    if spots.shape != (fleet_size, 3) or not np.isfinite(spots).all():
        raise ValueError(f"the sorties document has home_spots of shape {spots.shape} for {fleet_size} UAVs")
    if not ends or any(b <= a for a, b in itertools.pairwise(ends)):
        raise ValueError("the sorties document's sortie ends do not increase")
    for k, (g, e, n) in enumerate(zip(grids, enter, need, strict=True)):
        if len(g) < 1 or e.shape != (fleet_size, len(g)) or n.shape != e.shape or not np.isfinite(e).all():
            raise ValueError(f"the sorties document's energy tables of sortie {k + 1} do not fit its grid")
    return SortieSchedule(doc["plan_id"], ends, spots, model, grids, enter, need)


@dataclass(frozen=True)
class BatteryReports:
    """The latest battery report of every UAV since its take-off: [J] left (NaN: none yet), the
    model's energy used since the take-off when it came, and the node time it came."""

    left: np.ndarray  # (N,)
    used_then: np.ndarray  # (N,)
    time: np.ndarray  # (N,)

    @classmethod
    def none(cls, n: int) -> BatteryReports:
        return cls(np.full(n, np.nan), np.zeros(n), np.full(n, -np.inf))

    def taken(self, reports: np.ndarray, used: np.ndarray, now: float) -> BatteryReports:
        """With the new reports (NaN where none came) at node time ``now``."""
        new = np.isfinite(reports)
        if not new.any():
            return self
        return BatteryReports(
            np.where(new, reports, self.left), np.where(new, used, self.used_then), np.where(new, now, self.time)
        )

    def estimate(self, capacity: float, used: np.ndarray, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every battery now: (J left, the drain ratio, measured). The ratio is the pack's drain
        against the model's (what its report says it used over what the model counts, once the
        model has used RATIO_AFTER of it; in [1, RATIO_MAX], 1 before): an aged or cold pack
        drains that much faster over the rest of the sortie too. Left is the latest report less
        the model's use since it times the ratio (a report that arrives late is still exact up
        to its lag), or, without a report, the capacity less the model's use."""
        seen = np.isfinite(self.left)
        judged = seen & (self.used_then >= RATIO_AFTER * capacity)
        spent = capacity - np.where(seen, self.left, capacity)
        ratio = np.where(judged, np.clip(spent / np.maximum(self.used_then, 1e-9), 1.0, RATIO_MAX), 1.0)
        left = np.where(seen, self.left - (used - self.used_then) * ratio, capacity - used)
        return left, ratio, seen & (now - self.time <= BATTERY_FRESH)
