"""The UAV energy model of SPEC section 12: electrical power from speed and climb rate,
integrated over a UAV's setpoints while it is airborne.

    P = hover_power + drag_power * |v_xy|^2 + climb_power * max(v_z, 0)     [W]

with v the setpoint velocity. Descending costs the hover power only (the model is deliberately
conservative: it gives no credit for the energy a descent could save). Waiting on the ground
(0.2 m or less above it) costs nothing.

The default coefficients are those of a typical 2-3 kg survey quadcopter:

- ``hover_power`` 300 W: ~120 W per kg hovering, the figure of 2-3 kg quadcopters on 6S packs
  (a 130 Wh pack gives ~26 min of hover, the 20-30 min such airframes are sold with);
- ``drag_power`` 0.6 W/(m/s)^2: the parasitic power grows with v^2 and adds ~20 % of the hover
  power at 10 m/s (induced power falls with speed at first; the model keeps hover as its floor);
- ``climb_power`` 35 W/(m/s): m g v_z / eta, with m = 2.5 kg, g = 9.81 m/s^2 and a propulsion
  efficiency eta of 0.7.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...parameters import SPECS

#: [m] above the ground a UAV counts as airborne (SPEC section 12)
AIRBORNE = 0.2
WH = 3600.0  # [J] in one watt-hour


@dataclass(frozen=True)
class EnergyModel:
    """Power and usable energy of one UAV (every UAV of the fleet flies the same battery)."""

    # the defaults are the parameters' (energy.*, the one schema of every default)
    battery_wh: float = SPECS["energy.battery_wh"].default  # [Wh] 0: unlimited (the paper: one flight)
    reserve: float = SPECS["energy.reserve"].default  # share of the battery never planned for
    hover_power: float = SPECS["energy.hover_power"].default  # [W]
    drag_power: float = SPECS["energy.drag_power"].default  # [W / (m/s)^2]
    climb_power: float = SPECS["energy.climb_power"].default  # [W / (m/s)]
    swap_time: float = SPECS["energy.swap_time"].default  # [s] on the ground to swap a battery

    def __post_init__(self) -> None:
        checks = {
            "battery_wh": self.battery_wh >= 0.0 and np.isfinite(self.battery_wh),
            "reserve": 0.0 <= self.reserve < 1.0,
            "hover_power": self.hover_power > 0.0 and np.isfinite(self.hover_power),
            "drag_power": self.drag_power >= 0.0 and np.isfinite(self.drag_power),
            "climb_power": self.climb_power >= 0.0 and np.isfinite(self.climb_power),
            "swap_time": self.swap_time >= 0.0 and np.isfinite(self.swap_time),
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"energy model: {', '.join(f'{n} = {getattr(self, n)}' for n in bad)} out of range")

    @property
    def unlimited(self) -> bool:
        return self.battery_wh == 0.0

    @property
    def usable(self) -> float:
        """[J] the energy one flight may plan for: the battery less the reserve (inf: unlimited)."""
        return np.inf if self.unlimited else self.battery_wh * WH * (1.0 - self.reserve)

    def power(self, velocity: np.ndarray) -> np.ndarray:
        """[W] at velocities (..., 3) [m/s] (ENU: z up)."""
        v = np.asarray(velocity, dtype=float)
        horizontal = v[..., 0] ** 2 + v[..., 1] ** 2
        return self.hover_power + self.drag_power * horizontal + self.climb_power * np.maximum(v[..., 2], 0.0)

    def flown(self, t: np.ndarray, positions: np.ndarray, ground: float = 0.0) -> np.ndarray:
        """[J] the energy used up to each of the samples ``t`` (M,) of a UAV's setpoints
        ``positions`` (M, 3) with the ground at height ``ground``: the power of each interval's
        velocity (its positions' difference over its duration) over the interval, counted where
        the UAV is airborne at either end. Starts at 0."""
        t = np.asarray(t, dtype=float)
        p = np.asarray(positions, dtype=float)
        if t.ndim != 1 or p.shape != (len(t), 3):
            raise ValueError(f"energy: {len(t)} times for positions of shape {p.shape}")
        if len(t) < 2:
            return np.zeros(len(t))
        dt = np.diff(t)
        if (dt <= 0.0).any():
            raise ValueError("energy: sample times must increase")
        velocity = np.diff(p, axis=0) / dt[:, None]
        up = p[:, 2] - ground > AIRBORNE
        airborne = up[:-1] | up[1:]
        return np.concatenate([[0.0], np.cumsum(np.where(airborne, self.power(velocity) * dt, 0.0))])

    def flight(self, t: np.ndarray, positions: np.ndarray, ground: float = 0.0) -> float:
        """[J] the energy of the whole sampled flight."""
        return float(self.flown(t, positions, ground)[-1])
