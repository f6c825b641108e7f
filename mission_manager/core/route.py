"""Shortest paths round an obstacle in the plane (visibility graph): the transits of the line
between cells (SPEC section 11) and the level legs of a join that must keep every UAV clear
of the no-fly holes.

The obstacle is a shapely geometry the path may not enter. Paths run over nodes on the
obstacle grown by 3/4 of ``clearance`` (mitred, so the nodes are the grown corners), and no
edge may cut the obstacle grown by half of it: a path keeps at least ``clearance / 2`` from
the obstacle, and a point ``clearance`` away from it is always a valid end.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union
from shapely.prepared import prep


def parts(geom) -> list[Polygon]:
    """The non-empty polygons of a (multi)polygon or collection."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def filled(geom):
    """``geom`` with the holes of its polygons filled (a pocket it encloses counts as inside)."""
    if geom.is_empty:
        return geom
    return unary_union([Polygon(p.exterior) for p in parts(geom)])


class NoRoute(ValueError):
    """No path between the two points keeps clear of the obstacle (it closes the way, or an end
    lies inside it)."""


class Router:
    """Shortest paths that keep ``clearance / 2`` from ``obstacle`` (see the module doc)."""

    def __init__(self, obstacle, clearance: float) -> None:
        self.geometry = None if obstacle is None or obstacle.is_empty else filled(obstacle)
        self._edges_geom = (
            filled(self.geometry.buffer(0.5 * clearance, quad_segs=2)) if self.geometry is not None else None
        )
        self._edges = prep(self._edges_geom) if self._edges_geom is not None else None
        self._clearance = clearance
        self._nodes: np.ndarray | None = None

    def clear(self, p: np.ndarray, q: np.ndarray) -> bool:
        """Whether the straight line p -> q keeps clear."""
        return self._edges is None or not self._edges.intersects(LineString([p, q]))

    def nodes(self) -> np.ndarray:
        """The graph's nodes (k, 2): the corners of the obstacle grown by 3/4 of the clearance."""
        if self._nodes is None:
            if self.geometry is None:
                self._nodes = np.zeros((0, 2))
            else:
                grown = self.geometry.buffer(0.75 * self._clearance, quad_segs=2, join_style="mitre")
                rings = [np.asarray(r.coords)[:-1] for g in parts(grown) for r in (g.exterior, *g.interiors)]
                self._nodes = np.vstack(rings) if rings else np.zeros((0, 2))
        return self._nodes

    def route(self, p: np.ndarray, q: np.ndarray) -> list[np.ndarray]:
        """Interior points of the shortest clear path p -> q ([] when the straight line is
        clear); raises NoRoute when there is none."""
        if self.clear(p, q):
            return []
        pts = np.vstack([np.asarray(p, float), np.asarray(q, float), self.nodes()])
        k = len(pts)
        dist = np.full(k, math.inf)
        prev = np.full(k, -1)
        dist[0] = 0.0
        heap = [(0.0, 0)]
        seen = np.zeros(k, dtype=bool)
        while heap:
            d, i = heapq.heappop(heap)
            if seen[i]:
                continue
            seen[i] = True
            if i == 1:
                break
            step = np.hypot(*(pts - pts[i]).T)
            for j in np.flatnonzero(~seen & (d + step < dist)):
                if not self.clear(pts[i], pts[j]):
                    continue
                dist[j] = d + step[j]
                prev[j] = i
                heapq.heappush(heap, (float(dist[j]), int(j)))
        if not math.isfinite(dist[1]):
            raise NoRoute("no clear path: the obstacle closes the way or an end lies inside it")
        path = []
        i = int(prev[1])
        while i > 0:
            path.append(pts[i])
            i = int(prev[i])
        return path[::-1]


def densify(points: list[np.ndarray], spacing: float) -> np.ndarray:
    """A polyline with points at most ``spacing`` apart (its vertices kept)."""
    out = [np.asarray(points[0], float)]
    for p, q in itertools.pairwise(points):
        n = max(1, math.ceil(float(np.hypot(*(q - p))) / spacing - 1e-9))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.extend(p + t * (q - p))
    return np.array(out)
