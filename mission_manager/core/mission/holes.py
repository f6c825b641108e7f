"""Holes in the surveillance area (SPEC section 11): no-fly zones and no-care zones.

A ``no_fly`` hole (a building, a crowd, an airfield corner) must never have a camera centre
within ``hole_margin`` of it; a ``no_care`` hole (a lake) need not be imaged and may be
overflown. Holes come flat from parameters (``area.holes``, ``area.hole_vertex_counts``,
``area.hole_kinds``) or as the interior rings of an area file, and are checked here: each a
simple polygon, inside the area, none overlapping another. Geometry is exact (shapely).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

from ...errors import HoleProblem, InvalidHoles, MissionError
from ...parameters.holes import HOLE_KINDS, NO_CARE, NO_FLY, hole_rings  # noqa: F401  (the kinds, for the core)
from .polygon import validate_polygon

# A round buffer is drawn as a polygon with this many segments per quarter circle; its
# vertices lie on the circle, so it is grown by 1/cos(pi/(4q)) to contain the true buffer.
QUAD_SEGS = 4


@dataclass(frozen=True)
class Hole:
    """One hole: its ring (k, 2) in `map` metres and its kind."""

    ring: np.ndarray
    kind: str = NO_FLY

    @property
    def no_fly(self) -> bool:
        return self.kind == NO_FLY

    @property
    def shape(self) -> Polygon:
        return Polygon(self.ring)


def holes_from_flat(flat: Sequence[float], counts: Sequence[int], kinds: Sequence[str]) -> tuple[Hole, ...]:
    """Holes from the parameter form (SPEC section 11, ``parameters.holes``); kinds default to no_fly."""
    rings, kinds = hole_rings(flat, counts, kinds)
    return tuple(Hole(r, k) for r, k in zip(rings, kinds, strict=True))


def validate_holes(polygon: np.ndarray, holes: Sequence[Hole]) -> tuple[Hole, ...]:
    """Each hole simple, of a known kind, inside the area and apart from the others; the
    holes with their rings cleaned (see ``validate_polygon``), or InvalidHoles saying which."""
    area = Polygon(polygon)
    out: list[Hole] = []
    for k, hole in enumerate(holes, start=1):
        if hole.kind not in HOLE_KINDS:
            raise InvalidHoles(
                f"hole {k}: kind {hole.kind!r} must be one of {', '.join(HOLE_KINDS)}", HoleProblem.KINDS
            )
        try:
            ring = validate_polygon(hole.ring)
        except MissionError as exc:
            raise InvalidHoles(f"hole {k}: {exc}".replace("polygon", "ring"), HoleProblem.NOT_SIMPLE) from exc
        shape = Polygon(ring)
        if not area.contains(shape):
            outside = shape.difference(area).area
            raise InvalidHoles(
                f"hole {k} is not inside the area ({outside:.1f} m^2 of it outside; it may touch the edge, not cross it)",
                HoleProblem.OUTSIDE,
            )
        for j, other in enumerate(out, start=1):
            if shape.intersects(other.shape):
                raise InvalidHoles(f"holes {j} and {k} overlap or touch: merge them into one", HoleProblem.OVERLAP)
        out.append(Hole(ring, hole.kind))
    if out and required_area(polygon, out).area <= 1e-9 * area.area:
        raise InvalidHoles(
            "the holes cover the whole area: nothing is left to image (a hole may not be the area itself)",
            HoleProblem.NOTHING_LEFT,
        )
    return tuple(out)


def grown(shape, distance: float):
    """``shape`` grown by ``distance`` so that the polygon contains the true (round) buffer."""
    if distance <= 0.0:
        return shape
    return shape.buffer(distance / math.cos(math.pi / (4 * QUAD_SEGS)), quad_segs=QUAD_SEGS)


def no_fly_zone(holes: Sequence[Hole], margin: float):
    """Where no camera centre may be: every no-fly hole grown by the margin (shapely geometry,
    empty without no-fly holes)."""
    parts = [grown(h.shape, margin) for h in holes if h.no_fly]
    return unary_union(parts) if parts else Polygon()


def required_area(polygon: np.ndarray, holes: Sequence[Hole]):
    """What must be imaged: the area minus every hole."""
    area = Polygon(polygon)
    if not holes:
        return area
    return area.difference(unary_union([h.shape for h in holes]))


def no_fly_union(holes: Sequence[Hole]):
    """The no-fly holes themselves as one prepared shapely geometry, or None without any."""
    shapes = [h.shape for h in holes if h.no_fly]
    if not shapes:
        return None
    zone = unary_union(shapes)
    shapely.prepare(zone)
    return zone


def holes_to_flat(holes: Sequence[Hole]) -> tuple[list[float], list[int], list[str]]:
    """The parameter / message form of ``holes``."""
    flat = [float(v) for h in holes for v in np.asarray(h.ring, dtype=float).ravel()]
    return flat, [len(h.ring) for h in holes], [h.kind for h in holes]
