"""Time allocation and knot selection of the leader trajectory (mav_trajectory_generation's
"timing" stage): how long each segment takes, and which waypoints stay knots.

Each segment is seen as a circular arc (each waypoint's kink shared between its two segments in
proportion to their lengths), flown at the speed its radius allows at a_max / 2 laterally, with
speeds made reachable at a_max / 2 forwards and backwards.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import TrajectoryInfeasible
from ..coverage.lanes import CoveragePlan
from . import hermite
from .settings import TrajectorySettings


def _arcs(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chord d, turn angle phi and radius of every segment seen as a circular arc.

    The kink at each waypoint is shared between its two segments in proportion to their
    lengths: the turn is flown where there is room (a lane's short last segment stays straight,
    the long transit to the next lane carries the whole U-turn).
    """
    seg = np.diff(xy, axis=0)
    d = np.linalg.norm(seg, axis=1)
    if np.any(d <= 0.0):
        raise TrajectoryInfeasible("two consecutive waypoints coincide: every segment needs length > 0")
    u = seg / d[:, None]
    kink = np.arccos(np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1.0, 1.0))
    share = d[:-1] / (d[:-1] + d[1:])
    phi = np.zeros(len(d))
    phi[:-1] += kink * share
    phi[1:] += kink * (1.0 - share)
    half = 0.5 * np.minimum(phi, math.pi)
    with np.errstate(divide="ignore"):
        radius = np.where(half > 1e-6, d / (2.0 * np.sin(half)), np.inf)
    return d, phi, radius


def speed_profile(
    xy: np.ndarray,
    settings: TrajectorySettings,
    rest: np.ndarray | None = None,
    caps: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Passing speed at every waypoint and the arc length of every segment.

    Speeds are cruise where possible, zero at the ends and at the waypoints ``rest``, and on a
    turning segment at most what
    the lateral acceleration a_max / 2 allows on its radius, and at most ``caps`` (per waypoint
    [m/s]: where the optimiser's stretching rounds found the allocation too fast).
    They are then made reachable from
    their neighbours at a_max / 2 in both directions (v_b^2 <= v_a^2 + a_max s), a min-plus
    recurrence that ``minimum.accumulate`` solves without a Python loop.
    """
    d, phi, radius = _arcs(xy)
    arc = d.copy()
    bent = np.isfinite(radius)
    arc[bent] = radius[bent] * phi[bent]
    seg_cap = np.minimum(settings.cruise_speed, np.sqrt(0.5 * settings.max_acceleration * radius))
    cap = np.concatenate([[0.0], np.minimum(seg_cap[:-1], seg_cap[1:]), [0.0]]) ** 2
    if caps is not None:
        cap = np.minimum(cap, np.square(caps))
    if rest is not None and len(rest):
        cap[np.asarray(rest, dtype=int)] = 0.0
    gain = settings.max_acceleration * arc
    fwd = np.concatenate([[0.0], np.cumsum(gain)])
    w = fwd + np.minimum.accumulate(cap - fwd)
    bwd = np.concatenate([np.cumsum(gain[::-1])[::-1], [0.0]])
    w = np.minimum(w, bwd + np.minimum.accumulate((w - bwd)[::-1])[::-1])
    return np.sqrt(np.maximum(w, 0.0)), arc


def rest_to_rest_duration(arc: np.ndarray, settings: TrajectorySettings) -> np.ndarray:
    """Duration of segments flown from rest to rest: the longest of the allocation's model
    (accelerate over half the length at a_max / 2, brake over the other half), the time whose
    exact acceleration peak c_a d / T^2 (``hermite.rest_to_rest_peaks``, any degree) sits at the
    cuts' bound a_max (1 - cut_margin), and the time whose speed peak c_v d / T is the cruise
    speed. Such a segment has no free derivative: with this duration it meets both limits by
    construction, so no stretching round is ever spent on it."""
    c_v, c_a = hermite.rest_to_rest_peaks(settings.order)
    a_bound = settings.max_acceleration * (1.0 - settings.cut_margin)
    return np.maximum.reduce(
        [
            2.0 * np.sqrt(2.0 * arc / settings.max_acceleration),
            np.sqrt(c_a * arc / a_bound),
            c_v * arc / settings.cruise_speed,
        ]
    )


def segment_durations(speeds: np.ndarray, arc: np.ndarray, settings: TrajectorySettings) -> np.ndarray:
    """Segment durations from the speed profile: arc length over the mean of the end speeds
    (constant acceleration); a lone segment from rest to rest in closed form
    (``rest_to_rest_duration``)."""
    va, vb = speeds[:-1], speeds[1:]
    both_rest = (va + vb) <= 1e-9
    return np.where(both_rest, rest_to_rest_duration(arc, settings), 2.0 * arc / np.maximum(va + vb, 1e-12))


def allocate_times(xy: np.ndarray, settings: TrajectorySettings) -> np.ndarray:
    """Segment durations through every waypoint; the paper's d / cruise on straight runs."""
    return segment_durations(*speed_profile(xy, settings), settings)


def select_knots(
    plan: CoveragePlan, settings: TrajectorySettings, speeds: np.ndarray, rest: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Waypoint indices kept as knots, and which knot gaps are merged straight lane runs.

    A lane's waypoint is dropped only if it and its neighbours on the same lane are flown at one
    speed (the whole run is then one constant-speed segment) and it is more than
    ``keep_segments`` from the lane's ends. ``speeds`` is the waypoints' speed profile. At
    cruise the turn caps keep every kink below it, so the run's end knots continue straight;
    below cruise (the ground's cap over steep terrain, SPEC section 14) a kink can pass at the
    capped speed, so a capped run keeps ``keep_segments`` + 1 waypoints that go on straight
    along the axis between it and any kink (its ends' velocity is pinned along the axis: the
    knots beside a kink need their freedom to turn).
    """
    m_total = len(plan.waypoints)
    if not settings.merge_collinear:
        return np.arange(m_total), np.zeros(m_total - 1, dtype=bool)
    # (waypoints ``rest``, where the leader stops, always stay knots)
    # (a speed equal to both neighbours' to 1e-12 relative: the profile gives a capped run one
    # value, the cap's; the durations of a merged run are then its arcs over that speed)
    steady = np.zeros(m_total, dtype=bool)
    if m_total > 2:
        tol = 1e-12 * settings.cruise_speed
        mid = speeds[1:-1]
        steady[1:-1] = (mid > tol) & (np.abs(speeds[:-2] - mid) <= tol) & (np.abs(speeds[2:] - mid) <= tol)
    # Only runs along the lane axis merge (their segment is pinned straight along it): a
    # transit point off the axis (round a hole) stays a knot.
    _, across = plan.frame.to_local(plan.waypoints)
    scale = 1e-9 * max(1.0, float(np.abs(across).max()))
    on_axis = np.ones(m_total, dtype=bool)
    straight = np.zeros(m_total, dtype=bool)
    at_cruise = speeds >= settings.cruise_speed * (1.0 - 1e-12)
    cruising = np.zeros(m_total, dtype=bool)
    if m_total > 2:
        flat = np.abs(np.diff(across)) <= scale
        on_axis[1:-1] = flat[:-1] & flat[1:]
        along = np.sign(np.diff(plan.frame.to_local(plan.waypoints)[0]))
        straight[1:-1] = on_axis[1:-1] & (along[:-1] == along[1:]) & (along[1:] != 0.0)
        cruising[1:-1] = at_cruise[:-2] & at_cruise[1:-1] & at_cruise[2:]
    # a capped run keeps keep_segments + 1 straight waypoints as knots between it and any kink
    room = settings.keep_segments + 1
    clear = np.ones(m_total, dtype=bool)
    for j in range(-room, room + 1):
        clear &= np.roll(straight, j) if j else straight
    clear[:room] = clear[m_total - room :] = False
    capped = steady & clear
    keep = ~(on_axis & (cruising | capped))
    keep[[0, -1]] = True
    k = settings.keep_segments
    for lane in plan.lanes:
        lo, hi = lane.first, lane.first + lane.count - 1
        keep[lo : min(lo + k, hi) + 1] = True
        keep[max(hi - k, lo) : hi + 1] = True
    if rest is not None and len(rest):
        keep[np.asarray(rest, dtype=int)] = True
    knots = np.flatnonzero(keep)
    merged = np.diff(knots) > 1
    return knots, merged
