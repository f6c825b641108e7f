"""The simulated world's ground (SPEC section 14): the whole DEM of ``area.terrain_file``, and the
rule that a flying vehicle which reaches it has crashed."""

from __future__ import annotations

import numpy as np

from ..core.mission.terrain import Terrain

#: [m] a vehicle this close above the ground (or below it) has touched it.
GROUND_CONTACT = 0.2


def ground_contacts(ground: Terrain, position: np.ndarray, flying: np.ndarray) -> np.ndarray:
    """Which vehicles (N,) touch the ground at ``position`` (N, 3) among those ``flying`` (N,)."""
    height = ground.height(np.asarray(position, dtype=float)[:, :2])
    return np.asarray(flying, dtype=bool) & (np.asarray(position, dtype=float)[:, 2] <= height + GROUND_CONTACT)
