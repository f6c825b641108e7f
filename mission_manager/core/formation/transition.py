"""Transitions between formation layouts that tile at every instant (SPEC section 8).

Between a layout l^0 (lambda = 0) and l^1 (lambda = 1) every agent's coverage length is
l_i = (1 - lambda) l_i^0 + lambda l_i^1, so the chain offsets (eqs. 10-13) keep the footprints
edge to edge throughout and sum(l) moves linearly between the two sums. lambda(tau) follows a
time-optimal trapezoidal profile in mission time, |lambda'| <= V, |lambda''| <= A, starting
from any (lambda, lambda') (a cancel mid-transition decelerates first), so the vertical speed
of every agent, (h_i^1 - h_i^0) lambda', is continuous and bounded. V and A come from the
slowest agent: its climb or descent rate, and its horizontal speed and acceleration on top of
the leader's (``pace``). Since tau stops while paused, a transition holds while paused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..mission.camera import LineCamera
from ..mission.envelope import Envelope
from .law import footprint_intervals


@dataclass(frozen=True)
class Profile:
    """lambda(tau): from ``value`` with rate ``rate`` at ``start`` to rest at ``target``, with
    |rate| <= ``max_rate`` and |accel| <= ``max_accel``; ``max_rate`` = inf is a step (the
    paper's first-order dynamics are then integrated by the distance computer instead)."""

    start: float
    value: float
    rate: float
    target: float
    max_rate: float
    max_accel: float

    @classmethod
    def at_rest(cls, value: float, start: float = 0.0) -> Profile:
        return cls(start, value, 0.0, value, 1.0, 1.0)

    @property
    def is_step(self) -> bool:
        return not math.isfinite(self.max_rate)

    def phases(self) -> list[tuple[float, float]]:
        """(duration, acceleration) of each phase from ``start``: at most four (stop a motion
        away from the target, speed up, cruise, slow down)."""
        if self.is_step:
            return []
        out: list[tuple[float, float]] = []
        x, v = self.value, self.rate
        a_max, v_max = self.max_accel, self.max_rate
        d = self.target - x
        # Moving away, or too fast to stop in the distance left: brake to rest first.
        if v != 0.0 and (v * d < 0.0 or v * v / (2.0 * a_max) > abs(d) + 1e-15):
            t = abs(v) / a_max
            acc = -math.copysign(a_max, v)
            out.append((t, acc))
            x += v * t + 0.5 * acc * t * t
            v = 0.0
            d = self.target - x
        if abs(d) < 1e-15:
            return out
        sign = math.copysign(1.0, d)
        v = abs(v) if v * sign > 0 else 0.0
        dist = abs(d)
        peak = min(v_max, math.sqrt(a_max * dist + 0.5 * v * v))
        peak = max(peak, v)
        t_up = (peak - v) / a_max
        t_down = peak / a_max
        cruise = dist - (peak * peak - v * v) / (2.0 * a_max) - peak * peak / (2.0 * a_max)
        t_cruise = max(cruise, 0.0) / peak if peak > 0 else 0.0
        for t, acc in ((t_up, sign * a_max), (t_cruise, 0.0), (t_down, -sign * a_max)):
            if t > 0.0:
                out.append((t, acc))
        return out

    @property
    def duration(self) -> float:
        return sum(t for t, _ in self.phases())

    @property
    def end(self) -> float:
        """Mission time the profile comes to rest at its target."""
        return self.start + self.duration

    @cached_property
    def _phases(self) -> tuple[tuple[float, float], ...]:
        return tuple(self.phases())

    def at(self, tau: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lambda, lambda') at mission time(s) tau: the start state before ``start``, the
        target at rest after the end."""
        if isinstance(tau, (float, int)):  # one instant (every tick): plain floats, the same bits
            lam, rate = self._at_one(float(tau))
            return np.array([lam]), np.array([rate])
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if self.is_step:
            lam = np.where(tau >= self.start, float(self.target), float(self.value))
            return lam, np.zeros_like(lam)
        lam = np.full(tau.shape, float(self.value))
        rate = np.zeros(tau.shape)
        s = tau - self.start
        x, v, t0 = self.value, self.rate, 0.0
        for dt, acc in self._phases:
            sel = (s >= t0) & (s < t0 + dt)
            u = s[sel] - t0
            lam[sel] = x + v * u + 0.5 * acc * u * u
            rate[sel] = v + acc * u
            x, v, t0 = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt, t0 + dt
        after = s >= t0
        lam[after] = self.target
        rate[after] = 0.0
        return lam, rate

    def _at_one(self, tau: float) -> tuple[float, float]:
        """``at`` of one instant, the same operations in the same order on plain floats."""
        if self.is_step:
            return float(self.target) if tau >= self.start else float(self.value), 0.0
        s = tau - self.start
        x, v, t0 = self.value, self.rate, 0.0
        if not s >= t0:
            return float(self.value), 0.0
        for dt, acc in self._phases:
            if s < t0 + dt:
                u = s - t0
                return float(x + v * u + 0.5 * acc * u * u), float(v + acc * u)
            x, v, t0 = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt, t0 + dt
        return float(self.target), 0.0


@dataclass(frozen=True)
class LayoutTransition:
    """l(tau) = l^0 + lambda(tau) (l^1 - l^0); the agents of ``assigned`` inspect while
    lambda > 0; ``side`` is eta of the line's anchored edge."""

    lengths_from: np.ndarray
    lengths_to: np.ndarray
    assigned: np.ndarray
    side: int
    profile: Profile

    @classmethod
    def steady(cls, lengths: np.ndarray, side: int = 0) -> LayoutTransition:
        lengths = np.asarray(lengths, dtype=float)
        return cls(lengths, lengths, np.zeros(len(lengths), dtype=bool), side, Profile.at_rest(0.0))

    def lam(self, tau: float) -> tuple[float, float]:
        lam, rate = self.profile.at(tau)
        return float(lam[0]), float(rate[0])

    def lengths(self, tau: float) -> np.ndarray:
        lam, _ = self.lam(tau)
        return self.lengths_from + lam * (self.lengths_to - self.lengths_from)

    def target_lengths(self) -> np.ndarray:
        """Where the profile comes to rest."""
        t = self.profile.target
        return self.lengths_from + t * (self.lengths_to - self.lengths_from)

    def assigned_at(self, tau: float) -> np.ndarray:
        lam, _ = self.lam(tau)
        return self.assigned.copy() if lam > 1e-12 else np.zeros(len(self.assigned), dtype=bool)

    def toward(self, tau: float, target: float, max_rate: float, max_accel: float) -> LayoutTransition:
        """The same pair of layouts, lambda now heading for ``target`` from its state at tau."""
        lam, rate = self.lam(tau)
        return LayoutTransition(
            self.lengths_from,
            self.lengths_to,
            self.assigned,
            self.side,
            Profile(tau, lam, rate, target, max_rate, max_accel),
        )


def agent_centres(lengths: np.ndarray, swath: float, side: int) -> np.ndarray:
    """x in F of every footprint centre relative to the lane centre line."""
    return footprint_intervals(np.asarray(lengths, dtype=float), swath, side).mean(axis=1)


SPEED_ROOM = 1.0  # [m/s] an agent's speed bound in a layout change is at least the leader's + this


@dataclass(frozen=True)
class Pace:
    """The fastest lambda profile the envelope allows between two layouts, and why."""

    max_rate: float
    max_accel: float
    limited_by: str


def pace(
    lengths_from: np.ndarray,
    lengths_to: np.ndarray,
    side: int,
    direction: float,
    camera: LineCamera,
    swath: float,
    envelope: Envelope,
    leader_velocity: np.ndarray,
    leader_acceleration: float,
    across_axes: np.ndarray,
    moving: np.ndarray | None = None,
    speed_bounds: np.ndarray | None = None,
    ground_slope: float = 0.0,
) -> Pace:
    """V and A of lambda for a transition heading ``direction`` (+1 towards ``lengths_to``).

    Vertical: agent i moves (h_i^1 - h_i^0) lambda': the climbers within max_climb_rate, the
    descenders within max_descent_rate, both ways within max_agent_acceleration / 2.
    Speed: agent i moves (x_i^1 - x_i^0) lambda' across the line and (h_i^1 - h_i^0) lambda'
    up on top of the leader velocity u (samples over the transition's window, with the
    map-frame across axis of each): its 3-D speed ||(u + c w_i, c dh_i)|| <= s_i for the
    largest c, where s_i is agent i's bound ``speed_bounds`` (the plan's v_i: a layout change
    never flies an agent faster than its surveillance reference, SPEC 8's continuity bound)
    within limits.max_agent_speed; where the leader itself is that fast in the window, s_i is
    the leader's speed + SPEED_ROOM (so a layout change still ends). The acceleration budget
    left by the leader, max_agent_acceleration - max ||sigma''||, bounds lambda''. ``moving``
    (N,) bool limits all this to the agents that fly their slot (an inactive agent holds
    elsewhere, SPEC 9).

    Over terrain (SPEC section 14) a camera's z is the mean of its footprint edges' ground plus
    h: moving its edges across by (d lo, d hi) lambda' over ground no steeper than
    ``ground_slope`` g adds up to g (|d lo| + |d hi|) / 2 lambda' to its climb or descent, which
    the vertical limits take on top of dh (the ground under the leader's own motion has its
    share of the rates apart, ``MissionGeometry.ground_rates``).
    """
    h0 = np.asarray(camera.altitude(np.asarray(lengths_from, dtype=float)), dtype=float)
    h1 = np.asarray(camera.altitude(np.asarray(lengths_to, dtype=float)), dtype=float)
    dh = (h1 - h0) * direction
    dx = (agent_centres(lengths_to, swath, side) - agent_centres(lengths_from, swath, side)) * direction
    if moving is not None:
        dh = np.where(moving, dh, 0.0)
        dx = np.where(moving, dx, 0.0)
    limits = [(math.inf, "nothing")]
    rise, fall = dh, -dh
    if ground_slope > 0.0:
        footprints = [
            np.asarray(camera.footprint(np.asarray(v, dtype=float)), dtype=float) for v in (lengths_from, lengths_to)
        ]
        d_lo = dx - 0.5 * (footprints[1] - footprints[0]) * direction  # the edges (footprints overlap by s)
        d_hi = 2.0 * dx - d_lo
        ground = ground_slope * 0.5 * (np.abs(d_lo) + np.abs(d_hi))
        if moving is not None:
            ground = np.where(moving, ground, 0.0)
        rise, fall = dh + ground, -dh + ground
    up, down = rise > 1e-9, fall > 1e-9
    if up.any():
        i = int(np.argmax(np.where(up, rise, 0.0)))
        limits.append((envelope.max_climb_rate / rise[i], f"agent {i + 1}'s climb of {rise[i]:.1f} m"))
    if down.any():
        i = int(np.argmax(np.where(down, fall, 0.0)))
        limits.append((envelope.max_descent_rate / fall[i], f"agent {i + 1}'s descent of {fall[i]:.1f} m"))
    u = np.atleast_2d(np.asarray(leader_velocity, dtype=float))[:, :2]
    axes = np.atleast_2d(np.asarray(across_axes, dtype=float))
    uu = np.einsum("kd,kd->k", u, u)[:, None]
    bound = np.full(len(dx), envelope.max_agent_speed)
    if speed_bounds is not None:
        room = min(envelope.max_agent_speed, math.sqrt(float(uu.max())) + SPEED_ROOM)
        bound = np.clip(np.asarray(speed_bounds, dtype=float), room, envelope.max_agent_speed)
    moving = (np.abs(dx) > 1e-9) | (np.abs(dh) > 1e-9)
    if moving.any():
        w = dx[None, moving, None] * axes[:, None, :]  # (k, agents, 2)
        uw = np.einsum("kd,kad->ka", u, w)
        ww = np.einsum("kad,kad->ka", w, w) + dh[None, moving] ** 2
        s = bound[None, moving]
        disc = uw * uw - ww * (uu - s * s)
        c = np.where(disc >= 0.0, (-uw + np.sqrt(np.maximum(disc, 0.0))) / ww, 0.0)
        k, a = np.unravel_index(int(np.argmin(c)), c.shape)
        agent = int(np.flatnonzero(moving)[a])
        limits.append(
            (
                max(float(c[k, a]), 0.0),
                f"agent {agent + 1}'s speed bound {bound[agent]:.2f} m/s (its move of {abs(dx[agent]):.1f} m across, "
                f"{abs(dh[agent]):.1f} m up or down)",
            )
        )
    v_max, why = min(limits, key=lambda item: item[0])
    a_budget = envelope.max_agent_acceleration - leader_acceleration
    accel = [(math.inf, "")]
    if (np.abs(dx) > 1e-9).any():
        accel.append((max(a_budget, 0.0) / float(np.abs(dx).max()), "horizontal acceleration"))
    if (up | down).any():
        vertical = float(np.maximum(rise, fall).max())  # |dh|, and the ground's under the edges' moves
        accel.append((0.5 * envelope.max_agent_acceleration / vertical, "vertical acceleration"))
    a_max = min(a for a, _ in accel)
    if not math.isfinite(v_max):
        v_max = a_max = 1.0  # nothing moves: any profile will do
    return Pace(v_max, a_max, why)
