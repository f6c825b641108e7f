"""The monitor's own view of the holes (SPEC section 11): which parts of the area need no
imaging, and whether any camera centre came within the margin of a no-fly hole.

Read from the monitor's own parameters (area.holes, area.hole_vertex_counts, area.hole_kinds,
area.hole_margin, or an area file's interior rings), with nothing of the planning core: the
check stays independent of what it checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union


@dataclass(frozen=True)
class MonitoredHoles:
    """The holes as the monitor reads them: rings (k, 2) in map metres and their kinds."""

    rings: tuple[np.ndarray, ...] = ()
    kinds: tuple[str, ...] = ()
    margin: float = 0.0

    @property
    def no_fly(self) -> list[np.ndarray]:
        return [r for r, k in zip(self.rings, self.kinds, strict=True) if k == "no_fly"]


@dataclass
class NoFlyWatch:
    """Every camera centre's distance to the nearest no-fly hole: the smallest seen, how many
    poses were inside one (an entry) and how many within the margin. The plan keeps every
    setpoint out of the margin; a pose may come a little closer by its tracking error."""

    holes: MonitoredHoles
    entries: int = 0
    within_margin: int = 0
    min_distance: float = math.inf
    first_entry: tuple[int, float, float, float] | None = None  # (uav, t, x, y)
    _zone: object = field(default=None, repr=False)

    def __post_init__(self) -> None:
        rings = self.holes.no_fly
        self._zone = unary_union([Polygon(r) for r in rings]) if rings else None
        if self._zone is not None:
            shapely.prepare(self._zone)

    def add(self, agent: int, t: float, x: float, y: float) -> None:
        if self._zone is None:
            return
        d = float(shapely.distance(self._zone, shapely.Point(x, y)))
        self.min_distance = min(self.min_distance, d)
        if d < self.holes.margin - 1e-6:
            self.within_margin += 1
        if d <= 0.0:
            self.entries += 1
            if self.first_entry is None:
                self.first_entry = (agent + 1, t, x, y)

    def summary(self) -> dict:
        return {
            "no_fly_holes": len(self.holes.no_fly),
            "margin_m": self.holes.margin,
            "entries": self.entries,
            "within_margin": self.within_margin,
            "min_distance_m": self.min_distance if math.isfinite(self.min_distance) else None,
            "first_entry": list(self.first_entry) if self.first_entry else None,
        }
