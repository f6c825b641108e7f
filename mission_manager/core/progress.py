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

from .coverage import SweepFrame
from .modes import LeaderProgress
from .polynomial import PiecewisePolynomial


class Reference(Protocol):
    """What a consumer of the leader trajectory has: formation_msgs/PolynomialTrajectory."""

    polynomial: PiecewisePolynomial
    segment_lanes: np.ndarray
    lane_axis_yaw: float


@dataclass(frozen=True)
class LeaderReference:
    """A leader reference as received over ROS (no planner internals)."""

    polynomial: PiecewisePolynomial
    segment_lanes: np.ndarray
    lane_axis_yaw: float

    @property
    def duration(self) -> float:
        return self.polynomial.duration


def mission_time(ref: Reference, now: float, start: float) -> float:
    """Time on the leader reference at clock time ``now`` for a mission started at ``start``:
    0 before the start, the duration after the end (the reference holds its end points)."""
    return min(max(0.0, now - start), ref.polynomial.duration)


def reference_frame(ref: Reference) -> SweepFrame:
    """A sweep frame of the reference: origin at its start, along the lane axis, across to the
    right of it (F's +x)."""
    yaw = ref.lane_axis_yaw
    origin = ref.polynomial.evaluate(0.0)[:2]
    return SweepFrame(origin, np.array([math.cos(yaw), math.sin(yaw)]), np.array([math.sin(yaw), -math.cos(yaw)]))


def formation_yaw(ref: Reference, t: float | np.ndarray, frame: str) -> float | np.ndarray:
    """psi_f: the lane axis (fixed), or the leader heading psi^d(t) in the paper's 'heading' mode."""
    if frame == "heading":
        yaw = ref.polynomial.evaluate(t)[..., 3]
        return float(yaw) if np.ndim(yaw) == 0 else yaw
    return ref.lane_axis_yaw if np.ndim(t) == 0 else np.full(np.shape(t), ref.lane_axis_yaw)


def leader_progress(ref: Reference, t: float, frame: str, sweep: SweepFrame | None = None) -> LeaderProgress:
    """Lane, along-track position and formation yaw of the leader reference at time t.

    The lane centre is where the current segment ends (on the lane it is on or leads to); the
    lane direction alternates from +1 on lane 0.
    """
    sweep = sweep or reference_frame(ref)
    poly = ref.polynomial
    seg, _ = poly.locate(np.array([t]))
    j = int(seg[0])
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
    )
