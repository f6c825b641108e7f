"""Recorders of the setpoint invariants. Continuity (SPEC section 8): for every UAV, any two
consecutive uav_<i>/setpoint messages (stamps t1 < t2) satisfy
||p2 - p1|| <= v_i (t2 - t1) + 0.5 m, v_i the largest speed agent i's reference reaches in the
plan (PolynomialTrajectory.agent_max_speeds). No-fly (SPEC section 11): no camera-centre
setpoint within hole_margin of a no-fly hole (the plan's guarantee; the vehicles' poses, which
the coverage monitor watches, add their tracking error). Used by the demo and the DDS tests."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..monitor.ground import Ground

SLACK = 0.5  # [m]


@dataclass
class Step:
    """The worst step of one agent: its length, its bound and when it happened."""

    length: float = 0.0
    bound: float = math.inf
    stamp: float = 0.0

    @property
    def excess(self) -> float:
        return self.length - self.bound


@dataclass
class ContinuityRecorder:
    """Feed it every setpoint; it keeps the worst step per agent (by excess over the bound)."""

    speeds: dict[int, float] = field(default_factory=dict)  # v_i by agent id
    last: dict[int, tuple[float, tuple[float, float, float]]] = field(default_factory=dict)  # stamp, xyz
    worst: dict[int, Step] = field(default_factory=dict)
    largest: dict[int, Step] = field(default_factory=dict)
    count: int = 0
    violations: list[tuple[int, Step]] = field(default_factory=list)
    climb: dict[int, float] = field(default_factory=dict)  # largest setpoint climb rate by agent [m/s]
    descent: dict[int, float] = field(default_factory=dict)
    altitude: dict[int, tuple[float, float]] = field(default_factory=dict)  # setpoint altitude range

    def set_speeds(self, speeds: list[float] | np.ndarray) -> None:
        for i, v in enumerate(speeds, start=1):
            self.speeds[i] = max(self.speeds.get(i, 0.0), float(v))

    def add(self, agent: int, stamp: float, position: np.ndarray) -> None:
        # plain floats: one call per setpoint of every UAV, where numpy's per-call cost on a
        # 3-vector was most of the work
        x, y, z = (float(v) for v in position)
        prev = self.last.get(agent)
        self.last[agent] = (stamp, (x, y, z))
        self.count += 1
        if prev is None or stamp <= prev[0]:
            return
        t0, (x0, y0, z0) = prev
        dt = stamp - t0
        rate = (z - z0) / dt
        self.climb[agent] = max(self.climb.get(agent, 0.0), rate)
        self.descent[agent] = max(self.descent.get(agent, 0.0), -rate)
        lo, hi = self.altitude.get(agent, (math.inf, -math.inf))
        self.altitude[agent] = (min(lo, z), max(hi, z))
        length = math.dist((x, y, z), (x0, y0, z0))
        bound = self.speeds.get(agent, 0.0) * dt + SLACK
        step = Step(length, bound, stamp)
        if agent not in self.worst or step.excess > self.worst[agent].excess:
            self.worst[agent] = step
        if agent not in self.largest or length > self.largest[agent].length:
            self.largest[agent] = step
        if step.excess > 0.0:
            self.violations.append((agent, step))

    def summary(self) -> dict:
        return {
            "setpoints": self.count,
            "violations": len(self.violations),
            "agents": {
                str(i): {
                    "v_i_mps": self.speeds.get(i, 0.0),
                    "largest_step_m": self.largest[i].length,
                    "its_bound_m": self.largest[i].bound,
                    "worst_excess_m": self.worst[i].excess,
                    "climb_mps": self.climb.get(i, 0.0),
                    "descent_mps": self.descent.get(i, 0.0),
                    "altitude_m": list(self.altitude.get(i, (math.nan, math.nan))),
                }
                for i in sorted(self.largest)
            },
        }


@dataclass
class NoFlyRecorder:
    """Feed it every setpoint of the line; it keeps the closest any came to a no-fly hole."""

    zone: object | None = None  # shapely union of the no-fly holes (None: none)
    margin: float = 0.0
    closest: float = math.inf
    within: int = 0  # setpoints closer than the margin
    count: int = 0

    def set_holes(self, zone, margin: float) -> None:
        self.zone, self.margin = zone, float(margin)

    def add(self, positions: np.ndarray) -> None:
        if self.zone is None:
            return
        d = shapely.distance(self.zone, shapely.points(np.asarray(positions, dtype=float)[:, :2]))
        self.count += len(d)
        self.closest = min(self.closest, float(d.min()))
        self.within += int((d < self.margin * (1.0 - 1e-9)).sum())

    def summary(self) -> dict:
        return {
            "setpoints": self.count,
            "margin_m": self.margin,
            "min_distance_m": self.closest if math.isfinite(self.closest) else None,
            "within_margin": self.within,
        }


@dataclass
class GroundRecorder:
    """Feed it every tick of the line's setpoints (formation/offsets) over terrain (SPEC section
    14); it casts every footprint on the DEM with the coverage monitor's own ground model and
    keeps the worst: the largest ground footprint against the one asked for (the GSD), the
    widest gap between neighbours' footprints on the ground, and the lowest and highest
    height above the ground."""

    ground: Ground | None = None
    tan_half: float = 0.0
    count: int = 0
    gsd_ratio: float = 0.0  # max ground length / l_i
    gap: float = -math.inf  # max (next's near edge - this one's far edge) across track [m]
    agl_min: float = math.inf
    agl_max: float = -math.inf

    def set_ground(self, ground: Ground | None, tan_half: float) -> None:
        self.ground, self.tan_half = ground, float(tan_half)

    def add(self, positions: np.ndarray, yaw: float, lengths: np.ndarray, active: np.ndarray) -> None:
        if self.ground is None:
            return
        p = np.asarray(positions, dtype=float)[np.asarray(active, dtype=bool)]
        want = np.asarray(lengths, dtype=float)[np.asarray(active, dtype=bool)]
        if len(p) == 0:
            return
        right = np.array([math.sin(yaw), -math.cos(yaw)])
        k = len(p)
        dirs = np.vstack([np.tile(right, (k, 1)), np.tile(-right, (k, 1))])
        reach = self.ground.reach(
            np.tile(p[:, 0], 2), np.tile(p[:, 1], 2), np.tile(p[:, 2], 2), dirs, np.full(2 * k, self.tan_half)
        )
        across = p[:, :2] @ right
        lo, hi = across - reach[k:], across + reach[:k]
        order = np.argsort(across)
        self.count += k
        self.gsd_ratio = max(self.gsd_ratio, float(np.max((hi - lo) / np.maximum(want, 1e-9))))
        if k > 1:
            self.gap = max(self.gap, float(np.max(lo[order][1:] - hi[order][:-1])))
        agl = p[:, 2] - self.ground.height(p[:, 0], p[:, 1])
        self.agl_min, self.agl_max = min(self.agl_min, float(agl.min())), max(self.agl_max, float(agl.max()))

    def summary(self) -> dict | None:
        if self.ground is None:
            return None
        return {
            "setpoints": self.count,
            "ground_length_ratio_max": self.gsd_ratio,
            "neighbour_gap_max_m": self.gap if math.isfinite(self.gap) else None,
            "agl_min_m": self.agl_min,
            "agl_max_m": self.agl_max,
        }
