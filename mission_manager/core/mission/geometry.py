"""The mission geometry every node shares (formation_msgs/MissionGeometry): the area, the
camera, the fleet, the formation coverage length L and the envelope. coverage_planner owns it;
the trajectory carries it, so no other node keeps a parameter copy of its own."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ...geo import GeoOrigin
from .camera import Camera, LineCamera
from .envelope import Envelope
from .holes import Hole
from .photo import PhotoSettings, SpeedBound


@dataclass(frozen=True)
class MissionGeometry:
    """What the plan was made for."""

    polygon: np.ndarray  # (m, 2) map frame [m]
    camera: Camera
    fleet_size: int  # N
    swath: float  # L
    envelope: Envelope
    origin: GeoOrigin | None = None  # WGS84 of the map frame's origin, when the area is geographic or given
    holes: tuple[Hole, ...] = ()  # no-fly and no-care holes inside the polygon (SPEC section 11)
    hole_margin: float = 0.0  # no camera centre within this of a no-fly hole [m]
    lane_swaths: tuple[float, ...] = ()  # per lane, when cells fit their own (core/respace.py); () = all L
    lane_axes: tuple[
        float, ...
    ] = ()  # per lane, the line's axis when cells turn it (core/respace.py) [rad]; () = lane 0's
    respace: tuple[int, ...] = ()  # waypoint indices where the line re-spaces (or turns) between lanes
    side_overlap: float = 0.0  # s: neighbouring footprints overlap by s of their length (SPEC section 13)
    photo: PhotoSettings | None = None  # camera.mode photo: frames (SPEC section 13); None: video

    @cached_property
    def camera_speed_bound(self) -> SpeedBound | None:
        """In photo mode, the fastest ground speed every UAV's frames allow on every lane (the
        narrowest line of a fitted cell flies lowest, with the shortest frames); None in video."""
        if self.photo is None:
            return None
        n = self.fleet_size
        shares = np.repeat(np.array([self.swath, *self.lane_swaths]) / n, n)  # every UAV on every line
        bound = self.photo.speed_bound(self.line.footprint_width(shares), self.line.gsd(shares))
        return replace(bound, agent=(bound.agent - 1) % n + 1)

    @cached_property
    def line(self) -> LineCamera:
        """The camera as the line uses it: layouts in shares of L, each footprint its share / (1 - s)."""
        return LineCamera(self.camera, self.side_overlap)

    @property
    def min_swath(self) -> float:
        """The narrowest swath any lane is flown at."""
        return min(self.lane_swaths, default=self.swath)

    @property
    def surveillance_length(self) -> float:
        """Every UAV's share L / N of the line in surveillance (its footprint: ``line.footprint``)."""
        return self.swath / self.fleet_size

    @property
    def surveillance_altitude(self) -> float:
        return float(self.line.altitude(self.surveillance_length))

    @property
    def surveillance_gsd(self) -> float:
        return float(self.line.gsd(self.surveillance_length))


def digest(*arrays: np.ndarray | float | str) -> str:
    """sha256 (hex) of a canonical serialisation: float64 arrays by their bytes, strings UTF-8.
    The same inputs give the same digest on every machine (little-endian float64)."""
    h = hashlib.sha256()
    for a in arrays:
        if isinstance(a, str):
            data = a.encode()
        else:
            data = np.ascontiguousarray(np.asarray(a, dtype="<f8")).tobytes()
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def line_centres(fleet_size: int, swath: float) -> np.ndarray:
    """Camera centres across track in the formation frame (N,) of the uniform line in
    surveillance: L / N apart about the lane centre, agent 1 at the line's -x end (eqs. 10-13
    with l_i = L / N; ``formation.law`` builds the same line from the chain offsets)."""
    n = int(fleet_size)
    return (np.arange(n) - 0.5 * (n - 1)) * (float(swath) / n)
