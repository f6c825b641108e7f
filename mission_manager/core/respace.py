"""The line's coverage length along a plan (SPEC section 11: a swath fitted to each cell).

A cell narrower than a whole number of swaths L is flown by a narrower line L_c = w / n that
flies lower (finer GSD): its n lanes then tile it edge to edge. The coverage planner names every
lane's swath (``MissionGeometry.lane_swaths``) and a **re-space point** on each transit between
lanes of different swaths (``MissionGeometry.respace``: waypoint indices), placed where the
line clears the no-fly holes at either swath and everything between. The trajectory optimiser
brings the leader to rest there and inserts a **hold**: a segment during which the leader stays
still and the line narrows or widens about it, every length following the minimum-jerk shape
in time (so every setpoint stays continuous with its first two derivatives), as fast as the
agents' speed, acceleration, climb and descent bounds allow. The trajectory carries the swath at
the end of every segment (``segment_swaths``); between two holds it is constant, and on a hold
it goes from the one before to its own. Every consumer evaluates the same ``swath_at``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InvalidPolygon
from .camera import Camera
from .coverage import CoveragePlan
from .envelope import Envelope
from .geometry import MissionGeometry
from .join import PEAK_ACCEL, PEAK_SPEED, minimum_jerk
from .polynomial import PiecewisePolynomial

MIN_HOLD = 1.0  # [s] the shortest re-spacing hold


def hold_duration(swath_from: float, swath_to: float, fleet_size: int, camera: Camera, envelope: Envelope) -> float:
    """The shortest minimum-jerk re-spacing from one swath to the other within the agents'
    bounds: the end cameras move (N - 1) / (2N) |dL| across track, every camera's altitude
    follows its footprint."""
    dx = 0.5 * (fleet_size - 1) / fleet_size * abs(swath_to - swath_from)
    h0 = float(camera.altitude(swath_from / fleet_size))
    h1 = float(camera.altitude(swath_to / fleet_size))
    dz = abs(h1 - h0)
    rate = envelope.max_climb_rate if h1 > h0 else envelope.max_descent_rate
    a = envelope.max_agent_acceleration
    need = [
        MIN_HOLD,
        PEAK_SPEED * dx / envelope.max_agent_speed,
        math.sqrt(PEAK_ACCEL * dx / a),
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


def segment_swaths(first_swath: float, hold: np.ndarray, hold_swaths: np.ndarray) -> np.ndarray:
    """The swath at the end of every segment: ``first_swath`` until the first hold, then the
    swath of the last hold passed (hold[j] = index into ``hold_swaths``, -1 = no hold)."""
    hold = np.asarray(hold, dtype=int)
    values = np.concatenate([[float(first_swath)], np.asarray(hold_swaths, dtype=float)])
    last = np.maximum.accumulate(np.where(hold >= 0, hold + 1, 0))  # 0: before any hold
    return values[last]


def hold_segments(swaths: np.ndarray) -> np.ndarray:
    """Indices of the hold segments: those whose swath differs from the one before."""
    return np.flatnonzero(np.concatenate([[False], swaths[1:] != swaths[:-1]]))


def _blend(poly: PiecewisePolynomial, swaths: np.ndarray, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per tau: the swath before its segment, the change over it, the segment's duration and the
    normalised time in it (the change is 0 but on holds)."""
    seg, local = poly.locate(np.atleast_1d(np.asarray(tau, dtype=float)))
    before = swaths[np.maximum(seg - 1, 0)]
    change = np.where(seg > 0, swaths[seg] - before, 0.0)
    T = poly.durations[seg]
    return np.where(seg > 0, before, swaths[0]), change, T, local / T


def swath_at(poly: PiecewisePolynomial, swaths: np.ndarray, tau: float | np.ndarray) -> float | np.ndarray:
    """L(tau): the swath of the segment at tau, blended (minimum jerk) over a segment whose
    swath differs from the one before it (a hold)."""
    before, change, _, u = _blend(poly, swaths, tau)
    out = before + change * minimum_jerk(u)[0]
    return float(out[0]) if np.ndim(tau) == 0 else out


def swath_derivatives(poly: PiecewisePolynomial, swaths: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dL/dtau and d2L/dtau2 at tau (zero but on holds)."""
    _, change, T, u = _blend(poly, swaths, tau)
    _, rate, accel = minimum_jerk(u)
    return change * rate / T, change * accel / (T * T)


def swath_rate(poly: PiecewisePolynomial, swaths: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """dL/dtau at tau (zero but on holds)."""
    return swath_derivatives(poly, swaths, tau)[0]


@dataclass(frozen=True)
class Respacing:
    """What the optimiser takes of a plan with fitted cells: the re-space waypoints (in path
    order), the swath after each and each one's hold, and the swath of lane 0."""

    waypoints: np.ndarray  # (k,) waypoint indices
    swaths: np.ndarray  # (k,) the swath from each on [m]
    holds: np.ndarray  # (k,) hold durations [s]
    first: float  # swath of lane 0 [m]


def respacing(geometry: MissionGeometry, lane_of: np.ndarray) -> Respacing | None:
    """The re-spacing of a plan whose geometry names lane swaths (None when it does not);
    raises InvalidPolygon when they do not fit its lanes: a lane count other than the path's,
    or a lane reached at another swath than its own (a missing re-space point)."""
    if not geometry.lane_swaths:
        return None
    lane_swaths = np.asarray(geometry.lane_swaths, dtype=float)
    lanes = int(lane_of.max()) + 1
    if len(lane_swaths) != lanes or not (lane_swaths > 0).all():
        raise InvalidPolygon(f"{len(lane_swaths)} lane coverage lengths for a path of {lanes} lanes")
    points = np.asarray(geometry.respace, dtype=int)
    if points.size and (np.any(np.diff(points) <= 0) or points[0] < 1 or points[-1] >= len(lane_of)):
        raise InvalidPolygon(f"re-space waypoints {points.tolist()} are not increasing indices inside the path")
    after = lane_swaths[lane_of[points]]
    effective = np.full(len(lane_of), lane_swaths[0])
    for w, sw in zip(points, after, strict=True):
        effective[w:] = sw
    last = np.flatnonzero(np.append(np.diff(lane_of) != 0, True))  # each lane's last waypoint
    wrong = np.flatnonzero(np.abs(effective[last] - lane_swaths[lane_of[last]]) > 1e-9)
    if wrong.size:
        raise InvalidPolygon(
            f"lane {int(lane_of[last[wrong[0]]])} is reached at L = {effective[last[wrong[0]]]:.1f} m, not its own "
            f"{lane_swaths[lane_of[last[wrong[0]]]]:.1f} m: a re-space waypoint is missing"
        )
    before = np.concatenate([[lane_swaths[0]], after[:-1]])
    n, cam, env = geometry.fleet_size, geometry.camera, geometry.envelope
    holds = np.array([hold_duration(a, b, n, cam, env) for a, b in zip(before, after, strict=True)])
    return Respacing(points, after, holds, float(lane_swaths[0]))


def fitted_geometry(geometry: MissionGeometry, coverage: CoveragePlan) -> MissionGeometry:
    """The geometry a coverage was planned for, with its lane swaths and re-space points (the
    planner's, published on mission/geometry)."""
    if not coverage.lane_swaths:
        return geometry
    return replace(geometry, lane_swaths=tuple(coverage.lane_swaths), respace=tuple(coverage.respace))
