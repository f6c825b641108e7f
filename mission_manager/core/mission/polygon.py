"""The surveillance polygon: validation and the few geometric queries the planner needs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...errors import InvalidPolygon

_EPS = 1e-9


MAX_COORDINATE = 1.0e7  # [m] a local map frame: 10 000 km from its origin is beyond any area on Earth


def polygon_from_flat(flat: Sequence[float]) -> np.ndarray:
    """Vertices (m, 2) from the parameter form ``[x1, y1, x2, y2, ...]`` (map frame, metres)."""
    values = np.asarray(list(flat), dtype=float)
    if values.ndim != 1 or values.size % 2:
        raise InvalidPolygon(f"area.polygon has {values.size} numbers: it must be flat pairs [x1, y1, x2, y2, ...]")
    return validate_polygon(values.reshape(-1, 2))


def validate_polygon(vertices: np.ndarray) -> np.ndarray:
    """Return a clean copy of a simple polygon, or raise InvalidPolygon saying what is wrong.

    Consecutive duplicate vertices (and a repeated closing vertex) are dropped; any winding is
    accepted. Rejected: non-finite coordinates, fewer than 3 distinct vertices, self-intersection
    and zero area.
    """
    pts = np.asarray(vertices, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidPolygon(f"polygon must be an (m, 2) array of vertices, got shape {pts.shape}")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InvalidPolygon(f"polygon vertex {i + 1} = {pts[i].tolist()} is not finite")
    far = np.abs(pts).max(axis=1) > MAX_COORDINATE
    if far.any():
        i = int(np.flatnonzero(far)[0])
        raise InvalidPolygon(
            f"polygon vertex {i + 1} = {pts[i].tolist()} lies more than {MAX_COORDINATE:.0e} m from the map origin: "
            "the map frame is local (ENU metres about the area; give a geographic area in WGS84 instead)"
        )
    keep = np.linalg.norm(pts - np.roll(pts, 1, axis=0), axis=1) > _EPS
    if not keep.any():
        keep[0] = True
    pts = pts[keep]
    if len(pts) < 3:
        raise InvalidPolygon(f"polygon has {len(pts)} distinct vertices: at least 3 are needed")
    crossing = _first_self_intersection(pts)
    if crossing is not None:
        i, j = crossing
        m = len(pts)
        raise InvalidPolygon(
            f"polygon is self-intersecting: edge {i + 1}-{(i + 1) % m + 1} crosses edge {j + 1}-{(j + 1) % m + 1}"
        )
    scale = max(float(np.ptp(pts, axis=0).max()), 1.0)
    if abs(signed_area(pts)) <= _EPS * scale * scale:
        raise InvalidPolygon("polygon has zero area: its vertices are collinear")
    return pts


def signed_area(pts: np.ndarray) -> float:
    """Shoelace area, positive for counter-clockwise vertices."""
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def edges(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points of every edge, the closing edge v_m -> v_1 last."""
    return pts, np.roll(pts, -1, axis=0)


def _first_self_intersection(pts: np.ndarray) -> tuple[int, int] | None:
    """Indices of the first pair of non-adjacent edges that touch or cross, if any."""
    a, b = edges(pts)
    m = len(pts)
    d = b - a

    # Orientation of every end point of edge j against every edge i, all pairs at once.
    def orient(p0: np.ndarray, p1: np.ndarray, q: np.ndarray) -> np.ndarray:
        e = p1 - p0
        return e[:, None, 0] * (q[None, :, 1] - p0[:, None, 1]) - e[:, None, 1] * (q[None, :, 0] - p0[:, None, 0])

    tol = _EPS * max(float(np.abs(pts).max()), 1.0) * max(float(np.linalg.norm(d, axis=1).max()), 1.0)
    o1 = orient(a, b, a)  # o1[i, j]: side of a_j relative to edge i
    o2 = orient(a, b, b)
    straddle_ij = (o1 * o2 <= tol * tol) & ~((np.abs(o1) <= tol) & (np.abs(o2) <= tol))
    cross = straddle_ij & straddle_ij.T
    # Collinear overlaps of non-adjacent edges.
    col = (np.abs(o1) <= tol) & (np.abs(o2) <= tol)
    if col.any():
        t = np.einsum("ik,ijk->ij", d, a[None, :, :] - a[:, None, :]) / np.einsum("ik,ik->i", d, d)[:, None]
        u = np.einsum("ik,ijk->ij", d, b[None, :, :] - a[:, None, :]) / np.einsum("ik,ik->i", d, d)[:, None]
        overlap = col & (np.maximum(t, u) >= -_EPS) & (np.minimum(t, u) <= 1 + _EPS)
        cross |= overlap & overlap.T
    idx = np.arange(m)
    adjacent = (np.abs(idx[:, None] - idx[None, :]) <= 1) | (np.abs(idx[:, None] - idx[None, :]) == m - 1)
    cross &= ~adjacent
    hits = np.argwhere(np.triu(cross))
    if len(hits) == 0:
        return None
    return int(hits[0, 0]), int(hits[0, 1])


def contains(pts: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test for points q (k, 2); boundary points count as inside."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    a, b = edges(pts)
    ax, ay, bx, by = a[:, 0][:, None], a[:, 1][:, None], b[:, 0][:, None], b[:, 1][:, None]
    qx, qy = q[:, 0][None, :], q[:, 1][None, :]
    straddles = (ay > qy) != (by > qy)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (qy - ay) * (bx - ax) / (by - ay)
    inside = (straddles & (qx < x_cross)).sum(axis=0) % 2 == 1
    # Boundary: distance to the nearest edge below a small tolerance.
    d = b - a
    ll = np.maximum((d * d).sum(axis=1), _EPS)[:, None]
    t = np.clip(((qx - ax) * d[:, 0][:, None] + (qy - ay) * d[:, 1][:, None]) / ll, 0.0, 1.0)
    dist = np.hypot(qx - (ax + t * d[:, 0][:, None]), qy - (ay + t * d[:, 1][:, None])).min(axis=0)
    return inside | (dist <= 1e-7 * max(float(np.abs(pts).max()), 1.0))
