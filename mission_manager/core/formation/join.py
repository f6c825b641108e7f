"""Joining: leading every UAV from where it holds to its slot before the mission clock starts
(SPEC sections 8, 9).

Each agent climbs or descends to an altitude layer of its own, flies level to above its slot,
then climbs or descends to it. The legs are shared by all agents (they start and end
together) and each is a rest-to-rest minimum-jerk move s(u) = 10u^3 - 15u^4 + 6u^5, whose peak
speed is 1.875 D/T and peak acceleration 5.7735 D/T^2: the durations are the shortest that keep
every agent within the cruise speed (level legs), its climb or descent rate (vertical legs) and
its acceleration bound. A level leg so long that it gains by it (from 2.14 v^2/a on) instead
ramps up to the cruise speed, holds it and ramps down (``profile.cruise_shape``, its ramp share
in ``Join.ramps``): D/v + 1.875 v/a instead of 1.875 D/v. Since every agent is on a different layer while any agent moves
horizontally, and nobody moves horizontally during the vertical legs, no two transit paths
come closer than the layer spacing at one height.

With no-fly holes (SPEC section 11) an agent whose straight level leg would come within the
margin of one flies round it instead: the shortest clear path (``route.Router``), its corners
``via`` points at which it comes to rest. The level flight is then K + 1 shared sub-legs (K
the most corners any agent has; an agent with fewer has arrived and waits above its slot), so
every agent still moves along straight lines from rest to rest and the setpoints never jump.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidLimits
from ..coverage.route import NoRoute, Router
from ..mission.envelope import Envelope
from ..mission.terrain import Terrain
from ..trajectory.profile import PEAK_ACCEL, PEAK_SPEED, cruise_shape, minimum_jerk

MIN_MOVE = 0.5  # [m]: closer than this to its slot, an agent needs no join


@dataclass(frozen=True)
class Join:
    """Transit of every agent: from ``start`` (N, 3) to ``goal`` (N, 3) via its layer (and the
    level corners ``via`` (K, N, 2) round the no-fly holes)."""

    start: np.ndarray
    goal: np.ndarray
    layers: np.ndarray
    durations: np.ndarray  # (K + 3,): climb, K + 1 level sub-legs, descend [s]
    via: np.ndarray | None = None  # (K, N, 2); None or K = 0: one straight level leg
    # (K + 3,) per leg the share of its time each speed ramp takes (``profile.cruise_shape``),
    # 0 for a minimum-jerk leg; None: every leg minimum-jerk (the section 9 join)
    ramps: np.ndarray | None = None

    @property
    def duration(self) -> float:
        return float(np.sum(self.durations))

    @property
    def corners(self) -> np.ndarray:
        """The level corners (K, N, 2)."""
        if self.via is None:
            return np.zeros((0, len(self.start), 2))
        return np.asarray(self.via, dtype=float).reshape(-1, len(self.start), 2)

    def level_paths(self) -> np.ndarray:
        """(N, K + 2, 2): every agent's level path, from above its start to above its slot."""
        return np.concatenate([self.start[None, :, :2], self.corners, self.goal[None, :, :2]]).transpose(1, 0, 2)

    def waypoints(self) -> np.ndarray:
        """(K + 4, N, 3): start, on the layer above the start, the corners on the layer, on the
        layer above the goal, goal."""
        up = self.start.copy()
        up[:, 2] = self.layers
        over = self.goal.copy()
        over[:, 2] = self.layers
        corners = [np.column_stack([c, self.layers]) for c in self.corners]
        return np.stack([self.start, up, *corners, over, self.goal])

    def state(self, u: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, accelerations (k, N, 3) at join times u (clamped)."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        pts = self.waypoints()
        pos = np.broadcast_to(self.goal, (len(u), *self.goal.shape)).copy()
        vel = np.zeros_like(pos)
        acc = np.zeros_like(pos)
        t0 = 0.0
        before = u <= 0.0
        pos[before] = self.start
        for leg, d in enumerate(self.durations):
            if d <= 0.0:
                continue
            sel = (u > t0) & (u <= t0 + d)
            if sel.any():
                s, ds, dds = self.shape(leg, (u[sel] - t0) / d)
                delta = pts[leg + 1] - pts[leg]
                pos[sel] = pts[leg] + s[:, None, None] * delta
                vel[sel] = ds[:, None, None] * delta / d
                acc[sel] = dds[:, None, None] * delta / (d * d)
            t0 += d
        return pos, vel, acc

    def shape(self, leg: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg ``leg``'s normalised shape and its derivatives at normalised times ``u``."""
        rho = 0.0 if self.ramps is None else float(self.ramps[leg])
        return cruise_shape(u, rho) if rho > 0.0 else minimum_jerk(u)

    def positions(self, u: float) -> np.ndarray:
        return self.state(u)[0][0]

    def derivatives(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration of every agent stacked (k, 3N): what ``clock.plan_ramp``
        needs to pause or resume a join within the agents' acceleration bound."""
        _, vel, acc = self.state(u)
        return vel.reshape(len(vel), -1), acc.reshape(len(acc), -1)


def layers_for(start: np.ndarray, goal: np.ndarray, envelope: Envelope, spacing: float) -> np.ndarray:
    """One altitude layer per agent, ``spacing`` apart, around the mean goal altitude and
    inside the altitude bounds; agents keep their vertical order (least climbing overall)."""
    n = len(goal)
    lo = envelope.min_altitude if envelope.min_altitude > 0.0 else 1.0
    hi = envelope.max_altitude if envelope.max_altitude > 0.0 else math.inf
    if n > 1 and math.isfinite(hi):
        spacing = min(spacing, (hi - lo) / (n - 1))
    if n > 1 and spacing < 1.0:
        raise InvalidLimits(f"no room for {n} join layers between {lo:g} m and {hi:g} m: widen the altitude bounds")
    centre = float(np.mean(goal[:, 2]))
    half = 0.5 * spacing * (n - 1)
    centre = min(max(centre, lo + half), hi - half)
    order = np.argsort(0.5 * (start[:, 2] + goal[:, 2]), kind="stable")
    layers = np.empty(n)
    layers[order] = centre + spacing * (np.arange(n) - 0.5 * (n - 1))
    return layers


#: How far apart ``clear_of_ground`` samples the level paths against the ground [m].
GROUND_STEP = 2.0


def clear_of_ground(layers: np.ndarray, path: np.ndarray, ground: Terrain, envelope: Envelope) -> np.ndarray:
    """The layers (N,) raised together, as little as needed, so that every agent's level path
    ``path`` (K + 2, N, 2) keeps limits.min_altitude (1 m without one) above the ground under it
    all the way; raises InvalidLimits when the ground along a path varies more than the
    altitude bounds leave room for (no layer keeps it within limits.max_altitude above the
    lowest ground it passes).

    The paths are sampled at most GROUND_STEP apart; between two samples the ground rises at
    most its steepest slope over the paths' box times half that step above the nearer one,
    which the layers clear too (so no point of a leg, sampled or not, is below the bound)."""
    lo_agl = envelope.min_altitude if envelope.min_altitude > 0.0 else 1.0
    flat = path.reshape(-1, 2)
    between = ground.max_slope(flat.min(axis=0), flat.max(axis=0)) * 0.5 * GROUND_STEP
    need, low = [], []
    for i in range(path.shape[1]):
        pts = [path[0, i]]
        for a, b in itertools.pairwise(path[:, i]):
            k = max(1, math.ceil(float(np.linalg.norm(b - a)) / GROUND_STEP))
            pts.append(a + np.outer(np.arange(1, k + 1) / k, b - a))
        z = ground.height(np.vstack(pts))
        need.append(float(z.max()) + between + lo_agl - layers[i])
        low.append(float(z.min()) - between)
    raised = layers + max(0.0, max(need))
    if envelope.max_altitude > 0.0:
        over = raised - np.array(low) - envelope.max_altitude
        if over.max() > 1e-9:
            i = int(np.argmax(over))
            raise InvalidLimits(
                f"UAV {i + 1}'s join flies over ground that rises {max(need) + layers[i] - low[i] - lo_agl:.1f} m "
                f"along its way: no level layer keeps it between limits.min_altitude = {lo_agl:g} m and "
                f"limits.max_altitude = {envelope.max_altitude:g} m above the ground"
            )
    return raised


def level_corners(start: np.ndarray, goal: np.ndarray, router: Router | None) -> np.ndarray:
    """(K, N, 2): the corners of every agent's level path round the router's obstacle, padded
    with the slot for agents with fewer (K = 0 when every straight leg is clear). Raises
    NoRoute naming the first agent with no clear path (it holds in the margin, or the holes
    close its way)."""
    n = len(start)
    if router is None:
        return np.zeros((0, n, 2))
    paths = []
    for i in range(n):
        try:
            paths.append(router.route(start[i, :2], goal[i, :2]))
        except NoRoute:
            raise NoRoute(
                f"UAV {i + 1} has no level path from ({start[i, 0]:.1f}, {start[i, 1]:.1f}) to its slot that keeps "
                "out of the margin of the no-fly holes (it holds within it, or the holes close its way)"
            ) from None
    k = max((len(p) for p in paths), default=0)
    corners = np.empty((k, n, 2))
    for i, p in enumerate(paths):
        pts = np.array(p, dtype=float).reshape(-1, 2)
        corners[: len(pts), i] = pts
        corners[len(pts) :, i] = goal[i, :2]
    return corners


def plan_join(
    start: np.ndarray,
    goal: np.ndarray,
    envelope: Envelope,
    cruise_speed: float,
    spacing: float = 5.0,
    router: Router | None = None,
    cruise: bool = False,
    ground: Terrain | None = None,
) -> Join | None:
    """The join from ``start`` to ``goal`` (N, 3), or None when every agent is already within
    ``MIN_MOVE`` of its slot; with ``router``, level paths round its obstacle (raises NoRoute
    when an agent has none). With ``cruise``, a level leg long enough to gain by it ramps up to
    the cruise speed, holds it and ramps down (``profile.cruise_shape``) instead of the
    rest-to-rest minimum-jerk move (the supervisor's joins, a sortie's take-off and return).
    Over ``ground`` (SPEC section 14) the layers are raised until every level path keeps
    limits.min_altitude above the ground under it (``clear_of_ground``)."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if float(np.linalg.norm(goal - start, axis=1).max()) < MIN_MOVE:
        return None
    corners = level_corners(start, goal, router)
    path = np.concatenate([start[None, :, :2], corners, goal[None, :, :2]])
    layers = layers_for(start, goal, envelope, spacing)
    if ground is not None and not ground.flat:
        layers = clear_of_ground(layers, path, ground, envelope)
    a_v = 0.5 * envelope.max_agent_acceleration
    a_h = envelope.max_agent_acceleration

    def vertical(dz: np.ndarray) -> float:
        size = np.abs(dz)
        if size.max() <= 1e-9:
            return 0.0
        climb = np.where(dz > 0, dz / envelope.max_climb_rate, -dz / envelope.max_descent_rate)
        return float(np.maximum(PEAK_SPEED * climb, np.sqrt(PEAK_ACCEL * size / a_v)).max())

    def cruising(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
        """(duration, ramp share) of the level leg a -> b, the faster of the two shapes (the
        rest-to-rest minimum-jerk move, or a cruise with its speed ramps)."""
        lengths = np.linalg.norm(b - a, axis=1)
        d = float(lengths.max())
        if d <= 1e-9:
            return 0.0, 0.0
        rest = float(np.maximum(PEAK_SPEED * lengths / cruise_speed, np.sqrt(PEAK_ACCEL * lengths / a_h)).max())
        ramp = PEAK_SPEED * cruise_speed / a_h  # the speed ramp that reaches the cruise at a_h
        if not cruise or d < cruise_speed * ramp or d / cruise_speed + ramp >= rest:
            return rest, 0.0
        t = d / cruise_speed + ramp
        return t, ramp / t

    legs = [cruising(a, b) for a, b in itertools.pairwise(path)]
    durations = np.array([vertical(layers - start[:, 2]), *(t for t, _ in legs), vertical(goal[:, 2] - layers)])
    ramps = np.array([0.0, *(r for _, r in legs), 0.0])
    return Join(start, goal, layers, durations, corners if len(corners) else None, ramps if ramps.any() else None)
