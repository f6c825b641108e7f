"""Where a camera stands over the ground (SPEC section 14) so that its footprint on the terrain
is the one the flat law gives it.

The flat law (``formation.law``) lays every UAV's footprint across track as an interval [c - l/2, c + l/2]
of the ground, edge to edge with its neighbours (or overlapping by s), at the height
h = l / (2a) over flat ground, a = tan(alpha/2). Over terrain the same intervals are kept on the
ground: the camera is placed where its two edge rays meet the ground exactly at the interval's
ends, (c -+ l/2, T(c -+ l/2)). From x_cam - lo = a (z - T(lo)) and hi - x_cam = a (z - T(hi)):

    z     = (T(lo) + T(hi)) / 2 + h               (the mean of the edges' ground, plus h)
    x_cam = c + a (T(hi) - T(lo)) / 2             (towards the higher edge)

So the footprints keep their horizontal extent l (the ground GSD l / W_px is the flat one, at or
below the requirement), neighbours still meet at the same ground points (the tiling holds by
construction), and the height above the ground under the camera is h_i = z - T(x_cam), which
``limits.min_altitude`` / ``max_altitude`` bound. On a plane of slope g across track this is
h (1 - g^2 a^2), the camera g a^2 h uphill of c; on flat ground it is z = h, x_cam = c, to the bit.
The edge rays must reach the ground unobstructed (no rise of the ground between the nadir and
an edge above the ray): ``occlusions`` checks that densely.
"""

from __future__ import annotations

import numpy as np

from .terrain import Terrain

#: Points along each edge ray ``occlusions`` checks against the ground.
RAY_SAMPLES = 16


def across(yaw: np.ndarray | float) -> np.ndarray:
    """F's +x in the map (..., 2) for the formation yaw psi_f."""
    yaw = np.asarray(yaw, dtype=float)
    return np.stack([np.sin(yaw), -np.cos(yaw)], axis=-1)


def edge_ground(
    terrain: Terrain, centres: np.ndarray, yaw: np.ndarray | float, lengths: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """F's +x (..., 2) and the ground's height under each footprint's two edges across track
    (c -+ l/2 along it): the placement's inputs."""
    centres = np.asarray(centres, dtype=float)
    x = np.broadcast_to(across(yaw), centres.shape)
    half = (0.5 * np.asarray(lengths, dtype=float))[..., None] * x
    return x, terrain.height(centres - half), terrain.height(centres + half)


def camera_heights(
    terrain: Terrain, centres: np.ndarray, yaw: np.ndarray | float, lengths: np.ndarray, heights: np.ndarray
) -> np.ndarray:
    """The cameras' z (...) in `map` of ``place`` alone: the mean of the footprint edges'
    ground plus the flat height (the dense check of the climbs needs no more)."""
    heights = np.asarray(heights, dtype=float)
    if terrain.flat:
        return np.broadcast_to(heights, np.shape(centres)[:-1]).copy()
    _, t_lo, t_hi = edge_ground(terrain, centres, yaw, lengths)
    return 0.5 * (t_lo + t_hi) + heights


def place(
    terrain: Terrain, centres: np.ndarray, yaw: np.ndarray | float, lengths: np.ndarray, heights: np.ndarray, a: float
) -> tuple[np.ndarray, np.ndarray]:
    """Camera positions (..., 3) in `map` and heights above the ground under them (...) for
    footprints of across-track length ``lengths`` centred at ``centres`` (..., 2) on the
    ground, the flat law's ``heights`` h = l / (2a) (module docstring). Broadcasts over any
    leading shape (agents, instants)."""
    centres = np.asarray(centres, dtype=float)
    heights = np.asarray(heights, dtype=float)
    if terrain.flat:
        positions = np.concatenate([centres, heights[..., None] * np.ones((*centres.shape[:-1], 1))], axis=-1)
        return positions, np.broadcast_to(heights, centres.shape[:-1]).copy()
    x, t_lo, t_hi = edge_ground(terrain, centres, yaw, lengths)
    z = 0.5 * (t_lo + t_hi) + heights
    xy = centres + (0.5 * a * (t_hi - t_lo))[..., None] * x
    return np.concatenate([xy, z[..., None]], axis=-1), z - terrain.height(xy)


def occlusions(
    terrain: Terrain, positions: np.ndarray, centres: np.ndarray, yaw: np.ndarray | float, lengths: np.ndarray
) -> np.ndarray:
    """How far (m, >= 0; 0 = clear) the ground rises above either edge ray of each camera
    (..., 3), placed for the footprint of ``lengths`` centred at ``centres`` (..., 2), on the
    ray's way down to the footprint's edge on the ground: where it is positive the camera sees
    a nearer rise instead of the edge, and its footprint falls short of it."""
    positions = np.asarray(positions, dtype=float)
    worst = np.zeros(positions.shape[:-1])
    if terrain.flat:
        return worst
    x = np.broadcast_to(across(yaw), (*positions.shape[:-1], 2))
    half = (0.5 * np.asarray(lengths, dtype=float))[..., None] * x
    for edge_xy in (centres - half, centres + half):
        ground = terrain.height(edge_xy)
        for k in np.linspace(0.0, 1.0, RAY_SAMPLES + 1)[1:-1]:
            p = positions[..., :2] + k * (edge_xy - positions[..., :2])
            ray_z = positions[..., 2] + k * (ground - positions[..., 2])
            worst = np.maximum(worst, terrain.height(p) - ray_z)
    return worst
