"""The mission geometry every node shares (formation_msgs/MissionGeometry): the area, the
camera, the fleet, the formation coverage length L and the envelope. coverage_planner owns it;
the trajectory carries it, so no other node keeps a parameter copy of its own."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ...geo import GeoOrigin
from .camera import Camera, LineCamera
from .envelope import Envelope
from .hashing import digest  # noqa: F401  (the plan id's hash, re-exported for its users)
from .holes import Hole
from .photo import PhotoSettings, SpeedBound
from .terrain import FLAT, Terrain

#: Over terrain, the share of limits.max_climb_rate / max_descent_rate a UAV's following of the
#: ground may take (the trajectory slows the leader over steep ground to keep it); the
#: formation's own climbs and descents (transitions, joins, re-spacing) are paced by the rest.
TERRAIN_RATE_SHARE = 0.5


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
    terrain: Terrain = FLAT  # the ground (SPEC section 14): area.terrain_file in map; FLAT: z = 0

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
    def motion_envelope(self) -> Envelope:
        """The envelope the formation's own motions (transitions, joins, re-spacing) are paced
        by: over terrain, the climb and descent rates less the share the ground's rises and
        falls may take of them (``TERRAIN_RATE_SHARE``; the trajectory keeps the leader slow
        enough for that share), so both together stay within the limits. Flat: the envelope."""
        if self.terrain.flat:
            return self.envelope
        keep = 1.0 - TERRAIN_RATE_SHARE
        env = self.envelope
        return replace(env, max_climb_rate=env.max_climb_rate * keep, max_descent_rate=env.max_descent_rate * keep)

    @property
    def ground_rates(self) -> tuple[float, float]:
        """The climb and descent rates [m/s] the ground may demand of a UAV following it (the
        other share of the limits: ``motion_envelope``)."""
        env = self.envelope
        return env.max_climb_rate * TERRAIN_RATE_SHARE, env.max_descent_rate * TERRAIN_RATE_SHARE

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


def line_centres(fleet_size: int, swath: float) -> np.ndarray:
    """Camera centres across track in the formation frame (N,) of the uniform line in
    surveillance: L / N apart about the lane centre, agent 1 at the line's -x end (eqs. 10-13
    with l_i = L / N; ``formation.law`` builds the same line from the chain offsets)."""
    n = int(fleet_size)
    return (np.arange(n) - 0.5 * (n - 1)) * (float(swath) / n)
