"""The altitude frame of exported ``.plan`` waypoints, per firmware and ground (SPEC sections 10
and 14): relative to home on flat ground; over terrain AMSL for PX4, above terrain (the terrain
frame) for ArduPilot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .core.mission.terrain import Terrain
from .geo import GeoOrigin

if TYPE_CHECKING:
    from .core.planning.plan import MissionPlan

MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
# QGroundControl's AltitudeMode of an item: relative to home, AMSL, above terrain (terrain frame)
QGC_ALT_RELATIVE, QGC_ALT_ABSOLUTE, QGC_ALT_TERRAIN_FRAME = 1, 2, 4


@dataclass(frozen=True)
class Heights:
    """How a ``.plan`` gives its waypoints' altitudes (SPEC sections 10 and 14).

    - Flat ground: relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT), z of `map` less home's.
    - Over terrain, PX4: AMSL (MAV_FRAME_GLOBAL): area.origin's altitude plus z. PX4 flies no
      mission item in the terrain frame, and AMSL needs no assumption about where home is.
    - Over terrain, ArduPilot: above terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT), the camera's height
      above the DEM's ground under it: ArduPilot then follows its own terrain database between
      the waypoints (its data, not this DEM, sets the height there: the waypoints are dense
      enough, every coverage waypoint, that the two agree at the points that matter).
    """

    frame: int
    mode: int
    terrain: Terrain
    origin_altitude: float

    def value(self, xy: np.ndarray, z: np.ndarray, home_z: float) -> np.ndarray:
        """Each waypoint's altitude in this frame, for map points ``xy`` (k, 2) at ``z`` (k,)."""
        z = np.asarray(z, dtype=float)
        if self.frame == MAV_FRAME_GLOBAL:
            return self.origin_altitude + z
        if self.frame == MAV_FRAME_GLOBAL_TERRAIN_ALT:
            return z - self.terrain.height(np.asarray(xy, dtype=float))
        return z - home_z


def heights_for(plan: MissionPlan, origin: GeoOrigin, firmware: str) -> Heights:
    """The altitude frame of the ``.plan`` files of ``plan`` for ``firmware`` (``Heights``)."""
    ground = plan.flight.geometry.terrain
    if ground.flat:
        return Heights(MAV_FRAME_GLOBAL_RELATIVE_ALT, QGC_ALT_RELATIVE, ground, origin.altitude)
    if firmware == "ardupilot":
        return Heights(MAV_FRAME_GLOBAL_TERRAIN_ALT, QGC_ALT_TERRAIN_FRAME, ground, origin.altitude)
    return Heights(MAV_FRAME_GLOBAL, QGC_ALT_ABSOLUTE, ground, origin.altitude)
