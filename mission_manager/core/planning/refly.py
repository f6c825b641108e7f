"""Re-fly: a follow-up mission over the gap polygons only (SPEC section 9).

Every gap is swept by a short boustrophedon along the area's own lane axis (gaps left by a
dropout are strips along the lanes, and one lane axis keeps the formation frame of the plan).
The swath is sized to the gaps: a gap of width w across track needs n = ceil(w / L) lanes of
the surveillance swath L; flown with n lanes of w / n it is covered as well, lower and finer.
One swath serves the whole plan, L_r = max over the gaps of w / n (never above L, so the GSD
bound holds; never so low that limits.min_altitude breaks), so no gap gets more lanes than L
would give it. Lanes alternate direction over the whole plan (that is what makes them lanes
for the trajectory optimiser); the order of the gaps and which side of each is flown first are
chosen to keep the transit between gaps short: as ``order`` does for
any blocks of lanes.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.ops import unary_union

from ...atomic import atomic_write
from ...errors import ErrorCode, InvalidPolygon, MissionError
from ..coverage.cells import plan_cells
from ..coverage.lanes import CoveragePlan, Lane, SweepFrame, lane_headings, lane_stations, strip_intervals, sweep_frame
from ..coverage.order import LaneBlock, Order, order_blocks
from ..mission.polygon import signed_area
from .config import MissionConfig, mission_config
from .plan import MissionPlan, plan_mission


class GapsFileError(MissionError):
    """A gaps file that cannot be read (what is wrong, and where)."""

    code = ErrorCode.GAPS_FILE


def read_gaps(path: Path) -> list[np.ndarray]:
    """The gap rings (k, 2) of a GAPS.json: {"frame": "map", "polygons": [[[x, y], ...], ...]}."""
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise GapsFileError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    except json.JSONDecodeError as exc:
        raise GapsFileError(f"{path}: not JSON: {exc}") from exc
    return gaps_from_document(doc, str(path))


def gaps_from_document(doc: Any, where: str = "gaps") -> list[np.ndarray]:
    if not isinstance(doc, dict) or "polygons" not in doc:
        raise GapsFileError(f'{where}: expected an object with "frame" and "polygons"')
    if doc.get("frame", "map") != "map":
        raise GapsFileError(f'{where}: frame {doc.get("frame")!r}: gaps must be in "map"')
    rings = []
    for k, ring in enumerate(doc["polygons"]):
        try:
            pts = np.asarray(ring, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GapsFileError(f"{where}: polygon {k} is not a list of [x, y]") from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3 or not np.isfinite(pts).all():
            raise GapsFileError(f"{where}: polygon {k} needs at least 3 finite [x, y] vertices")
        rings.append(pts)
    return rings


GapLanes = LaneBlock  # the lanes of one gap
NARROWER = 6  # re-fly swaths tried beside holes: L_r, L_r / 2, ..., L_r / NARROWER


def gap_width(ring: np.ndarray, frame: SweepFrame) -> float:
    _, across = frame.to_local(ring)
    return float(across.max() - across.min())


def refly_swath(rings: list[np.ndarray], frame: SweepFrame, swath: float, min_swath: float) -> float:
    """L_r: the largest w / ceil(w / L) over the gaps, clamped to [min_swath, L]."""
    best = 0.0
    for ring in rings:
        w = gap_width(ring, frame)
        if w > 0.0:
            best = max(best, w / math.ceil(w / swath - 1e-9))
    return float(min(swath, max(best, min_swath)))


def gap_lanes(ring: np.ndarray, frame: SweepFrame, swath: float) -> GapLanes | None:
    """Lanes of width ``swath`` covering ``ring`` across track, centred on it."""
    along, across = frame.to_local(ring)
    c_lo, c_hi = float(across.min()), float(across.max())
    n = max(1, math.ceil((c_hi - c_lo) / swath - 1e-9))
    c0 = 0.5 * (c_lo + c_hi) - 0.5 * n * swath
    offsets, extents = [], []
    tol = 1e-9 * max(1.0, float(np.abs(along).max()), float(np.abs(across).max()))
    for k in range(n):
        iv = strip_intervals(along, across, c0 + k * swath, c0 + (k + 1) * swath, tol)
        if iv:
            offsets.append(c0 + (k + 0.5) * swath)
            extents.append((iv[0][0], iv[-1][1]))
    if not offsets:
        return None
    return GapLanes(np.array(offsets), np.array(extents, dtype=float))


def order_gaps(lanes: list[GapLanes]) -> Order:
    """The visiting order [(gap, reverse)] with the shortest transit found (see ``order``)."""
    return order_blocks(lanes)


def refly_coverage(rings: list[np.ndarray], frame: SweepFrame, swath: float, spacing: float) -> CoveragePlan:
    """Boustrophedon waypoints over the gaps only, in the order of ``order_gaps``."""
    lanes_of = [gap_lanes(r, frame, swath) for r in rings]
    kept = [g for g in lanes_of if g is not None]
    if not kept:
        raise InvalidPolygon("no gap polygon gives a lane: nothing to re-fly")
    order = order_gaps(kept)
    pts_a, pts_c, lane_ids, lanes = [], [], [], []
    first = 0
    for gap, rev in order:
        g = kept[gap]
        idx = np.arange(len(g.offsets))[::-1] if rev else np.arange(len(g.offsets))
        for k in idx:
            index = len(lanes)
            direction = 1 if index % 2 == 0 else -1
            lo, hi = g.extents[k]
            a = lane_stations(((lo, hi),), spacing, direction)
            pts_a.append(a)
            pts_c.append(np.full(a.size, g.offsets[k]))
            lane_ids.append(np.full(a.size, index))
            lanes.append(Lane(index, float(g.offsets[k]), direction, ((float(lo), float(hi)),), first, a.size))
            first += a.size
    a, c, lane_of = np.concatenate(pts_a), np.concatenate(pts_c), np.concatenate(lane_ids)
    xy = frame.to_map(a, c)
    headings = lane_headings(frame, lanes, lane_of)
    return CoveragePlan(None, frame, float(swath), float(spacing), tuple(lanes), xy, headings, lane_of)


def refly_inputs(values: Mapping[str, Any], rings: list[np.ndarray]) -> tuple[MissionConfig, CoveragePlan]:
    """The configuration of the re-fly (L = L_r) and its waypoints over ``rings``, for the
    mission of the parameter ``values`` (the area's lane axis, its envelope and camera)."""
    base = mission_config(values)
    rings = [r for r in rings if abs(signed_area(np.asarray(r, dtype=float))) > 1e-9]
    if not rings:
        raise InvalidPolygon("every gap polygon has zero area: nothing to re-fly")
    frame = sweep_frame(base.polygon)
    line, env, n = base.geometry.line, base.geometry.envelope, base.fleet_size
    min_swath = n * float(line.share(env.min_altitude)) if env.min_altitude > 0.0 else 1e-3 * base.swath
    swath = refly_swath(rings, frame, base.swath, min_swath)
    if base.geometry.holes:
        return _refly_with_holes(values, rings, frame, swath, min_swath)
    refly = {**values, "quality.coverage_length": swath, "quality.gsd": 0.0}
    config = mission_config(refly)
    return config, refly_coverage(rings, frame, swath, config.spacing)


def _refly_with_holes(
    values: Mapping[str, Any], rings: list[np.ndarray], frame: SweepFrame, swath: float, min_swath: float
) -> tuple[MissionConfig, CoveragePlan]:
    """Holes (SPEC section 11): the gaps are covered as cells of the area, so the line keeps
    clear of the no-fly holes in the re-fly as in the mission. Where the line of L_r cannot
    reach a gap without a camera entering a margin (a corridor between two holes), a narrower
    line flying lower can: L_r, L_r / 2, ... down to limits.min_altitude's swath, the widest
    that leaves nothing outside the margin bands (or else the one that leaves least)."""
    region = unary_union([Polygon(r).buffer(0) for r in rings])
    best = None
    for k in range(1, NARROWER + 1):
        width = swath / k
        if width < min_swath * (1.0 - 1e-9):
            break
        try:
            config = mission_config({**values, "quality.coverage_length": width, "quality.gsd": 0.0})
        except MissionError:
            continue
        try:
            coverage, cells = plan_cells(config.geometry, config.spacing, frame, region=region)
        except InvalidPolygon:
            continue  # no lane of this width keeps clear: try a narrower line
        if best is None or cells.residual.area < best[0] - 1.0:
            best = (cells.residual.area, config, coverage)
        if cells.residual.area < 1.0:
            break
    if best is None:
        raise InvalidPolygon(
            f"no line between {min_swath:.1f} m and {swath:.1f} m wide (limits.min_altitude, the envelope) reaches the "
            "gaps without a camera within area.hole_margin of a no-fly hole: they lie between holes closer than that"
        )
    return best[1], best[2]


def values_digest(values: Mapping[str, Any]) -> str:
    """sha256 of parameter values (sorted, JSON): the area plan a re-fly record belongs to."""
    canonical = json.dumps({k: values[k] for k in sorted(values)}, sort_keys=True, default=list)
    return hashlib.sha256(canonical.encode()).hexdigest()


def write_refly_record(path: Path, values: Mapping[str, Any], rings: list[np.ndarray]) -> None:
    """Keep the gaps a re-fly was planned over, with the parameters it was planned for, so a
    restarted coverage_planner plans the same re-fly again (the same plan id)."""
    doc = {
        "version": 1,
        "values_digest": values_digest(values),
        "frame": "map",
        "polygons": [np.asarray(r, dtype=float).tolist() for r in rings],
    }
    atomic_write(path, json.dumps(doc))


def read_refly_record(path: Path, values: Mapping[str, Any]) -> tuple[list[np.ndarray] | None, str]:
    """The recorded gaps when the record belongs to these parameters, else None; and why."""
    if not path.exists():
        return None, f"no re-fly recorded in {path}"
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise GapsFileError(f"{path}: unreadable re-fly record: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("version") != 1:
        raise GapsFileError(f"{path}: not a re-fly record (version 1)")
    if doc.get("values_digest") != values_digest(values):
        return None, f"the re-fly recorded in {path} was planned for other parameters: planning the area"
    return gaps_from_document(doc, str(path)), f"re-fly of {len(doc['polygons'])} gaps restored from {path}"


def plan_refly(values: Mapping[str, Any], rings: list[np.ndarray], sample_dt: float = 1.0) -> MissionPlan:
    """The follow-up mission over ``rings`` for the mission of the parameter ``values``."""
    config, coverage = refly_inputs(values, rings)
    return plan_mission(config, sample_dt, coverage)
