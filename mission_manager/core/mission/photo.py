"""A survey camera's frames (SPEC section 13, ``camera.mode: photo``): the trigger distance that
keeps the front overlap, and the ground speed the trigger interval and the motion blur allow.

A frame covers w along track (its footprint's short side); frames d <= (1 - f) w apart overlap
by at least f. They are laid TRACKING_ROOM closer than that, d = (1 - f) w (1 - TRACKING_ROOM):
a frame is taken where the vehicle is when it falls due, and a vehicle lags its setpoints by a
speed-dependent distance that shrinks as it slows (0.6 m between two frames 8 m apart as the
simulated fleet stops at a lane's end), so the overlap as taken still reaches f, as a
photogrammetry pilot asks for a few per cent more than the least he accepts. The camera cannot
take frames closer than ``trigger_interval`` in time, so the ground speed is at most
d / trigger_interval; during ``exposure_time`` the image smears by
speed * exposure_time on the ground, at most ``max_blur_px`` pixels of the footprint's GSD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidQuality

#: Frames are laid this much closer than the front overlap demands: room for the vehicle's
#: tracking error between two frames (10 % of a frame step)
TRACKING_ROOM = 0.1


@dataclass(frozen=True)
class PhotoSettings:
    """The camera's trigger and exposure and the frames' quality (camera.* and quality.*)."""

    trigger_interval: float = 2.0  # [s] shortest time between two frames
    exposure_time: float = 0.001  # [s]
    front_overlap: float = 0.0  # f: fraction of a frame the next one repeats along track
    max_blur_px: float = 0.5  # [px] smear during the exposure

    def __post_init__(self) -> None:
        checks = (
            ("camera.trigger_interval", self.trigger_interval, math.inf, "a time > 0 s"),
            ("camera.exposure_time", self.exposure_time, 1.0, "a time in (0, 1] s"),
            ("quality.max_blur_px", self.max_blur_px, math.inf, "a pixel count > 0"),
        )
        for name, value, high, what in checks:
            if not (math.isfinite(value) and 0.0 < value <= high):
                raise InvalidQuality(f"{name} = {value!r}: must be {what}")
        if not (math.isfinite(self.front_overlap) and 0.0 <= self.front_overlap < 0.95):
            raise InvalidQuality(f"quality.front_overlap = {self.front_overlap!r}: must be a fraction in [0, 0.95)")

    def trigger_distance(self, width: float | np.ndarray) -> float | np.ndarray:
        """d = (1 - f) w (1 - TRACKING_ROOM): the along-track step between two frames of a
        footprint ``width`` long."""
        return (1.0 - self.front_overlap) * (1.0 - TRACKING_ROOM) * width

    def speed_bound(self, widths: np.ndarray, gsd: np.ndarray) -> SpeedBound:
        """The fastest ground speed every UAV's frames allow (footprint ``widths`` along track,
        ``gsd`` per UAV): the lower of the trigger rule and the blur rule, and who sets it (the
        first UAV of the lowest; the trigger rule where both give the same)."""
        widths, gsd = np.asarray(widths, dtype=float), np.asarray(gsd, dtype=float)
        trigger = self.trigger_distance(widths) / self.trigger_interval
        blur = self.max_blur_px * gsd / self.exposure_time
        i_t, i_b = int(np.argmin(trigger)), int(np.argmin(blur))
        if trigger[i_t] <= blur[i_b]:
            return SpeedBound(float(trigger[i_t]), "trigger_interval", i_t + 1)
        return SpeedBound(float(blur[i_b]), "motion_blur", i_b + 1)


@dataclass(frozen=True)
class SpeedBound:
    """The camera's speed bound [m/s], the rule that sets it and the UAV (1-based) it binds."""

    speed: float
    rule: str  # "trigger_interval" or "motion_blur"
    agent: int
