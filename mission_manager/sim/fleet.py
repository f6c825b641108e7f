"""N quadcopters as point masses with second-order tracking of their position setpoints.

    a = omega^2 (p_sp - p) + 2 zeta omega (v_sp - v),   |a| <= a_max,   |v| <= v_max

v_sp is the setpoint's velocity, estimated from consecutive setpoints (what a position
controller with trajectory feed-forward does), so a setpoint moving at constant velocity is
tracked without lag. Integrated with semi-implicit Euler on a fixed step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrackingGains:
    omega: float = 1.5  # natural frequency [rad/s]
    zeta: float = 1.0  # damping ratio
    max_speed: float = 25.0  # [m/s]
    max_acceleration: float = 8.0  # [m/s^2]


def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > limit, v * (limit / np.maximum(n, 1e-12)), v)


class Fleet:
    """State of every UAV: position (N, 3), velocity (N, 3), yaw (N,)."""

    def __init__(self, size: int, gains: TrackingGains) -> None:
        self.gains = gains
        self.position = np.zeros((size, 3))
        self.velocity = np.zeros((size, 3))
        self.yaw = np.zeros(size)
        self.spawned = np.zeros(size, dtype=bool)
        self._sp = np.zeros((size, 3))
        self._sp_vel = np.zeros((size, 3))
        self._sp_time = np.full(size, np.nan)

    def set_setpoint(self, i: int, position: np.ndarray, yaw: float, stamp: float) -> None:
        """New setpoint of UAV i (0-based); the first one spawns the UAV there at rest."""
        if not self.spawned[i]:
            self.position[i] = position
            self.spawned[i] = True
        elif np.isfinite(self._sp_time[i]) and stamp > self._sp_time[i]:
            self._sp_vel[i] = (position - self._sp[i]) / (stamp - self._sp_time[i])
        self._sp[i] = position
        self._sp_time[i] = stamp
        self.yaw[i] = yaw

    def step(self, dt: float, stopped: np.ndarray | None = None, speed_factor: np.ndarray | None = None) -> None:
        """Advance dt; ``stopped`` UAVs (a dropped vehicle) do not move, ``speed_factor``
        scales each UAV's speed limit (a slow one)."""
        g = self.gains
        live = self.spawned[:, None] if stopped is None else (self.spawned & ~stopped)[:, None]
        acc = g.omega**2 * (self._sp - self.position) + 2.0 * g.zeta * g.omega * (self._sp_vel - self.velocity)
        acc = _clip_norm(acc, g.max_acceleration)
        limit = g.max_speed if speed_factor is None else (g.max_speed * speed_factor)[:, None]
        self.velocity = np.where(live, _clip_norm(self.velocity + acc * dt, limit), 0.0)
        self.position = np.where(live, self.position + self.velocity * dt, self.position)


def stop_overshoot(gains: TrackingGains, speed: float, deceleration: float, period: float, step: float) -> float:
    """How far the simulated vehicle runs past a stop its setpoints make: cruise at ``speed``,
    brake at ``deceleration`` to rest, setpoints every ``period`` (held in between, their
    velocity estimated from the last two), integrated every ``step``. The tracker gets no
    acceleration feed-forward, so while braking it runs ahead of its setpoint by about
    deceleration / omega^2 (critically damped, it then settles back without crossing); the held
    setpoints, whose velocity estimate still says "moving" one period after the stop, carry it
    further. This is the model's bound on a camera entering a margin where the line brakes
    towards a hole (test_nofly_e2e)."""
    fleet = Fleet(1, gains)
    cruise = 10.0 * period + 5.0 / gains.omega  # [s] long enough to settle at cruise
    brake = speed / deceleration

    def ref(t: float) -> float:
        tau = min(max(t - cruise, 0.0), brake)
        return speed * min(t, cruise) + speed * tau - 0.5 * deceleration * tau * tau

    stop = ref(math.inf)
    n = max(1, round(period / step))
    worst = 0.0
    for k in range(int((cruise + brake) / period) + int(10.0 / (gains.omega * period)) + 10):
        t = k * period
        fleet.set_setpoint(0, np.array([ref(t), 0.0, 0.0]), 0.0, t)
        for _ in range(n):
            fleet.step(period / n)
            worst = max(worst, float(fleet.position[0, 0]) - stop)
    return worst
