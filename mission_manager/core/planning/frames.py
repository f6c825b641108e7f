"""The frame schedule of a photo-mode plan (SPEC section 13): where and when every UAV exposes.

On each lane, UAV i is responsible for the ground of its share of the line (its strip, the
shares tile the lane's strip of width L). Where that strip cuts the area (the polygon less its
holes: one interval along track, or several on a non-convex area or beside a hole), its frames
are exactly d_i = (1 - f) w_i apart along track (w_i its footprint's along-track side at the
lane's altitude, narrower in a fitted cell) on the lane's grid, k d_i from the lane axis'
origin, the same for every UAV of the line: from the last grid point at or before the
interval's start to the first at or after its end, less those beyond the UAV's track where
the rest still reach the ends. On one grid, neighbours take the frames abreast at the same
instant: the whole line moving across (settling out of a U-turn, the lane segment overshoots
the lane's line by a metre or two) costs them no side overlap, as frames taken apart in time
would. Where the grid's pattern does not fit the track, the frames are centred on the interval
instead (``frame_centres``). Either way the frames reach the area's ends with the front
overlap f. A frame's time is
when the UAV's planned camera centre passes the frame's along-track position on the lane's run
(its samples moving along the lane's direction); spacing exactly d_i and a ground speed within
the plan's camera bound (d_i / trigger_interval) keep two frames of a UAV at least the trigger
interval apart.

Where a lane's run ends short of the area by more than half a frame (the line turns before a
hole's margin or a slanted edge: the continuous camera images that ground while the line
moves across in the turn), every UAV keeps taking a frame every trigger interval through the
turn to the next lane ("images in turnarounds", as survey planners offer).

Times are mission time tau (the agents' samples' time axis in mission-plan's JSON); the
positions are the planned surveillance camera centres (``surveillance_tracks``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from ..execution.reference import FlightPlan
from ..formation.law import surveillance_layout
from ..formation.progress import lane_axis
from ..mission.geometry import MissionGeometry
from .plan import surveillance_tracks

#: [s] mission-time step of the tracks the frames are timed on (linear interpolation between
#: samples: on a lane the leader's along-track speed changes by < a dt, so < 1 cm at 0.1 s)
TRACK_DT = 0.1
#: [m] a grid frame this close to where the UAV's track ends (the plan's final stop, a turn) is
#: left out when the others reach the area's end: a vehicle's lag behind its setpoints vanishes
#: as it stops, which would lengthen the last step beyond the frames' tracking room
REACH_ROOM = 1.0
#: [m] interval pieces closer than this along track are one (a strip grazing a vertex)
MERGE_GAP = 1e-6


@dataclass(frozen=True)
class FrameRun:
    """A run of one UAV's frames: on a lane's interval (``spacing`` d_i apart along track), or
    through a turn (``spacing`` 0: a frame every trigger interval)."""

    lane: int  # the lane it is on, or the turn follows
    spacing: float  # d_i [m] along track, (1 - f) w_i; 0 in a turn
    count: int


@dataclass(frozen=True)
class Exposures:
    """One UAV's frames in order of time: ``samples`` (k, 5) tau, x, y, z, yaw (the formation
    yaw at the frame), ``footprints`` (k, 2) each frame's ground footprint, across and along
    track [m], ``lanes`` (k,) the lane of each frame (-1 in a turn), and the runs they were
    laid in (lanes in order, then the turns)."""

    agent: int  # 1-based
    samples: np.ndarray
    footprints: np.ndarray
    lanes: np.ndarray
    runs: tuple[FrameRun, ...]

    @property
    def count(self) -> int:
        return len(self.samples)


@dataclass
class _Frames:
    """One UAV's frames as they are laid (lanes in order, then the turns filled in)."""

    times: list[np.ndarray]
    sizes: list[tuple[float, float]]  # per run: footprint across, along [m]
    runs: list[FrameRun]


def area_of(geometry: MissionGeometry) -> Polygon:
    """The ground to image: the polygon less its holes (no-fly and no-care alike)."""
    area = Polygon(geometry.polygon)
    for hole in geometry.holes:
        area = area.difference(Polygon(hole.ring))
    return area


def _intervals(area_local: Polygon, lo: float, hi: float, span: float) -> list[tuple[float, float]]:
    """Along-track intervals where the strip [lo, hi] across cuts the area (in lane
    coordinates: x along, y across), merged where they touch."""
    piece = area_local.intersection(box(-span, lo, span, hi))
    if piece.is_empty:
        return []
    parts = [g for g in getattr(piece, "geoms", [piece]) if g.area > 0.0]
    spans = sorted((g.bounds[0], g.bounds[2]) for g in parts)
    out: list[tuple[float, float]] = []
    for a, b in spans:
        if out and a <= out[-1][1] + MERGE_GAP:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def frame_centres(
    start: float,
    end: float,
    spacing: float,
    width: float,
    run: tuple[np.ndarray, np.ndarray],
    interval: float,
    phase: float | None = None,
) -> np.ndarray:
    """Along-track positions, in the flown coordinate (increasing), of one UAV's frames over
    [start, end]: ceil(length / spacing) + 1 of them ``spacing`` apart, centred on it (the ends
    then lie inside frames as well overlapped as the rest).

    ``run`` (u, tau), u increasing, is the track the UAV flies forward on the lane; it turns
    before the area's very end (a corner, a hole's margin). Ground beyond it by more than half a
    frame is another pass's: the interval is clipped there. Frames beyond the run are moved to
    its ends, and their neighbours moved in just as far as keeps them ``interval`` seconds
    apart in time (at most the camera bound's speed times the interval: less than the spacing,
    so the front overlap holds). When the run is too short for that, one frame fewer."""
    u, tau = run
    r0, r1 = float(u[0]), float(u[-1])
    start, end = max(start, r0 - 0.5 * width), min(end, r1 + 0.5 * width)
    length = max(end - start, 0.0)
    n = math.ceil(length / spacing - 1e-9) + 1

    def patterns():
        """The patterns to try, in order (made one at a time: most intervals take the first)."""
        if phase is not None:
            k0 = math.floor((start - phase) / spacing + 1e-9)
            k1 = max(math.ceil((end - phase) / spacing - 1e-9), k0)
            grid = phase + spacing * np.arange(k0, k1 + 1)
            inside = grid[(grid >= r0 + REACH_ROOM) & (grid <= r1 - REACH_ROOM)]
            if len(inside) and len(inside) < len(grid):
                yield inside  # the grid's points well within the track, when they reach the ends
            yield grid
        for m in range(n, 0, -1):
            yield 0.5 * (start + end) - 0.5 * (m - 1) * spacing + spacing * np.arange(m)

    for pattern in patterns():
        m = len(pattern)
        c = np.clip(pattern, r0, r1)
        times = np.interp(c, u, tau)
        for k in range(m - 2, -1, -1):  # the far end: apart in time from the next
            latest = times[k + 1] - interval
            if times[k] <= latest:
                break
            times[k] = latest
        for k in range(1, m):  # the near end: apart in time from the last
            earliest = times[k - 1] + interval
            if times[k] >= earliest:
                break
            times[k] = earliest
        if times[0] < tau[0] - 1e-9 or times[-1] > tau[-1] + 1e-9:
            continue
        c = np.interp(times, tau, u)
        gaps, waits = np.diff(c), np.diff(times)
        if (gaps <= spacing * (1.0 + 1e-9)).all() and (waits >= interval * (1.0 - 1e-9)).all():
            if c[0] - 0.5 * width <= start + 1e-6 and c[-1] + 0.5 * width >= end - 1e-6:
                return c
    raise ValueError(
        f"no frames {spacing:.2f} m and {interval:g} s apart reach both ends of [{start:.2f}, {end:.2f}] m "
        f"on the track's [{r0:.2f}, {r1:.2f}] m"
    )


def frame_schedule(geometry: MissionGeometry, plan: FlightPlan, dt: float = TRACK_DT) -> tuple[Exposures, ...]:
    """Every UAV's exposures over the plan (photo mode; ValueError in video mode)."""
    photo = geometry.photo
    if photo is None:
        raise ValueError("a frame schedule needs camera.mode photo")
    ref = plan.reference
    t = np.arange(0.0, ref.duration + 0.5 * dt, dt)
    t[-1] = min(t[-1], ref.duration)
    tracks, yaw = surveillance_tracks(geometry, plan, t)
    yaw = np.unwrap(yaw)
    n = geometry.fleet_size
    shares = surveillance_layout(n, geometry.swath).targets
    scale = np.asarray(ref.swath_scale(t, geometry.swath), dtype=float)
    seg, _ = ref.polynomial.locate(t)
    lanes = np.asarray(ref.segment_lanes, dtype=int)[seg]
    area = area_of(geometry)
    span = 10.0 * (math.dist(*np.array(area.bounds).reshape(2, 2)) + 1.0)
    laid = [_Frames([], [], []) for _ in range(n)]
    last = np.full(n, -math.inf)  # each UAV's last frame so far [s]
    passes: list[tuple[int, float, float, bool]] = []  # lane, its run's start and end, any UAV short
    local: dict[float, tuple[Polygon, np.ndarray, np.ndarray]] = {}
    for lane in np.unique(lanes[lanes >= 0]):
        on = np.flatnonzero(lanes == lane)
        axis = lane_axis(ref, int(lane))
        if axis not in local:
            along = np.array([math.cos(axis), math.sin(axis)])
            across = np.array([math.sin(axis), -math.cos(axis)])
            rot = np.array([along, across])
            local[axis] = (shapely.transform(area, lambda p, r=rot: p @ r.T), along, across)
        area_local, along, across = local[axis]
        s_line = tracks[:, on, :2].mean(axis=0) @ along  # the line's centre along track
        direction = 1 if s_line[-1] >= s_line[0] else -1
        idx = on[_forward_run(s_line, direction)]
        k_scale = float(np.median(scale[idx]))  # a lane is flown at one line width
        short = False
        for i in range(n):
            width = float(geometry.line.footprint_width(shares[i])) * k_scale
            size = (float(geometry.line.footprint(shares[i])) * k_scale, width)
            spacing = float(photo.trigger_distance(width))
            u = direction * (tracks[i, idx, :2] @ along)  # the flown coordinate: increasing on the run
            mid = float(np.median(tracks[i, idx, :2] @ across))  # its strip's centre line
            share = shares[i] * k_scale
            pieces = _intervals(area_local, mid - 0.5 * share, mid + 0.5 * share, span)
            for a, b in pieces if direction > 0 else pieces[::-1]:
                lo, hi = sorted((direction * a, direction * b))
                short |= lo < u[0] - 0.5 * width or hi > u[-1] + 0.5 * width
                if hi < u[0] - 0.5 * width or lo > u[-1] + 0.5 * width:
                    continue  # this stretch of the strip is beyond the run: the turn images it
                c = frame_centres(lo, hi, spacing, width, (u, t[idx]), photo.trigger_interval, 0.0)
                tau = np.interp(c, u, t[idx])
                # the camera is not ready again within the trigger interval of the last frame
                # (of the stretch before a hole, or of the lane before: the same ground, taken)
                tau = tau[tau >= last[i] + photo.trigger_interval * (1.0 - 1e-9)]
                if tau.size:
                    last[i] = float(tau[-1])
                    laid[i].times.append(tau)
                    laid[i].sizes.append(size)
                    laid[i].runs.append(FrameRun(int(lane), spacing, len(tau)))
        passes.append((int(lane), float(t[idx[0]]), float(t[idx[-1]]), short))
    # the turns beside a lane that ends short: the one into it and the one out of it
    turns = [(b[0], a[2], b[1]) for a, b in itertools.pairwise(passes) if a[3] or b[3]]
    for i in range(n):
        _fill_turns(laid[i], turns, photo.trigger_interval, geometry, shares[i], scale, t)
    return tuple(_exposures(i + 1, laid[i], t, tracks[i], yaw) for i in range(n))


def _fill_turns(
    laid: _Frames,
    turns: list[tuple[int, float, float]],
    interval: float,
    geometry: MissionGeometry,
    share: float,
    scale: np.ndarray,
    t: np.ndarray,
) -> None:
    """A frame every ``interval`` through each turn of ``turns`` (lane, from, to: mission
    times), kept the trigger interval from the UAV's lane frames either side."""
    taken = np.sort(np.concatenate(laid.times)) if laid.times else np.zeros(0)
    for lane, start, end in turns:
        before = taken[taken <= start + 1e-9]
        after = taken[taken >= end - 1e-9]
        t0 = before[-1] if before.size else max(start, 0.0) - interval
        t1 = after[0] if after.size else end + interval
        tau = t0 + interval * np.arange(1, math.floor((t1 - t0) / interval + 1e-9))
        tau = tau[(tau > start - 1e-9) & (tau < end + 1e-9) & (tau <= t1 - interval * (1.0 - 1e-9))]
        if tau.size:
            k = float(np.interp(0.5 * (start + end), t, scale))
            laid.times.append(tau)
            laid.sizes.append(
                (float(geometry.line.footprint(share)) * k, float(geometry.line.footprint_width(share)) * k)
            )
            laid.runs.append(FrameRun(lane, 0.0, len(tau)))


def _exposures(agent: int, laid: _Frames, t: np.ndarray, track: np.ndarray, yaw: np.ndarray) -> Exposures:
    """The UAV's frames in order of time, placed on its track."""
    if not laid.times:
        return Exposures(agent, np.zeros((0, 5)), np.zeros((0, 2)), np.zeros(0, dtype=int), ())
    tau = np.concatenate(laid.times)
    counts = [len(x) for x in laid.times]
    sizes = np.repeat(np.array(laid.sizes), counts, axis=0)
    lanes = np.repeat([r.lane if r.spacing > 0.0 else -1 for r in laid.runs], counts)
    order = np.argsort(tau, kind="stable")
    tau, sizes, lanes = tau[order], sizes[order], lanes[order]
    pos = np.column_stack([np.interp(tau, t, track[:, k]) for k in range(3)])
    samples = np.column_stack([tau, pos, np.interp(tau, t, yaw)])
    return Exposures(agent, samples, sizes, lanes, tuple(laid.runs))


def _forward_run(s: np.ndarray, direction: int) -> np.ndarray:
    """Indices of the longest stretch of samples moving along ``direction`` (the lane itself;
    the turn into it and out of it move across or back)."""
    forward = np.concatenate([[False], np.diff(s) * direction > 0.0, [False]])
    edges = np.flatnonzero(np.diff(forward.astype(np.int8)))
    starts, ends = edges[::2], edges[1::2]  # steps starts..ends-1 move forward
    if starts.size == 0:
        return np.arange(len(s))
    k = int(np.argmax(ends - starts))
    return np.arange(starts[k], ends[k] + 1)
