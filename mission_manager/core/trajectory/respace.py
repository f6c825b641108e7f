"""The line's coverage length and axis along a plan (SPEC section 11: a swath fitted to each
cell, each cell swept in its own direction).

A cell narrower than a whole number of swaths L is flown by a narrower line L_c = w / n that
flies lower (finer GSD): its n lanes then tile it edge to edge. A cell may also be swept along
its own longest edge, so the line's axis (F's +y, ``formation.frame: lane_axis``) turns between
cells. The coverage planner names every lane's swath (``MissionGeometry.lane_swaths``) and axis
(``MissionGeometry.lane_axes``), and a **re-space point** on each transit between lanes of
different swaths or axes (``MissionGeometry.respace``: waypoint indices), placed where the line
clears the no-fly holes at either swath and axis and everything between. The trajectory
optimiser brings the leader to rest there and inserts a **hold**: a segment during which the
leader stays still and the line narrows, widens and turns about it, every length and the axis
following the minimum-jerk shape in time (so every setpoint stays continuous with its first two
derivatives), as fast as the agents' speed, acceleration, climb and descent bounds allow. The
trajectory carries the swath and the axis at the end of every segment (``segment_swaths``,
``segment_axes``); between two holds they are constant, and on a hold they go from the one
before to its own. Every consumer evaluates the same ``blend_at``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ...errors import InvalidPolygon
from ..coverage.lanes import CoveragePlan, axis_headings
from ..mission.camera import LineCamera
from ..mission.envelope import Envelope
from ..mission.geometry import MissionGeometry
from .polynomial import PiecewisePolynomial
from .profile import PEAK_ACCEL, PEAK_SPEED, minimum_jerk

MIN_HOLD = 1.0  # [s] the shortest re-spacing hold


def hold_duration(
    swath_from: float, swath_to: float, fleet_size: int, camera: LineCamera, envelope: Envelope, turn: float = 0.0
) -> float:
    """The shortest minimum-jerk hold from one swath to the other, the axis turning by ``turn``
    [rad], within the agents' bounds: the end camera at rho = (N - 1) / (2N) L from the still
    leader moves rho' e_r + rho psi' e_t (speed at most PEAK_SPEED / T sqrt(drho^2 + (rho dpsi)^2),
    acceleration at most [PEAK_ACCEL (|drho| + rho |dpsi|) + PEAK_SPEED^2 (rho dpsi^2 + 2 |drho dpsi|)] / T^2),
    and every camera's altitude follows its footprint."""
    k = 0.5 * (fleet_size - 1) / fleet_size
    drho = k * abs(swath_to - swath_from)
    rho = k * max(swath_from, swath_to)
    dpsi = abs(turn)
    h0 = float(camera.altitude(swath_from / fleet_size))
    h1 = float(camera.altitude(swath_to / fleet_size))
    dz = abs(h1 - h0)
    rate = envelope.max_climb_rate if h1 > h0 else envelope.max_descent_rate
    a = envelope.max_agent_acceleration
    accel = PEAK_ACCEL * (drho + rho * dpsi) + PEAK_SPEED**2 * (rho * dpsi * dpsi + 2.0 * drho * dpsi)
    need = [
        MIN_HOLD,
        PEAK_SPEED * math.hypot(drho, rho * dpsi) / envelope.max_agent_speed,
        math.sqrt(accel / a),
        PEAK_SPEED * dz / rate,
        math.sqrt(PEAK_ACCEL * dz / (0.5 * a)),
    ]
    return float(max(need))


def insert_holds(
    poly: PiecewisePolynomial, at_knots: np.ndarray, durations: np.ndarray
) -> tuple[PiecewisePolynomial, np.ndarray]:
    """``poly`` with a constant segment of ``durations[k]`` inserted at each knot
    ``at_knots[k]`` (the leader is at rest there: every derivative is zero, so the inserted
    segment keeps the reference as smooth as it was); returns the new polynomial and, per new
    segment, the index of the hold it is (-1 for the original segments)."""
    order = np.argsort(at_knots)
    at_knots, durations = np.asarray(at_knots)[order], np.asarray(durations, dtype=float)[order]
    coeffs, times, hold = [], [], []
    j_prev = 0
    for k, (knot, d) in enumerate(zip(at_knots, durations, strict=True)):
        coeffs.append(poly.coefficients[j_prev:knot])
        times.append(poly.durations[j_prev:knot])
        hold.extend([-1] * (knot - j_prev))
        point = np.zeros((1, *poly.coefficients.shape[1:]))
        if knot < len(poly.durations):
            point[0, 0] = poly.coefficients[knot, 0]
        else:
            point[0, 0] = poly.evaluate_local(np.array([knot - 1]), np.array([poly.durations[-1]]), 0)[0]
        coeffs.append(point)
        times.append(np.array([d]))
        hold.append(int(order[k]))
        j_prev = knot
    coeffs.append(poly.coefficients[j_prev:])
    times.append(poly.durations[j_prev:])
    hold.extend([-1] * (len(poly.durations) - j_prev))
    return PiecewisePolynomial(np.concatenate(times), np.concatenate(coeffs)), np.array(hold, dtype=int)


def segment_values(first: float, hold: np.ndarray, hold_values: np.ndarray) -> np.ndarray:
    """A held value (the swath, the axis) at the end of every segment: ``first`` until the first
    hold, then the value of the last hold passed (hold[j] = index into ``hold_values``, -1 = no
    hold)."""
    hold = np.asarray(hold, dtype=int)
    values = np.concatenate([[float(first)], np.asarray(hold_values, dtype=float)])
    last = np.maximum.accumulate(np.where(hold >= 0, hold + 1, 0))  # 0: before any hold
    return values[last]


def hold_segments(swaths: np.ndarray, axes: np.ndarray | None = None) -> np.ndarray:
    """Indices of the hold segments: those whose swath (or axis) differs from the one before."""
    change = swaths[1:] != swaths[:-1]
    if axes is not None:
        change = change | (axes[1:] != axes[:-1])
    return np.flatnonzero(np.concatenate([[False], change]))


def _blend(poly: PiecewisePolynomial, values: np.ndarray, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per tau: the value before its segment, the change over it, the segment's duration and the
    normalised time in it (the change is 0 but on holds)."""
    seg, local = poly.locate(np.atleast_1d(np.asarray(tau, dtype=float)))
    before = values[np.maximum(seg - 1, 0)]
    change = np.where(seg > 0, values[seg] - before, 0.0)
    T = poly.durations[seg]
    return np.where(seg > 0, before, values[0]), change, T, local / T


def blend_at(poly: PiecewisePolynomial, values: np.ndarray, tau: float | np.ndarray) -> float | np.ndarray:
    """L(tau) or psi_f(tau) of per-segment ``values`` (``segment_swaths``, ``segment_axes``): the
    value of the segment at tau, blended (minimum jerk) over a segment whose value differs from
    the one before it (a hold)."""
    before, change, _, u = _blend(poly, values, tau)
    out = before + change * minimum_jerk(u)[0]
    return float(out[0]) if np.ndim(tau) == 0 else out


def line_yaw(
    poly: PiecewisePolynomial, frame: str, axes: np.ndarray | None, lane_axis_yaw: float, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """psi_f(tau) and its rate: the leader's heading in the paper's ``heading`` frame, else the
    lane axis, turning on the holds where ``axes`` (per segment) turn it."""
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    if frame == "heading":
        return poly.evaluate(tau)[:, 3], poly.evaluate(tau, 1)[:, 3]
    if axes is not None:
        return np.asarray(blend_at(poly, axes, tau), dtype=float), blend_derivatives(poly, axes, tau)[0]
    return np.full(len(tau), float(lane_axis_yaw)), np.zeros(len(tau))


def blend_derivatives(poly: PiecewisePolynomial, values: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second derivative of ``blend_at`` in tau (zero but on holds)."""
    _, change, T, u = _blend(poly, values, tau)
    _, rate, accel = minimum_jerk(u)
    return change * rate / T, change * accel / (T * T)


@dataclass(frozen=True)
class Respacing:
    """What the optimiser takes of a plan with fitted or turned cells: the re-space waypoints
    (in path order), the swath and axis after each and each one's hold, and lane 0's swath and
    axis."""

    waypoints: np.ndarray  # (k,) waypoint indices
    swaths: np.ndarray  # (k,) the swath from each on [m]
    holds: np.ndarray  # (k,) hold durations [s]
    first: float  # swath of lane 0 [m]
    axes: np.ndarray | None = None  # (k,) the line's axis from each on [rad]; None: lane 0's throughout
    first_axis: float = 0.0  # axis of lane 0 [rad]


def _per_lane(values: tuple[float, ...], lanes: int, what: str) -> np.ndarray:
    out = np.asarray(values, dtype=float)
    if len(out) != lanes or not np.isfinite(out).all():
        raise InvalidPolygon(f"{len(out)} lane {what} for a path of {lanes} lanes")
    return out


def respacing(geometry: MissionGeometry, lane_of: np.ndarray) -> Respacing | None:
    """The re-spacing of a plan whose geometry names lane swaths or axes (None when it names
    neither); raises InvalidPolygon when they do not fit its lanes: a lane count other than the
    path's, or a lane reached at another swath or axis than its own (a missing re-space point)."""
    if not geometry.lane_swaths and not geometry.lane_axes:
        return None
    lanes = int(lane_of.max()) + 1
    lane_swaths = (
        _per_lane(geometry.lane_swaths, lanes, "coverage lengths")
        if geometry.lane_swaths
        else np.full(lanes, geometry.swath)
    )
    if not (lane_swaths > 0).all():
        raise InvalidPolygon(f"lane coverage lengths {lane_swaths.tolist()} must all be > 0")
    lane_axes = _per_lane(geometry.lane_axes, lanes, "axes") if geometry.lane_axes else None
    points = np.asarray(geometry.respace, dtype=int)
    if points.size and (np.any(np.diff(points) <= 0) or points[0] < 1 or points[-1] >= len(lane_of)):
        raise InvalidPolygon(f"re-space waypoints {points.tolist()} are not increasing indices inside the path")
    last = np.flatnonzero(np.append(np.diff(lane_of) != 0, True))  # each lane's last waypoint
    for what, per_lane, unit in (("L", lane_swaths, "m"), ("axis", lane_axes, "rad")):
        if per_lane is None:
            continue
        effective = np.full(len(lane_of), per_lane[0])
        for w, v in zip(points, per_lane[lane_of[points]], strict=True):
            effective[w:] = v
        wrong = np.flatnonzero(np.abs(effective[last] - per_lane[lane_of[last]]) > 1e-9)
        if wrong.size:
            k = int(lane_of[last[wrong[0]]])
            raise InvalidPolygon(
                f"lane {k} is reached at {what} = {effective[last[wrong[0]]]:.3f} {unit}, not its own "
                f"{per_lane[k]:.3f} {unit}: a re-space waypoint is missing"
            )
    after = lane_swaths[lane_of[points]]
    before = np.concatenate([[lane_swaths[0]], after])[: len(after)]  # the swath before each point
    turns = np.zeros(len(points))
    axes = None
    if lane_axes is not None:
        axes = lane_axes[lane_of[points]]
        turns = np.diff(np.concatenate([[lane_axes[0]], axes]))
    n, cam, env = geometry.fleet_size, geometry.line, geometry.motion_envelope
    holds = np.array(
        [hold_duration(a, b, n, cam, env, t) for a, b, t in zip(before, after, turns, strict=True)], dtype=float
    )
    first_axis = float(lane_axes[0]) if lane_axes is not None else 0.0
    return Respacing(points, after, holds, float(lane_swaths[0]), axes, first_axis)


def with_lane_axes(received: CoveragePlan, geometry: MissionGeometry) -> CoveragePlan:
    """Received waypoints with every waypoint's heading its lane's direction of travel along
    the lane's own axis (``geometry.lane_axes``: even lanes along it, odd against it), exactly
    as the planner published the axes, so the trajectory is the same to the bit whatever the
    headings' rounding in transit (nav_msgs/Path carries quaternions). Raises InvalidPolygon
    when a lane's received heading is not its axis' (waypoints and geometry of different plans)."""
    if not geometry.lane_axes:
        return received
    lanes = int(received.lane_of.max()) + 1
    axes = _per_lane(geometry.lane_axes, lanes, "axes")
    heading = axis_headings(axes, np.where(np.arange(lanes) % 2 == 0, 1, -1), received.lane_of)
    off = np.abs(np.angle(np.exp(1j * (heading - received.headings))))
    if off.max() > 1e-6:
        w = int(np.argmax(off))
        raise InvalidPolygon(
            f"waypoint {w} (lane {int(received.lane_of[w])}) heads {math.degrees(float(received.headings[w])):.3f} deg, "
            f"its lane's axis says {math.degrees(float(heading[w])):.3f} deg: waypoints and geometry of different plans"
        )
    return replace(received, headings=heading)


def fitted_geometry(geometry: MissionGeometry, coverage: CoveragePlan) -> MissionGeometry:
    """The geometry a coverage was planned for, with its lane swaths, lane axes and re-space
    points (the planner's, published on mission/geometry)."""
    if not coverage.lane_swaths and not coverage.lane_axes:
        return geometry
    return replace(
        geometry,
        lane_swaths=tuple(coverage.lane_swaths),
        lane_axes=tuple(coverage.lane_axes),
        respace=tuple(coverage.respace),
    )
