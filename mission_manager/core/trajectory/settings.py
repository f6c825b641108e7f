"""Dynamics limits and solver settings of the leader trajectory (SPEC section 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import InvalidLimits
from ...parameters import default


@dataclass(frozen=True)
class TrajectorySettings:
    """Speed and acceleration bounds of the virtual leader and the optimiser's knobs."""

    degree: int = default("trajectory.degree")
    cruise_speed: float = default("limits.cruise_speed")
    max_speed: float = default("limits.max_speed")
    max_acceleration: float = default("limits.max_acceleration")
    altitude: float = 0.0  # z of the leader reference [m]
    samples_per_segment: int = default("trajectory.samples_per_segment")  # dense check: at least this many per segment
    check_interval: float = 1.0  # ... and at most this far apart [s]
    merge_collinear: bool = default("trajectory.merge_collinear")
    keep_segments: int = default("trajectory.keep_segments")  # waypoint segments kept at each lane end when merging
    cut_margin: float = 0.02  # cuts sit at (1 - margin) of the limit
    max_cut_rounds: int = 30
    max_stretch_rounds: int = default("trajectory.max_stretch_rounds")
    stretch_factor: float = 1.3
    # The dense check accepts a sample within this fraction above a limit: far above rounding
    # (~1e-15 relative, whatever the CPU), far below anything physical; the cuts sit at
    # (1 - cut_margin) of the limit, so a plan is never accepted or refused on the last bit.
    check_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if int(self.degree) != self.degree or self.degree < 5 or self.degree % 2 == 0:
            raise InvalidLimits(f"trajectory degree = {self.degree!r}: must be odd and >= 5 (Hermite form 2r + 1)")
        positive = ("cruise_speed", "max_speed", "max_acceleration", "check_interval", "stretch_factor")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidLimits(f"limits.{name} = {value!r}: must be finite and > 0")
        if self.cruise_speed > self.max_speed:
            raise InvalidLimits(
                f"limits.cruise_speed = {self.cruise_speed} m/s exceeds limits.max_speed = {self.max_speed} m/s"
            )
        if self.stretch_factor <= 1.0:
            raise InvalidLimits(f"stretch_factor = {self.stretch_factor}: must be > 1")
        if not (0.0 <= self.check_tolerance < 1e-2):
            raise InvalidLimits(f"check_tolerance = {self.check_tolerance}: must be in [0, 0.01)")
        if not (0.0 <= self.cut_margin < 0.5):
            raise InvalidLimits(f"cut_margin = {self.cut_margin}: must be in [0, 0.5)")
        if self.samples_per_segment < 2:
            raise InvalidLimits(f"samples_per_segment = {self.samples_per_segment}: must be >= 2")
        if not math.isfinite(self.altitude):
            raise InvalidLimits(f"leader altitude = {self.altitude!r}: must be finite")

    @property
    def order(self) -> int:
        """r: continuity order imposed at every knot (derivatives 0..r)."""
        return (self.degree - 1) // 2
