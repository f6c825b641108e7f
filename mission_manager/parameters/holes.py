"""The holes' parameter forms, read the one way the planner and the independent monitor both
use (SPEC section 11): ``area.holes`` (flat x, y pairs), ``area.hole_vertex_counts`` (vertices
per hole) and ``area.hole_kinds`` (one per hole, or none: all no_fly), or the interior rings
of an area file with the kinds it names. Only the form is checked here (counts, lengths); the
geometry (simple, inside, apart) is the planner's (``core.mission.holes.validate_holes``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import HoleProblem, InvalidHoles

NO_FLY = "no_fly"
NO_CARE = "no_care"
HOLE_KINDS = (NO_FLY, NO_CARE)


def hole_rings(
    flat: Sequence[float], counts: Sequence[int], kinds: Sequence[str]
) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """The rings (k_i, 2) and kinds of the flat parameter form; InvalidHoles for a form that
    does not split into holes, or kinds that are not one per hole."""
    values = [float(v) for v in flat]
    counts = [int(c) for c in counts]
    if not values and not counts:
        if kinds:
            raise InvalidHoles(f"area.hole_kinds has {len(kinds)} entries but there are no holes", HoleProblem.KINDS)
        return (), ()
    if len(values) % 2:
        raise InvalidHoles(
            f"area.holes has {len(values)} numbers: it must be flat pairs [x1, y1, ...]", HoleProblem.COUNTS
        )
    if any(c < 3 for c in counts) or sum(counts) != len(values) // 2:
        raise InvalidHoles(
            f"area.hole_vertex_counts = {counts} must be at least 3 per hole and add up to the "
            f"{len(values) // 2} vertices of area.holes",
            HoleProblem.COUNTS,
        )
    kinds = tuple(kinds) or (NO_FLY,) * len(counts)
    if len(kinds) != len(counts):
        raise InvalidHoles(
            f"area.hole_kinds has {len(kinds)} entries for {len(counts)} holes: one per hole, or none (all no_fly)",
            HoleProblem.KINDS,
        )
    pts = np.asarray(values).reshape(-1, 2)
    ends = np.cumsum(counts)
    return tuple(pts[e - c : e].copy() for c, e in zip(counts, ends, strict=True)), kinds


def file_hole_kinds(given: Sequence[str], in_file: Sequence[str], holes: int, path: str) -> tuple[str, ...]:
    """The kinds of an area file's ``holes`` interior rings: ``area.hole_kinds`` if given, else
    the file's own, else all no_fly; InvalidHoles unless one per hole."""
    kinds = tuple(given) or tuple(in_file) or (NO_FLY,) * holes
    if len(kinds) != holes:
        raise InvalidHoles(
            f"area.hole_kinds has {len(kinds)} entries for the {holes} holes of {path}", HoleProblem.KINDS
        )
    return kinds
