"""Surveillance / inspection modes (SPEC section 5, paper section III).

An inspection request names a square area (centre, side ``length``, aligned with the lanes)
and which or how many UAVs to assign. It is inspected on the lane pass in progress: the
assigned UAVs descend to cover just the area, the unassigned ones spread to close the gap,
and once the leader's along-track position has passed the area's far edge the formation
returns to surveillance. ``plan_inspection`` validates a request and predicts the layout;
``Supervisor`` is the state machine. Every rejection raises InspectionRejected with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .camera import Camera
from .coverage import SweepFrame
from .errors import InspectionRejected
from .formation import Layout, across_axis, surveillance_layout
from .polygon import contains


class Mode(IntEnum):
    """Values shared with formation_msgs MissionState.MODE_*."""

    IDLE = 0
    SURVEILLANCE = 1
    INSPECTION = 2
    COMPLETE = 3


@dataclass(frozen=True)
class InspectionRequest:
    """What the caller asks for (formation_msgs/srv/RequestInspection)."""

    center: tuple[float, float]
    length: float
    agent_ids: tuple[int, ...] = ()
    count: int = 0


@dataclass(frozen=True)
class MissionContext:
    """What the rules need to know about the mission, fixed while it runs."""

    polygon: np.ndarray
    frame: SweepFrame
    camera: Camera
    fleet_size: int
    swath: float  # L
    min_altitude: float = 0.0  # 0 = no bound
    max_altitude: float = 0.0  # 0 = no bound
    gap_rule: bool = True  # False: the paper's eq. (9) (may leave a gap inside the swath)
    lead_distance: float = 0.0  # > 0: start the transition this far before the area


@dataclass(frozen=True)
class LeaderProgress:
    """Where the leader reference is: its lane and along-track position."""

    time: float
    along: float  # along-track coordinate in the sweep frame [m]
    lane_offset: float  # cross-track coordinate of the lane centre line [m]
    lane_direction: int  # +1 along the sweep direction, -1 against it
    lane: int
    formation_yaw: float  # psi_f now (lane axis, or the heading in 'heading' mode)
    finished: bool = False


@dataclass(frozen=True)
class Inspection:
    """An accepted request and the layout it leads to."""

    id: int
    center: np.ndarray
    length: float
    side: int  # eta
    offset: float  # d: signed cross-track distance lane centre -> area centre [m]
    assigned_ids: tuple[int, ...]
    lane: int
    direction: int
    near_edge: float  # along-track coordinates of the area's edges, in travel order
    far_edge: float
    layout: Layout

    def altitudes(self, camera: Camera) -> np.ndarray:
        return np.asarray(camera.altitude(self.layout.targets), dtype=float)

    def gsd(self, camera: Camera) -> np.ndarray:
        return np.asarray(camera.gsd(self.layout.targets), dtype=float)


def _reject(reason: str) -> None:
    raise InspectionRejected(reason)


def _assigned_block(
    request: InspectionRequest, n: int, side: int, near_share: float, far_share: float
) -> tuple[int, int]:
    """0-based first index and size of the contiguous assigned block along +x of F."""
    if request.agent_ids:
        ids = sorted(request.agent_ids)
        if len(set(ids)) != len(ids):
            _reject(f"agent_ids {list(request.agent_ids)} name an agent twice")
        unknown = [i for i in ids if not 1 <= i <= n]
        if unknown:
            _reject(f"agent_ids {unknown} unknown: the fleet has agents 1..{n}")
        if ids[-1] - ids[0] + 1 != len(ids):
            _reject(f"agent_ids {ids} are not contiguous: the assigned UAVs must be neighbours in the line")
        first, size = ids[0] - 1, len(ids)
        if size >= n:
            _reject(f"agent_ids assign all {n} UAVs: at least one must stay unassigned to close the gap")
    else:
        size = int(request.count)
        if size < 1:
            _reject("neither agent_ids nor a count >= 1 given: nobody to assign")
        if size >= n:
            _reject(f"count = {size} would assign all {n} UAVs: at least one must stay unassigned to close the gap")
        free = n - size
        if near_share > 0.0:
            if free < 2:
                _reject(
                    f"the area lies inside the swath: closing the gaps on both sides needs 2 "
                    f"unassigned UAVs, assigning {size} of {n} leaves {free}"
                )
            n_near = int(np.clip(round(free * near_share / (near_share + far_share)), 1, free - 1))
        else:
            n_near = 0
        n_low = n_near if side < 0 else free - n_near  # agents left of the block along +x
        first = n_low
    return first, size


def plan_inspection(
    request: InspectionRequest, context: MissionContext, progress: LeaderProgress, inspection_id: int
) -> Inspection:
    """Validate ``request`` against the running mission and predict its layout."""
    cx, cy = (float(v) for v in request.center)
    if not (math.isfinite(cx) and math.isfinite(cy)):
        _reject(f"center ({cx}, {cy}) is not finite")
    length = float(request.length)
    if not math.isfinite(length) or length <= 0.0:
        _reject(f"length = {length}: the inspection length must be finite and > 0")
    L, n = context.swath, context.fleet_size
    if length >= L:
        _reject(
            f"length = {length} m is not smaller than the surveillance swath L = {L:.2f} m: "
            "lower the surveillance coverage length instead"
        )
    center = np.array([cx, cy])
    if not contains(context.polygon, center)[0]:
        _reject(f"center ({cx:.1f}, {cy:.1f}) lies outside the surveillance area")

    frame = context.frame
    x_axis = across_axis(progress.formation_yaw)
    lane_centre = frame.to_map(np.array([progress.along]), np.array([progress.lane_offset]))[0]
    d = float((center - lane_centre) @ x_axis)
    if abs(d) - length / 2.0 >= L / 2.0:
        _reject(
            f"the area (cross-track offset {d:+.1f} m from lane {progress.lane}'s centre line) does "
            f"not meet the current lane's swath of {L:.1f} m: request it when its lane is flown"
        )
    along_c, _ = frame.to_local(center[None, :])
    direction = progress.lane_direction
    near = float(along_c[0]) - direction * length / 2.0
    far = float(along_c[0]) + direction * length / 2.0
    if direction * (near - progress.along) < 0.0:
        _reject(
            f"the area is no longer ahead of the leader on lane {progress.lane}: its near edge is "
            f"{direction * (progress.along - near):.1f} m behind it"
        )

    side = 1 if d >= 0.0 else -1
    dist = abs(d)
    far_share = dist - length / 2.0 + L / 2.0  # far edge -> area
    near_share = max(0.0, L / 2.0 - (dist + length / 2.0)) if context.gap_rule else 0.0
    first, size = _assigned_block(request, n, side, near_share, far_share)
    low, high = first, n - first - size  # agents left / right of the block
    n_far, n_near = (low, high) if side > 0 else (high, low)
    if n_far < 1:
        _reject(
            f"the assigned UAVs {list(range(first + 1, first + size + 1))} leave nobody on the far "
            "side of the area to cover the rest of the swath"
        )
    if near_share > 1e-9 and n_near < 1:
        _reject(
            f"the area lies inside the swath ({near_share:.1f} m left beyond it): assign a block "
            "with at least one unassigned UAV on its inspection side, or let count choose"
        )
    if near_share <= 1e-9 and n_near > 0:
        _reject(
            f"agent_ids are not contiguous at the inspection side ({'right' if side > 0 else 'left'}): "
            f"the area reaches the swath edge, so the assigned block must end at agent "
            f"{n if side > 0 else 1}"
        )
    targets = np.empty(n)
    assigned = np.zeros(n, dtype=bool)
    assigned[first : first + size] = True
    targets[assigned] = length / size
    far_idx = np.arange(0, first) if side > 0 else np.arange(first + size, n)
    near_idx = np.arange(first + size, n) if side > 0 else np.arange(0, first)
    targets[far_idx] = far_share / max(n_far, 1)
    if n_near:
        targets[near_idx] = near_share / n_near
    altitudes = np.asarray(context.camera.altitude(targets), dtype=float)
    if context.max_altitude > 0.0 and altitudes.max() > context.max_altitude:
        i = int(np.argmax(altitudes))
        _reject(
            f"agent {i + 1} would fly at {altitudes[i]:.1f} m, above limits.max_altitude = {context.max_altitude:.1f} m"
        )
    if context.min_altitude > 0.0 and altitudes.min() < context.min_altitude:
        i = int(np.argmin(altitudes))
        _reject(
            f"agent {i + 1} would fly at {altitudes[i]:.1f} m, below limits.min_altitude = {context.min_altitude:.1f} m"
        )
    ids = tuple(range(first + 1, first + size + 1))
    return Inspection(
        inspection_id,
        center,
        length,
        side,
        d,
        ids,
        progress.lane,
        direction,
        near,
        far,
        Layout(targets, assigned, side),
    )


@dataclass
class Supervisor:
    """The mode state machine: IDLE -> SURVEILLANCE <-> INSPECTION -> COMPLETE."""

    context: MissionContext
    mode: Mode = Mode.IDLE
    inspection: Inspection | None = None
    last_rejection: str = ""
    inspections: int = 0
    layout: Layout = field(init=False)

    def __post_init__(self) -> None:
        self.layout = surveillance_layout(self.context.fleet_size, self.context.swath)

    def start(self) -> None:
        """A leader trajectory is available: the mission runs (again) from surveillance."""
        self.mode = Mode.SURVEILLANCE
        self.inspection = None
        self.layout = surveillance_layout(self.context.fleet_size, self.context.swath, self.layout.side)

    def request(self, request: InspectionRequest, progress: LeaderProgress | None) -> Inspection:
        """Accept a request (mode INSPECTION) or raise InspectionRejected; nothing changes on
        rejection but ``last_rejection``. ``progress`` is None only while no mission runs."""
        try:
            if self.mode is Mode.IDLE or progress is None:
                _reject("no mission is running yet: the leader trajectory has not arrived")
            if self.mode is Mode.COMPLETE or progress.finished:
                _reject("the mission is complete: nothing left to inspect")
            if self.inspection is not None:
                _reject(
                    f"inspection {self.inspection.id} is still running: one at a time, cancel it "
                    "(mission/cancel_inspection) or wait until it is covered"
                )
            planned = plan_inspection(request, self.context, progress, self.inspections + 1)
        except InspectionRejected as exc:
            self.last_rejection = str(exc)
            raise
        self.inspections += 1
        self.inspection = planned
        self.last_rejection = ""
        self.mode = Mode.INSPECTION
        self.update(progress)
        return planned

    def cancel(self) -> str:
        """Abort the running inspection and return to surveillance; the reply text."""
        if self.inspection is None:
            return "no inspection is running"
        done = self.inspection.id
        self._finish()
        return f"inspection {done} cancelled, back to surveillance"

    def _finish(self) -> None:
        side = self.inspection.side if self.inspection else self.layout.side
        self.inspection = None
        self.mode = Mode.SURVEILLANCE
        self.layout = surveillance_layout(self.context.fleet_size, self.context.swath, side)

    def update(self, progress: LeaderProgress) -> None:
        """Advance with the leader: start the transition, finish the inspection, end the mission."""
        if self.mode is Mode.IDLE:
            return
        insp = self.inspection
        if insp is not None:
            passed = insp.direction * (progress.along - insp.far_edge) > 0.0
            if progress.lane != insp.lane or passed or progress.finished:
                self._finish()
            elif insp.direction * (insp.near_edge - progress.along) <= self.context.lead_distance or (
                self.context.lead_distance <= 0.0
            ):
                self.layout = insp.layout
        if progress.finished:
            self.mode = Mode.COMPLETE
