"""The frame ledger of photo mode (SPEC section 13): what the cameras imaged, frame by frame.

From the frames only (a pose and the camera model: nothing of the planner): each frame images
its footprint rectangle; the union over the area is the imaged ground, the rest the gaps, so a
trigger that never came shows as a hole between two frames. It also measures the overlaps the
photogrammetry needs, from the frames as taken:

- **front**: consecutive frames of one camera on one straight line (heading within 1 mrad, a
  step across under 1 % of a footprint): the along-track extent two frames share / the shorter
  one's along side (1 - step / side for frames of one size), negative where frames are missing
  for longer than a frame;
- **side**: each frame against the neighbour camera's frame nearest in time (within half the
  time between the camera's frames, so abreast): the shared part of their across-track
  extents / the smaller footprint's across side.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from .ledger import AreaLedger, Run

SAME_LINE = 1e-3  # [rad] consecutive frames this close in heading ...
SAME_ACROSS = 0.01  # ... and stepping across by less than this share of a footprint are on one line


@dataclass
class _Frames:
    """One camera's frames: time, centre, heading, footprint across and along [m]."""

    rows: list[tuple[float, float, float, float, float, float]] = field(default_factory=list)


class FrameLedger(AreaLedger):
    """The ground the frames of a polygon imaged, and the overlaps they were taken with. The
    area, camera and gap rules are the sweep ledger's (``ledger.AreaLedger``), so the two
    measure alike."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._frames: dict[int, _Frames] = {}
        self._runs: dict[int, Run] = {}  # each camera's open run of frames
        self._pending: list[tuple[Polygon, bool]] = []  # footprint, at or below the required GSD

    def add(self, agent: int, t: float, x: float, y: float, z: float, yaw: float) -> None:
        """One frame of camera ``agent`` taken at time ``t`` at this camera centre and heading.
        Frames on one line that overlap their predecessor join its run (``ledger.Run``): the
        run images the hull of its first and last footprint, exactly their union, so the
        imaged ground is a union of runs, not of every frame."""
        x, y, length, width, gsd = self.camera.on_ground(float(x), float(y), z, yaw)
        self._frames.setdefault(agent, _Frames()).rows.append((t, x, y, yaw, length, width))
        run = self._runs.get(agent)
        if (
            run is not None
            and run.extends(x, y, yaw, length, width)
            and math.hypot(x - run.end[0], y - run.end[1]) < run.width
        ):
            run.end = (x, y)
            return
        if run is not None:
            self._close(run)
        self._runs[agent] = Run((x, y), (x, y), yaw, length, width, gsd)

    def _close(self, run: Run) -> None:
        if run.length > 0.0 and run.width > 0.0:
            self._pending.append((run.hull(), run.gsd <= self.required_gsd * (1.0 + 1e-9)))

    def rows(self, agent: int) -> np.ndarray:
        """Camera ``agent``'s frames (k, 6): time, x, y, heading, footprint across and along."""
        return np.array(self._frames[agent].rows).reshape(-1, 6) if agent in self._frames else np.zeros((0, 6))

    @property
    def count(self) -> int:
        return sum(len(f.rows) for f in self._frames.values())

    def flush(self) -> None:
        """Unite the frames added since the last flush into the imaged ground: in one cascaded
        union (batches united into a growing polygon cost that polygon's size every time)."""
        pending = self._pending + [
            (run.hull(), run.gsd <= self.required_gsd * (1.0 + 1e-9))
            for run in self._runs.values()
            if run.length > 0.0 and run.width > 0.0
        ]  # the open runs as they stand, kept open
        if pending:
            self.imaged = shapely.union_all([self.imaged, *(p for p, _ in pending)])
            fine = [p for p, ok in pending if ok]
            if fine:
                self.imaged_fine = shapely.union_all([self.imaged_fine, *fine])
            self._pending.clear()

    def front_overlaps(self, agent: int) -> np.ndarray:
        """Each pair of consecutive frames on one line of camera ``agent``: their front overlap."""
        rows = np.array(self._frames[agent].rows) if agent in self._frames else np.zeros((0, 6))
        if len(rows) < 2:
            return np.zeros(0)
        step = np.diff(rows[:, 1:3], axis=0)
        yaw = rows[:-1, 3]
        along = np.abs(step[:, 0] * np.cos(yaw) + step[:, 1] * np.sin(yaw))
        lateral = np.abs(step[:, 0] * np.sin(yaw) - step[:, 1] * np.cos(yaw))
        turn = np.abs(np.remainder(np.diff(rows[:, 3]) + math.pi, 2.0 * math.pi) - math.pi)
        first, second = rows[:-1, 5], rows[1:, 5]
        # one line: the same heading and no step across (a turn's frames move across); a step
        # longer than a frame is a negative overlap, the stretch between them unimaged. Frames of
        # different sizes (a UAV climbing or descending, photo mode's inspections): the along-
        # track extent they share over the shorter one's
        same = (turn <= SAME_LINE) & (lateral <= SAME_ACROSS * rows[:-1, 4]) & (along > 0.0)
        shared = 0.5 * (first + second) - along
        return shared[same] / np.minimum(first, second)[same]

    def side_overlaps(self, a: int, b: int) -> np.ndarray:
        """Each frame of camera ``a`` against camera ``b``'s nearest in time, when abreast."""
        ra = np.array(self._frames.get(a, _Frames()).rows).reshape(-1, 6)
        rb = np.array(self._frames.get(b, _Frames()).rows).reshape(-1, 6)
        if len(ra) < 2 or len(rb) < 1:
            return np.zeros(0)
        ta, tb = ra[:, 0], rb[:, 0]
        j = np.searchsorted(tb, ta)
        lo, hi = np.clip(j - 1, 0, len(tb) - 1), np.clip(j, 0, len(tb) - 1)
        k = np.where(np.abs(tb[lo] - ta) <= np.abs(tb[hi] - ta), lo, hi)
        abreast = np.abs(tb[k] - ta) <= 0.5 * np.median(np.diff(ta))
        yaw = ra[:, 3]
        across = np.column_stack([np.sin(yaw), -np.cos(yaw)])
        d = np.abs(np.einsum("kd,kd->k", rb[k, 1:3] - ra[:, 1:3], across))
        la, lb = ra[:, 4], rb[k, 4]
        shared = 0.5 * (la + lb) - d
        return (shared / np.minimum(la, lb))[abreast]

    def summary(self) -> dict:
        """Frames, the imaged fraction of the area and the overlaps measured (min and median)."""
        self.flush()
        total = float(self.area.area)
        imaged = float(self.area.intersection(self.imaged).area)
        fine = float(self.area.intersection(self.imaged_fine).area)
        agents = sorted(self._frames)
        front = np.concatenate([self.front_overlaps(a) for a in agents]) if agents else np.zeros(0)
        side = (
            np.concatenate([self.side_overlaps(a, b) for a, b in itertools.pairwise(agents)])
            if len(agents) > 1
            else np.zeros(0)
        )

        def stats(v: np.ndarray) -> dict:
            return {"min": float(v.min()), "median": float(np.median(v))} if v.size else {"min": None, "median": None}

        return {
            "frames": self.count,
            "frames_per_uav": {str(a + 1): len(self._frames[a].rows) for a in agents},
            "polygon_area_m2": total,
            "imaged_fraction": imaged / total if total > 0 else 0.0,
            "gap_area_m2": max(total - imaged, 0.0),
            "fraction_at_required_gsd": fine / total if total > 0 else 0.0,
            "required_gsd_m": self.required_gsd,
            "samples": self.count,
            "front_overlap": stats(front),
            "side_overlap": stats(side),
        }
