"""The line's offsets over the ground (SPEC section 14): every camera of the flat law's layout
placed so its footprint on the terrain is the flat one (``mission.placement``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..mission.camera import LineCamera
from ..mission.placement import place
from ..mission.terrain import Terrain
from .law import Offsets


def on_terrain(off: Offsets, terrain: Terrain, line: LineCamera) -> Offsets:
    """The offsets with every camera placed over ``terrain`` (``place``): positions in `map`,
    ``altitudes`` the heights above the ground under each camera, the chain offsets those of
    the placed cameras (F frame). Flat ground returns ``off`` itself."""
    if terrain.flat:
        return off
    a = 0.5 * line.camera.length_per_altitude
    positions, agl = place(terrain, off.positions[:, :2], off.formation_yaw, off.lengths, off.altitudes, a)
    steps = np.diff(np.vstack([off.leader[None, :], positions]), axis=0)
    s, c = np.sin(off.formation_yaw), np.cos(off.formation_yaw)
    chain = np.stack([steps[:, 0] * s - steps[:, 1] * c, steps[:, 0] * c + steps[:, 1] * s, steps[:, 2]], axis=1)
    return replace(off, positions=positions, altitudes=agl, chain=chain)
