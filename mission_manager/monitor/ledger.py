"""The coverage ledger: what the cameras have imaged, as exact polygons (shapely).

From poses and the camera model only (like ``grid``, nothing of the planner): the ground a
camera sweeps between two consecutive poses is the convex hull of its two footprint
rectangles (exact for a straight move at constant altitude and heading). Consecutive poses on
one straight line at one altitude and heading are merged into one hull first, so a lane is a
single polygon however fast the poses come. The union of all hulls is the imaged ground; the
area polygon minus it are the gaps (SPEC section 9), published live and written at the end for
``mission-plan --refly``. A second union keeps only the ground imaged at or below the required
GSD.
"""

from __future__ import annotations

import json
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ..atomic import atomic_write
from .grid import CameraModel, rectangle

BATCH = 256  # hulls united together before they join the imaged ground
STRAIGHT = 0.01  # [m] a pose this close to its run's line extends the run
SAME = 1e-6  # relative change of footprint size or heading [rad] that still extends a run


@dataclass
class Run:
    """Poses (or frames) of one camera on one straight line at one footprint size and heading:
    together they image the convex hull of the first and the last footprint. Plain floats: a
    ledger extends a run for every pose, where small numpy arrays cost more than the sums."""

    start: tuple[float, float]  # (x, y)
    end: tuple[float, float]
    yaw: float
    length: float
    width: float
    gsd: float

    def hull(self) -> Polygon:
        a = rectangle(self.start[0], self.start[1], self.yaw, self.length, self.width)
        b = rectangle(self.end[0], self.end[1], self.yaw, self.length, self.width)
        return shapely.convex_hull(shapely.multipoints(np.vstack([a, b])))

    def extends(self, x: float, y: float, yaw: float, length: float, width: float) -> bool:
        """A pose at (x, y) with this footprint and heading continues the run: the same size and
        heading, on the run's line (within STRAIGHT) and not behind its end."""
        if abs(length - self.length) > SAME * max(self.length, 1.0) or abs(width - self.width) > SAME * max(
            self.width, 1.0
        ):
            return False
        if abs(math.remainder(yaw - self.yaw, 2.0 * math.pi)) > SAME:
            return False
        (x0, y0), (x1, y1) = self.start, self.end
        dx, dy = x1 - x0, y1 - y0
        norm = math.hypot(dx, dy)
        if norm < 1e-12:
            return True
        lateral = abs(dx * (y - y0) - dy * (x - x0)) / norm
        return lateral <= STRAIGHT and dx * (x - x1) + dy * (y - y1) >= 0.0


class AreaLedger(ABC):
    """What every ledger of the area shares: the area (the polygon less its holes: no-fly and
    no-care need no imaging, SPEC section 11, so they are not gaps), the camera, the required
    GSD and the gap rules; ``imaged`` is the subclass's, brought up to date by ``flush``."""

    def __init__(
        self,
        polygon: np.ndarray,
        camera: CameraModel,
        required_gsd: float = math.inf,
        min_gap_area: float = 1.0,
        min_gap_width: float = 0.0,
        holes: tuple[np.ndarray, ...] = (),
    ) -> None:
        rings = [np.asarray(r, dtype=float) for r in holes]
        self.area = shapely.make_valid(Polygon(np.asarray(polygon, dtype=float), rings))
        self.camera = camera
        self.required_gsd = required_gsd
        self.min_gap_area = min_gap_area
        self.min_gap_width = min_gap_width
        self.imaged: BaseGeometry = Polygon()
        self.imaged_fine: BaseGeometry = Polygon()

    @abstractmethod
    def flush(self) -> None:
        """Bring ``imaged`` and ``imaged_fine`` up to date with what was added."""

    def gaps(self) -> list[Polygon]:
        """The unimaged parts of the area, largest first, without slivers (``gap_parts``)."""
        self.flush()
        return gap_parts(self.area.difference(self.imaged), self.min_gap_area, self.min_gap_width)


class CoverageLedger(AreaLedger):
    """The imaged ground of a polygon, at any GSD and at or below ``required_gsd``."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._runs: dict[int, Run] = {}
        self._pending: list[tuple[Polygon, float]] = []
        self.samples = 0

    def add(self, agent: int, x: float, y: float, z: float, yaw: float) -> None:
        """One pose of camera ``agent`` (map frame, camera centre and heading)."""
        x, y, length, width, gsd = self.camera.on_ground(float(x), float(y), z, yaw)
        self.samples += 1
        run = self._runs.get(agent)
        if run is not None and run.extends(x, y, yaw, length, width):
            run.end = (x, y)
            return
        if run is not None:
            # the sweep from the run's last pose to this one (size and heading may change)
            self._close(run)
            prev = rectangle(run.end[0], run.end[1], run.yaw, run.length, run.width)
            rect = rectangle(x, y, yaw, length, width)
            if run.length > 0 and length > 0:
                step = shapely.convex_hull(shapely.multipoints(np.vstack([prev, rect])))
                self._pending.append((step, max(run.gsd, gsd)))
        self._runs[agent] = Run((x, y), (x, y), yaw, length, width, gsd)
        if len(self._pending) >= BATCH:
            self.flush(keep_runs=True)

    def _close(self, run: Run) -> None:
        if run.length > 0 and run.width > 0:
            self._pending.append((run.hull(), run.gsd))

    def flush(self, keep_runs: bool = True) -> None:
        """Unite what has been added into the imaged ground (open runs included, and kept open)."""
        pending = list(self._pending)
        self._pending.clear()
        pending += [(run.hull(), run.gsd) for run in self._runs.values() if run.length > 0 and run.width > 0]
        if not keep_runs:
            self._runs.clear()
        if not pending:
            return
        polys = [p for p, _ in pending]
        fine = [p for p, g in pending if g <= self.required_gsd * (1.0 + 1e-9)]
        self.imaged = shapely.union_all([self.imaged, *polys])
        if fine:
            self.imaged_fine = shapely.union_all([self.imaged_fine, *fine])

    def summary(self) -> dict:
        self.flush()
        total = float(self.area.area)
        imaged = float(self.area.intersection(self.imaged).area)
        fine = float(self.area.intersection(self.imaged_fine).area)
        gaps = self.gaps()
        return {
            "polygon_area_m2": total,
            "imaged_fraction": imaged / total if total > 0 else 0.0,
            "gap_area_m2": max(total - imaged, 0.0),
            "gap_count": len(gaps),
            "fraction_at_required_gsd": fine / total if total > 0 else 0.0,
            "required_gsd_m": self.required_gsd,
            "samples": self.samples,
        }


def gap_parts(rest: BaseGeometry, min_gap_area: float, min_gap_width: float) -> list[Polygon]:
    """The parts of ``rest`` (the area less what was imaged), largest first, without slivers:
    parts narrower than min_gap_width everywhere (an opening: shrink by half of it, grow back,
    mitred so a rectangle stays exact) or smaller than min_gap_area."""
    if min_gap_width > 0.0 and not rest.is_empty:
        half = 0.5 * min_gap_width
        opened = rest.buffer(-half, join_style="mitre", mitre_limit=1e3).buffer(
            half, join_style="mitre", mitre_limit=1e3
        )
        rest = opened.intersection(rest)
    parts = list(rest.geoms) if isinstance(rest, MultiPolygon) or hasattr(rest, "geoms") else [rest]
    polys = [p for p in parts if isinstance(p, Polygon) and not p.is_empty and p.area >= min_gap_area]
    polys = [p.buffer(0) if not p.is_valid else p for p in polys]
    return sorted(polys, key=lambda p: -p.area)


def gaps_document(gaps: list[Polygon]) -> dict:
    """GAPS.json (SPEC section 9): each gap polygon's outer ring in map metres."""
    return {
        "frame": "map",
        "polygons": [[[float(x), float(y)] for x, y in list(p.exterior.coords)[:-1]] for p in gaps],
        "areas_m2": [float(p.area) for p in gaps],
    }


def write_gaps(path: Path, gaps: list[Polygon]) -> None:
    atomic_write(path, json.dumps(gaps_document(gaps), indent=1), sync=False)
