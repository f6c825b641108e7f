"""The physical envelope of every agent (SPEC section 8): altitude bounds, climb and descent
rates, horizontal speed and acceleration, and the coarsest GSD a layout may give.

A layout (coverage length per agent) is admissible when every agent's altitude lies in the
bounds and every GSD is at most ``max_gsd``; transitions between admissible layouts are paced
by the rates (see ``transition``), so every setpoint stays inside the envelope.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import AboveMaxAltitude, AboveMaxGsd, BelowMinAltitude, InvalidLimits
from ...parameters import default
from .camera import LineCamera


@dataclass(frozen=True)
class Envelope:
    """Bounds of every agent. ``min_altitude`` / ``max_altitude`` / ``max_gsd`` 0 = no bound."""

    min_altitude: float = default("limits.min_altitude")
    max_altitude: float = default("limits.max_altitude")
    max_climb_rate: float = default("limits.max_climb_rate")
    max_descent_rate: float = default("limits.max_descent_rate")
    max_agent_speed: float = default("limits.max_agent_speed")
    max_agent_acceleration: float = default("limits.max_agent_acceleration")
    max_gsd: float = default("quality.max_gsd")

    def __post_init__(self) -> None:
        for name in ("min_altitude", "max_altitude", "max_gsd"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InvalidLimits(f"{_param(name)} = {value!r}: must be finite and >= 0 (0 = no bound)")
        for name in ("max_climb_rate", "max_descent_rate", "max_agent_speed", "max_agent_acceleration"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidLimits(f"{_param(name)} = {value!r}: must be finite and > 0")
        if self.max_altitude > 0.0 and self.min_altitude > self.max_altitude:
            raise InvalidLimits(
                f"limits.min_altitude = {self.min_altitude} m is above limits.max_altitude = {self.max_altitude} m"
            )

    def check_layout(
        self, lengths: np.ndarray, camera: LineCamera, what: str, active: np.ndarray | None = None
    ) -> None:
        """Raise the bound's error type if any agent of the layout ``lengths`` leaves the
        envelope; ``what`` names the layout in the message (e.g. "the surveillance plan").
        With ``active`` (N,) bool only those agents are checked (the others hold elsewhere)."""
        alt = np.atleast_1d(np.asarray(camera.altitude(np.asarray(lengths, dtype=float)), dtype=float))
        gsd = np.atleast_1d(np.asarray(camera.gsd(np.asarray(lengths, dtype=float)), dtype=float))
        if active is not None:
            alt = np.where(active, alt, self.min_altitude)
            gsd = np.where(active, gsd, 0.0)
        if self.max_altitude > 0.0 and alt.max() > self.max_altitude * (1.0 + 1e-12):
            i = int(np.argmax(alt))
            raise AboveMaxAltitude(
                f"{what} puts agent {i + 1} at {alt[i]:.2f} m, above limits.max_altitude = {self.max_altitude:g} m"
            )
        if self.min_altitude > 0.0 and alt.min() < self.min_altitude * (1.0 - 1e-12):
            i = int(np.argmin(alt))
            raise BelowMinAltitude(
                f"{what} puts agent {i + 1} at {alt[i]:.2f} m, below limits.min_altitude = {self.min_altitude:g} m"
            )
        if self.max_gsd > 0.0 and gsd.max() > self.max_gsd * (1.0 + 1e-12):
            i = int(np.argmax(gsd))
            raise AboveMaxGsd(
                f"{what} gives agent {i + 1} a GSD of {gsd[i] * 1000:.2f} mm/px, coarser than "
                f"quality.max_gsd = {self.max_gsd * 1000:.2f} mm/px"
            )


def _param(field: str) -> str:
    return ("quality." if field == "max_gsd" else "limits.") + field
