"""Inspection requests (SPEC section 5): validation and the area's geometry on the lane pass.

An inspection request names a square area (centre, side ``length``, aligned with the lanes)
and which or how many UAVs to assign. It is inspected on the lane pass in progress: its
along-track extent must still lie ahead of the leader on the current lane. Every rule that
refuses a request raises InspectionRejected with its own ``Rejection`` code; the layout the
assigned UAVs fly is ``formation.inspection_layout``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InspectionRejected, Rejection
from ..coverage.lanes import SweepFrame
from ..mission.polygon import contains
from .law import across_axis
from .progress import LeaderProgress


@dataclass(frozen=True)
class InspectionRequest:
    """What the caller asks for (formation_msgs/srv/RequestInspection)."""

    center: tuple[float, float]
    length: float
    agent_ids: tuple[int, ...] = ()
    count: int = 0


@dataclass(frozen=True)
class InspectionArea:
    """Where the requested square lies relative to the lane pass in progress."""

    center: np.ndarray  # (2,) map frame
    length: float
    offset: float  # d: signed cross-track distance lane centre -> area centre (+ = right of travel)
    side: int  # eta: +1 right of the direction of travel, -1 left
    lane: int
    direction: int  # +1 along the sweep direction, -1 against it
    near_edge: float  # along-track coordinates of the area's edges, in travel order
    far_edge: float


def checked_values(request: InspectionRequest, swath: float) -> tuple[np.ndarray, float]:
    """Centre and length of a request whose numbers are usable (INVALID_VALUE, TOO_LONG)."""
    cx, cy = (float(v) for v in request.center)
    if not (math.isfinite(cx) and math.isfinite(cy)):
        raise InspectionRejected(f"center ({cx}, {cy}) is not finite", Rejection.INVALID_VALUE)
    length = float(request.length)
    if not math.isfinite(length) or length <= 0.0:
        raise InspectionRejected(
            f"length = {length}: the inspection length must be finite and > 0", Rejection.INVALID_VALUE
        )
    if length >= swath:
        raise InspectionRejected(
            f"length = {length} m is not smaller than the surveillance swath L = {swath:.2f} m: "
            "lower the surveillance coverage length instead",
            Rejection.TOO_LONG,
        )
    return np.array([cx, cy]), length


def inspection_area(
    request: InspectionRequest, polygon: np.ndarray, frame: SweepFrame, progress: LeaderProgress, swath: float
) -> InspectionArea:
    """The area of a request on the current lane pass (OUTSIDE_AREA, NOT_ON_LANE, NOT_AHEAD)."""
    center, length = checked_values(request, swath)
    if not contains(polygon, center)[0]:
        raise InspectionRejected(
            f"center ({center[0]:.1f}, {center[1]:.1f}) lies outside the surveillance area", Rejection.OUTSIDE_AREA
        )
    lane_centre = frame.to_map(np.array([progress.along]), np.array([progress.lane_offset]))[0]
    d = float((center - lane_centre) @ across_axis(progress.on_lane_yaw))
    if abs(d) - length / 2.0 >= swath / 2.0:
        raise InspectionRejected(
            f"the area (cross-track offset {d:+.1f} m from lane {progress.lane}'s centre line) does not meet "
            f"the current lane's swath of {swath:.1f} m: request it when its lane is flown",
            Rejection.NOT_ON_LANE,
        )
    along_c, _ = frame.to_local(center[None, :])
    direction = progress.lane_direction
    near = float(along_c[0]) - direction * length / 2.0
    far = float(along_c[0]) + direction * length / 2.0
    if direction * (near - progress.along) < 0.0:
        raise InspectionRejected(
            f"the area is no longer ahead of the leader on lane {progress.lane}: its near edge is "
            f"{direction * (progress.along - near):.1f} m behind it",
            Rejection.NOT_AHEAD,
        )
    return InspectionArea(center, length, d, 1 if d >= 0.0 else -1, progress.lane, direction, near, far)
