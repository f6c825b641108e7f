"""The leader's speed over steep ground (SPEC section 14): every UAV follows the ground under
its footprint (``formation.terrain``), so with ground slope g under it at speed v it climbs or
descends at about g v; the leader slows where that would break the rates the ground may take.

Two stages, as the limits themselves are met:

- **Time allocation** (``ground_caps``): each waypoint's passing speed is capped at
  rate / g_max (less the cut margin), g_max a bound of the steepest rise or fall along the two
  segments beside it under the footprints' edges (``segment_slopes``), so the allocation brakes
  into steep ground and accelerates out of it at a_max / 2.
- **Dense check** (``climb_excess``): every UAV's setpoint height z_i(t) is evaluated where the
  camera is placed over the ground at the dense check's samples, and its rate (a central
  difference) compared with the rates; the segments that break them are stretched as the
  speed limits' are (``optimiser``).

``ground_slowdowns`` reports where the allocation slowed the leader and to what.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mission.placement import camera_heights
from ..mission.terrain import Terrain
from .feasibility import dense_samples
from .polynomial import PiecewisePolynomial
from .respace import blend_at, line_yaw
from .settings import TrajectorySettings

#: Half-step of the central difference of the setpoint heights [s].
RATE_STEP = 1e-3


@dataclass(frozen=True)
class GroundFollowing:
    """The line over the ground in surveillance: the camera centres across F and their
    footprints and flat heights, the camera's tan(alpha/2), the formation frame, the swath the
    offsets are for, and the vertical rates the ground may demand [m/s]."""

    terrain: Terrain
    offsets_x: np.ndarray  # (N,)
    lengths: np.ndarray  # (N,) footprints across track [m]
    heights: np.ndarray  # (N,) h = l / (2a) [m]
    tan_half: float
    frame: str
    swath: float
    climb: float
    descent: float
    along_reach: float = 0.0  # how far along track the footprints reach from the line [m]
    speed_bound: float = math.inf  # the fastest any footprint's edge moves (the agents' speed bound) [m/s]

    @property
    def half_width(self) -> float:
        """How far across track the line's footprints reach from the leader [m]."""
        return float(np.max(np.abs(self.offsets_x) + 0.5 * self.lengths))


@dataclass(frozen=True)
class GroundSlowdown:
    """A stretch of waypoints the ground slows the leader over: first and last waypoint, the
    lowest speed cap on it [m/s] and the steepest ground under the line there."""

    first: int
    last: int
    speed: float
    slope: float
    start: tuple[float, float]
    end: tuple[float, float]

    def as_json(self) -> dict:
        """The stretch as ``mission-plan`` JSON and the demo's run.json give it."""
        return {
            "waypoints": [self.first, self.last],
            "from_xy": list(self.start),
            "to_xy": list(self.end),
            "speed_mps": self.speed,
            "slope": self.slope,
        }


def segment_slopes(waypoints: np.ndarray, follow: GroundFollowing) -> np.ndarray:
    """A bound of the steepest rise or fall along every waypoint segment's direction (M - 1,)
    of the ground under the footprints' edges on it (a camera's height is the mean of its two
    edges' ground: only they make it climb): each edge's track beside the segment, from the
    footprints' reach before it to their reach after it, sampled at the ground's resolution
    (``Terrain.slope_along``).

    A lane's waypoints are collinear, so its segments' tracks overlap: each straight run of
    segments is sampled once, from the footprints' reach before its start to their reach after
    its end, and every segment takes the largest sample over its own reach (``_range_max``);
    the samples bracket it, so the bound only grows."""
    a, b = waypoints[:-1], waypoints[1:]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    u = d / np.maximum(length, 1e-12)[:, None]
    step = follow.terrain.resolution
    if not math.isfinite(step):
        return follow.terrain.slope_along(a, u)
    edges = np.unique(
        np.concatenate([follow.offsets_x - 0.5 * follow.lengths, follow.offsets_x + 0.5 * follow.lengths])
    )
    s = follow.along_reach
    # straight runs: a segment continues its predecessor's run when it keeps its direction
    new_run = np.ones(len(d), dtype=bool)
    new_run[1:] = np.max(np.abs(u[1:] - u[:-1]), axis=1) > 1e-9
    run = np.cumsum(new_run) - 1
    first = np.flatnonzero(new_run)
    arc = np.concatenate([[0.0], np.cumsum(length)])
    offset = arc[:-1] - arc[first][run]  # each segment's start along its run [m]
    span = np.add.reduceat(length, first) + 2.0 * s  # each run's sampled length [m]
    n = np.ceil(span / step).astype(int) + 1  # samples per run, at most ``step`` apart
    gap = span / (n - 1)
    base = np.concatenate([[0], np.cumsum(n)[:-1]])
    r = np.repeat(np.arange(len(first)), n)
    f = (np.arange(int(n.sum())) - base[r]) * gap[r] - s  # along the run from its start [m]
    ur = u[first][r]
    centre = a[first][r] + f[:, None] * ur
    right = np.stack([ur[:, 1], -ur[:, 0]], axis=1)  # F's +x beside a run flown along u
    pts = centre[:, None, :] + edges[None, :, None] * right[:, None, :]
    value = follow.terrain.slope_along(pts, np.broadcast_to(ur[:, None, :], pts.shape)).max(axis=1)
    g = gap[run]
    lo = base[run] + np.floor(offset / g).astype(int)
    hi = base[run] + np.minimum(np.ceil((offset + length + 2.0 * s) / g).astype(int), n[run] - 1)
    return _range_max(value, lo, np.maximum(hi, lo))


def _range_max(value: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """max(value[lo_k : hi_k + 1]) for every k at once (a sparse table: level j holds the
    maxima of 2^j consecutive values, and two blocks of one level cover any range)."""
    levels = [value]
    widest = int(np.max(hi - lo)) + 1 if len(lo) else 1
    while 2 ** len(levels) <= widest:
        prev, w = levels[-1], 2 ** (len(levels) - 1)
        levels.append(np.maximum(prev[:-w], prev[w:]))
    k = np.floor(np.log2(hi - lo + 1)).astype(int)
    out = np.empty(len(lo))
    for j in np.unique(k):
        sel = k == j
        out[sel] = np.maximum(levels[j][lo[sel]], levels[j][hi[sel] - 2**j + 1])
    return out


def ground_caps(slopes: np.ndarray, follow: GroundFollowing, settings: TrajectorySettings) -> np.ndarray:
    """Each waypoint's passing-speed cap (M,) [m/s] from the ground beside it (``slopes``, the
    waypoint segments' ``segment_slopes``); inf where the ground does not bind.

    Every stretch of waypoints the ground slows below cruise is flown at one speed, its lowest
    cap, as a survey pilot flies a pass over a hill: the frames and the blur stay even along it,
    the plan's report of the stretch (``ground_slowdowns``) is the speed flown, and the stretch
    is one merged segment of the trajectory (``timing.select_knots``) instead of a knot at every
    waypoint (a steady cap below each waypoint's own: never faster than the ground allows)."""
    rate = min(follow.climb, follow.descent) * (1.0 - settings.cut_margin)
    with np.errstate(divide="ignore"):
        seg_cap = np.where(slopes > 0.0, rate / slopes, np.inf)
    caps = np.full(len(slopes) + 1, np.inf)
    caps[:-1] = seg_cap
    caps[1:] = np.minimum(caps[1:], seg_cap)
    slow = caps < settings.cruise_speed
    if slow.any():
        edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lowest = np.minimum.reduceat(caps, starts)  # each run's minimum: a run ends where slow does
        caps[slow] = np.repeat(lowest, ends - starts)
    return caps


def ground_slowdowns(
    waypoints: np.ndarray, slopes: np.ndarray, caps: np.ndarray, cruise: float
) -> tuple[GroundSlowdown, ...]:
    """The runs of waypoints whose ground cap is below the cruise speed."""
    slow = np.asarray(caps) < cruise
    out = []
    k = 0
    while k < len(slow):
        if not slow[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(slow) and slow[j + 1]:
            j += 1
        near = slopes[max(k - 1, 0) : min(j + 1, len(slopes))]
        out.append(
            GroundSlowdown(
                k,
                j,
                float(np.min(caps[k : j + 1])),
                float(near.max(initial=0.0)),
                (float(waypoints[k][0]), float(waypoints[k][1])),
                (float(waypoints[j][0]), float(waypoints[j][1])),
            )
        )
        k = j + 1
    return tuple(out)


def setpoint_heights(
    poly: PiecewisePolynomial,
    t: np.ndarray,
    lane_axis_yaw: float,
    follow: GroundFollowing,
    swaths: np.ndarray | None = None,
    axes: np.ndarray | None = None,
) -> np.ndarray:
    """Every UAV's setpoint z (N, k) in map at mission times ``t`` in surveillance, placed over
    the ground (``mission.placement.camera_heights``)."""
    sigma = poly.evaluate(t)
    yaw, _ = line_yaw(poly, follow.frame, axes, lane_axis_yaw, t)
    scale = np.ones(len(t)) if swaths is None else blend_at(poly, swaths, t) / follow.swath
    right = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
    centres = sigma[None, :, :2] + (follow.offsets_x[:, None] * scale[None, :])[..., None] * right[None, :, :]
    lengths = follow.lengths[:, None] * scale[None, :]
    heights = follow.heights[:, None] * scale[None, :]
    return camera_heights(follow.terrain, centres, yaw[None, :], lengths, heights)


def vertical_speeds(
    poly: PiecewisePolynomial,
    lane_axis_yaw: float,
    follow: GroundFollowing,
    settings: TrajectorySettings,
    swaths: np.ndarray | None = None,
    axes: np.ndarray | None = None,
    segments: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Segment of every dense sample (k,) and every UAV's vertical speed there (N, k) [m/s];
    with ``segments`` (bool per polynomial segment) only on those."""
    seg, s = dense_samples(poly.durations, settings)
    if segments is not None:
        keep = np.asarray(segments, dtype=bool)[seg]
        seg, s = seg[keep], s[keep]
    t = poly.starts[seg] + s * poly.durations[seg]
    lo = np.maximum(t - RATE_STEP, 0.0)
    hi = np.minimum(t + RATE_STEP, poly.duration)
    z_lo = setpoint_heights(poly, lo, lane_axis_yaw, follow, swaths, axes)
    z_hi = setpoint_heights(poly, hi, lane_axis_yaw, follow, swaths, axes)
    return seg, (z_hi - z_lo) / (hi - lo)[None, :]


def steep_segments(knots: np.ndarray, slopes: np.ndarray, follow: GroundFollowing, speeds: np.ndarray) -> np.ndarray:
    """Which polynomial segments (between consecutive ``knots``, waypoint indices) pass over
    ground steep enough that a UAV moving at up to ``speeds`` (per segment [m/s]) could climb or
    descend faster than the rates: |vz| <= |grad T . u| |v| bounds the rest, so they need no
    dense check."""
    steepest = np.maximum.reduceat(slopes, knots[:-1]) if len(slopes) else np.zeros(0)
    return steepest * speeds > min(follow.climb, follow.descent)


def climb_excess(
    poly: PiecewisePolynomial,
    lane_axis_yaw: float,
    follow: GroundFollowing,
    settings: TrajectorySettings,
    swaths: np.ndarray | None = None,
    axes: np.ndarray | None = None,
    segments: np.ndarray | None = None,
) -> np.ndarray:
    """Segments on which some UAV's following of the ground climbs faster than ``climb`` or
    descends faster than ``descent`` (dense check; with ``segments``, on those only)."""
    if follow.terrain.flat or (segments is not None and not np.any(segments)):
        return np.zeros(0, dtype=int)
    seg, vz = vertical_speeds(poly, lane_axis_yaw, follow, settings, swaths, axes, segments)
    tol = 1.0 + settings.check_tolerance
    bad = (vz > follow.climb * tol).any(axis=0) | (-vz > follow.descent * tol).any(axis=0)
    return np.unique(seg[bad])
