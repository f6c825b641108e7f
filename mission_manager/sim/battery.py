"""The simulated fleet's batteries (SPEC section 12): each drains by the energy model while its
UAV is airborne (``core.mission.energy``: the power of its velocity), times the drain factor of
a ``battery`` fault; a dropped UAV (motors off) drains nothing. The simulator publishes them as
``uav_<i>/battery`` (sensor_msgs/BatteryState) at the pack's nominal voltage. A UAV that has
flown and stands on the ground again gets a full battery at once: the crew's swap, whose time
the supervisor waits for (energy.swap_time) before the next take-off."""

from __future__ import annotations

import numpy as np

from ..core.mission.energy import AIRBORNE, WH, EnergyModel

NOMINAL_VOLTAGE = 22.2  # [V] a 6S lithium pack, the kind the model's 2-3 kg airframes fly
LANDED_SPEED = 0.05  # [m/s] at most, on the ground: landed (the swap follows)


class Batteries:
    """Every UAV's remaining energy [J], full at the start."""

    def __init__(self, model: EnergyModel, size: int) -> None:
        if model.unlimited:
            raise ValueError("simulated batteries need energy.battery_wh > 0")
        self.model = model
        self.full = model.battery_wh * WH
        self.energy = np.full(size, self.full)
        self.flown = np.zeros(size, dtype=bool)  # airborne since its last swap

    def drain(
        self, position: np.ndarray, velocity: np.ndarray, dt: float, running: np.ndarray, factor: np.ndarray
    ) -> list[tuple[int, float]]:
        """Over ``dt`` at the UAVs' positions and velocities (N, 3): the model's power where a
        UAV is ``running`` (spawned, motors on) and airborne, times ``factor`` (N,). Returns the
        UAVs (0-based) swapped now, each with the energy [J] it landed with."""
        airborne = running & (position[:, 2] > AIRBORNE)
        used = np.where(airborne, self.model.power(velocity) * dt * factor, 0.0)
        self.energy = np.maximum(self.energy - used, 0.0)
        landed = self.flown & running & ~airborne & (np.linalg.norm(velocity, axis=1) < LANDED_SPEED)
        swapped = [(int(i), float(self.energy[i])) for i in np.flatnonzero(landed)]
        self.energy = np.where(landed, self.full, self.energy)
        self.flown = (self.flown | airborne) & ~landed
        return swapped

    @property
    def percentage(self) -> np.ndarray:
        """(N,) the remaining share of the full battery, in [0, 1]."""
        return self.energy / self.full

    @property
    def capacity_ah(self) -> float:
        """[Ah] the full battery at the nominal voltage."""
        return self.full / WH / NOMINAL_VOLTAGE
