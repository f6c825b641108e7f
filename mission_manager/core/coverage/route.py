"""Shortest paths round an obstacle in the plane (visibility graph): the transits of the line
between cells (SPEC section 11) and the level legs of a join that must keep every UAV clear
of the no-fly holes.

The obstacle is a shapely geometry the path may not enter. Paths run over nodes on the
obstacle grown by 3/4 of ``clearance`` (mitred, so the nodes are the grown corners), and no
edge may cut the obstacle grown by half of it: a path keeps at least ``clearance / 2`` from
the obstacle, and a point ``clearance`` away from it is always a valid end.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union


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


def _graph_tools():
    """scipy's sparse matrix and shortest paths, imported when a router with an obstacle is
    built (a plan with holes is loaded), not at start-up, where scipy.sparse is half of the
    supervisor's and the distance computer's import time, and not at the first route either,
    which the supervisor plans while the setpoint stream runs (a join round a hole)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    return csr_matrix, dijkstra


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
        if self._edges_geom is not None:
            shapely.prepare(self._edges_geom)
        self._clearance = clearance
        self._graph_tools = _graph_tools() if self.geometry is not None else None
        self._nodes: np.ndarray | None = None
        self._visible: np.ndarray | None = None  # (k, k) node-to-node edges that keep clear

    def clear(self, p: np.ndarray, q: np.ndarray) -> bool:
        """Whether the straight line p -> q keeps clear."""
        return bool(self.clear_from(np.asarray(p, float), np.asarray(q, float)[None, :])[0])

    def clear_from(self, p: np.ndarray, qs: np.ndarray) -> np.ndarray:
        """Whether each straight line p -> qs[k] keeps clear (one vectorised shapely call)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, 2)
        if self._edges_geom is None or len(qs) == 0:
            return np.ones(len(qs), dtype=bool)
        lines = shapely.linestrings(np.stack([np.broadcast_to(np.asarray(p, float), qs.shape), qs], axis=1))
        return ~shapely.intersects(self._edges_geom, lines)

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

    def _node_graph(self) -> np.ndarray:
        """Which node-to-node edges keep clear, computed once per router (every route shares it)."""
        if self._visible is None:
            nodes = self.nodes()
            k = len(nodes)
            visible = np.zeros((k, k), dtype=bool)
            for i in range(k - 1):
                visible[i, i + 1 :] = self.clear_from(nodes[i], nodes[i + 1 :])
            self._visible = visible | visible.T
        return self._visible

    def route(self, p: np.ndarray, q: np.ndarray) -> list[np.ndarray]:
        """Interior points of the shortest clear path p -> q ([] when the straight line is
        clear); raises NoRoute when there is none."""
        p, q = np.asarray(p, float), np.asarray(q, float)
        if self.clear(p, q):
            return []
        nodes = self.nodes()
        pts = np.vstack([p, q, nodes])
        k = len(pts)
        visible = np.zeros((k, k), dtype=bool)
        visible[2:, 2:] = self._node_graph()
        visible[0, 2:] = self.clear_from(p, nodes)
        visible[1, 2:] = self.clear_from(q, nodes)
        visible[2:, 0], visible[2:, 1] = visible[0, 2:], visible[1, 2:]
        weight = np.where(visible, np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)), 0.0)
        csr_matrix, dijkstra = self._graph_tools  # set: a way that is not clear has an obstacle
        dist, prev = dijkstra(csr_matrix(weight), indices=0, return_predecessors=True)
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
