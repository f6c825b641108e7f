"""Where the leader is on its coverage pattern, read off the leader reference alone.

The mode supervisor and the simulators know the mission only through the published leader
trajectory (its polynomial, the lane of every segment and the lane axis), so lane, along-track
position and formation frame are derived from that, never from the planner's internals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..coverage.lanes import SweepFrame
from ..trajectory.polynomial import PiecewisePolynomial
from ..trajectory.respace import blend_at, line_yaw


class Reference(Protocol):
    """What a consumer of the leader trajectory has: formation_msgs/PolynomialTrajectory."""

    polynomial: PiecewisePolynomial
    segment_lanes: np.ndarray
    lane_axis_yaw: float
    segment_axes: np.ndarray | None  # the line's axis at the end of each segment; None: lane_axis_yaw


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
    # psi_f while the lane itself is flown (after a turn on its transit); None: formation_yaw
    lane_yaw: float | None = None

    @property
    def on_lane_yaw(self) -> float:
        """psi_f on the lane: the frame an inspection's side and offset are measured in."""
        return self.formation_yaw if self.lane_yaw is None else self.lane_yaw


@dataclass(frozen=True)
class LeaderReference:
    """A leader reference as received over ROS (no planner internals)."""

    polynomial: PiecewisePolynomial
    segment_lanes: np.ndarray
    lane_axis_yaw: float
    segment_swaths: np.ndarray | None = None  # L at the end of each segment (core/respace.py); None: uniform
    segment_axes: np.ndarray | None = None  # the line's axis at the end of each segment [rad]; None: lane_axis_yaw

    @property
    def duration(self) -> float:
        return self.polynomial.duration

    def swath_scale(self, t: float | np.ndarray, swath: float) -> float | np.ndarray:
        """L(t) / L: how much narrower than the plan's swath the line flies at t (1 throughout
        without fitted cells)."""
        if self.segment_swaths is None:
            return 1.0 if np.ndim(t) == 0 else np.ones(np.shape(t))
        return blend_at(self.polynomial, self.segment_swaths, t) / swath


def lane_axis(ref: Reference, lane: int) -> float:
    """The axis ``lane`` is swept along (even lanes along it, odd against it): the reference's
    lane axis, or with per-segment axes (cells swept in their own directions) the axis of the
    lane's last segment (a lane is flown at one axis; its holds are on the transit before it)."""
    axes = ref.segment_axes
    if axes is None:
        return float(ref.lane_axis_yaw)
    on = np.flatnonzero(np.asarray(ref.segment_lanes) == lane)
    return float(axes[on[-1]]) if on.size else float(ref.lane_axis_yaw)


def reference_frame(ref: Reference, lane: int = 0) -> SweepFrame:
    """A sweep frame of the reference: origin at its start, along the axis of ``lane``, across
    to the right of it (F's +x)."""
    yaw = lane_axis(ref, lane)
    origin = ref.polynomial.evaluate(0.0)[:2]
    return SweepFrame(origin, np.array([math.cos(yaw), math.sin(yaw)]), np.array([math.sin(yaw), -math.cos(yaw)]))


def formation_yaw(ref: Reference, t: float | np.ndarray, frame: str) -> float | np.ndarray:
    """psi_f: the lane axis (constant, or turning on the holds between cells swept in their own
    directions), or the leader heading psi^d(t) in the paper's 'heading' mode."""
    yaw, _ = line_yaw(ref.polynomial, frame, ref.segment_axes, ref.lane_axis_yaw, t)
    return float(yaw[0]) if np.ndim(t) == 0 else yaw.reshape(np.shape(t))


def lane_at(ref: Reference, t: float) -> int:
    """The lane the leader reference is on (or leads to) at time t: ``leader_progress(...).lane``
    without the rest (the supervisor's snapshot needs only this, on every message)."""
    seg, _ = ref.polynomial.locate_one(float(t))
    return int(ref.segment_lanes[seg])


def leader_progress(ref: Reference, t: float, frame: str, sweep: SweepFrame | None = None) -> LeaderProgress:
    """Lane, along-track position and formation yaw of the leader reference at time t.

    The lane centre is where the current segment ends (on the lane it is on or leads to); the
    lane direction alternates from +1 on lane 0, along each lane's own axis (``sweep``, the
    frame of lane 0, serves only a reference whose lanes share one).
    """
    poly = ref.polynomial
    seg, _ = poly.locate(np.array([t]))
    j = int(seg[0])
    sweep = lane_frame(ref, int(ref.segment_lanes[j]), sweep)
    end = poly.starts[j] + poly.durations[j]
    here = poly.evaluate(t)[:2]
    lane_end = poly.evaluate(end)[:2]
    along, _ = sweep.to_local(here[None, :])
    _, offset = sweep.to_local(lane_end[None, :])
    lane = int(ref.segment_lanes[j])
    return LeaderProgress(
        time=float(t),
        along=float(along[0]),
        lane_offset=float(offset[0]),
        lane_direction=1 if lane % 2 == 0 else -1,
        lane=lane,
        formation_yaw=float(formation_yaw(ref, t, frame)),
        finished=t >= poly.duration,
        lane_yaw=float(
            math.atan2(sweep.along[1], sweep.along[0]) + (math.pi if frame == "heading" and lane % 2 else 0.0)
        ),
    )


def lane_frame(ref: Reference, lane: int, sweep: SweepFrame | None = None) -> SweepFrame:
    """The sweep frame ``lane`` is measured in: ``sweep`` (a cached frame of lane 0) when every
    lane shares lane 0's axis, else the lane's own."""
    if sweep is not None and ref.segment_axes is None:
        return sweep
    return reference_frame(ref, lane)


def lane_span(ref: Reference, lane: int) -> tuple[float, float]:
    """Mission-time interval of the segments of ``lane`` (its transit from the previous lane
    included)."""
    poly = ref.polynomial
    on = np.flatnonzero(np.asarray(ref.segment_lanes) == lane)
    if on.size == 0:
        return math.inf, math.inf
    starts = poly.starts
    return float(starts[on[0]]), float(starts[on[-1]] + poly.durations[on[-1]])


def along_crossing(
    ref: Reference, sweep: SweepFrame, lane: int, along: float, tau_from: float, step: float = 0.5
) -> float:
    """First mission time >= ``tau_from`` on ``lane`` at which the leader's along-track
    coordinate reaches ``along`` in the lane's direction of travel (bracketed on samples
    ``step`` apart, then bisected); inf when the lane pass ends first."""
    _, end = lane_span(ref, lane)
    if not math.isfinite(end) or tau_from >= end:
        return math.inf
    sweep = lane_frame(ref, lane, sweep)
    direction = 1 if lane % 2 == 0 else -1
    t = np.append(np.arange(tau_from, end, step), end)
    a, _ = sweep.to_local(ref.polynomial.evaluate(t)[:, :2])
    ahead = direction * (a - along) >= 0.0
    if ahead[0]:
        return float(tau_from)
    hit = np.flatnonzero(ahead)
    if hit.size == 0:
        return math.inf
    lo, hi = float(t[hit[0] - 1]), float(t[hit[0]])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        a_mid, _ = sweep.to_local(ref.polynomial.evaluate(np.array([mid]))[:, :2])
        if direction * (float(a_mid[0]) - along) >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi


def ahead_of(
    leader_x: float, leader_y: float, formation_yaw: float, lane: int, distance: float, across: float
) -> tuple[float, float]:
    """A point ``distance`` ahead of the leader on its lane, ``across`` right of the lane axis
    (F's +x); lanes alternate, even ones flown along the lane axis. Where an inspection of the
    area ahead goes (the export's, the demo's and the tests' requests)."""
    direction = 1 if lane % 2 == 0 else -1
    return (
        leader_x + direction * distance * math.cos(formation_yaw) + across * math.sin(formation_yaw),
        leader_y + direction * distance * math.sin(formation_yaw) - across * math.cos(formation_yaw),
    )
