"""Camera model and image quality (SPEC section 1, paper section II.B).

The footprint's long side l = 2 h tan(alpha/2) lies across the direction of travel (along the
formation line), the short side w = 2 h tan(beta/2) along it. Image quality is the ground
sample distance gsd = l / W_px.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidCamera, InvalidQuality


@dataclass(frozen=True)
class Camera:
    """Identical nadir camera of every UAV: angles alpha (long side), beta [rad] and resolution."""

    horizontal_fov: float = math.radians(42.0)
    vertical_fov: float = 0.42
    image_width_px: int = 1920
    image_height_px: int = 1080

    def __post_init__(self) -> None:
        for name in ("horizontal_fov", "vertical_fov"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 < value < math.pi):
                raise InvalidCamera(f"camera.{name} = {value!r}: must be an angle in (0, pi) rad")
        for name in ("image_width_px", "image_height_px"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise InvalidCamera(f"camera.{name} = {value!r}: must be a positive pixel count")

    @property
    def length_per_altitude(self) -> float:
        """l / h = 2 tan(alpha/2): footprint length across track per metre of altitude."""
        return 2.0 * math.tan(self.horizontal_fov / 2.0)

    @property
    def width_per_altitude(self) -> float:
        """w / h = 2 tan(beta/2): footprint width along track per metre of altitude."""
        return 2.0 * math.tan(self.vertical_fov / 2.0)

    @property
    def aspect_ratio(self) -> float:
        """rho = l / w of the ground footprint."""
        return self.length_per_altitude / self.width_per_altitude

    def altitude(self, coverage_length: float | np.ndarray) -> float | np.ndarray:
        """Altitude h at which the footprint is ``coverage_length`` across track."""
        return coverage_length / self.length_per_altitude

    def coverage_length(self, altitude: float | np.ndarray) -> float | np.ndarray:
        """Footprint length l across track at ``altitude``."""
        return altitude * self.length_per_altitude

    def footprint_width(self, coverage_length: float | np.ndarray) -> float | np.ndarray:
        """Footprint width w along track for a footprint ``coverage_length`` across track."""
        return coverage_length / self.aspect_ratio

    def gsd(self, coverage_length: float | np.ndarray) -> float | np.ndarray:
        """Ground sample distance [m/px] of a footprint ``coverage_length`` across track."""
        return coverage_length / self.image_width_px

    def coverage_length_for_gsd(self, gsd: float) -> float:
        """Footprint length across track that images at ``gsd`` [m/px]."""
        return gsd * self.image_width_px


@dataclass(frozen=True)
class LineCamera:
    """The camera as the line uses it (SPEC section 13): neighbouring footprints overlap by the
    fraction ``side_overlap`` = s, so the ground a UAV adds to the line, its *share* e, is
    (1 - s) of its footprint's length l. Every layout, chain offset and transition is written in
    shares (they sum to L, the lane spacing, and the step between neighbours is the mean of their
    shares, (1 - s)(l_{i-1} + l_i)/2); altitude, footprint and GSD are the footprint's. With
    s = 0 (the paper) a share is its footprint, to the bit."""

    camera: Camera
    side_overlap: float = 0.0

    def __post_init__(self) -> None:
        s = self.side_overlap
        if not (math.isfinite(s) and 0.0 <= s < 0.95):
            raise InvalidQuality(f"quality.side_overlap = {s!r}: must be a fraction in [0, 0.95)")

    def footprint(self, share: float | np.ndarray) -> float | np.ndarray:
        """Footprint length l across track of a UAV whose share of the line is ``share``."""
        return share / (1.0 - self.side_overlap)

    def share(self, altitude: float | np.ndarray) -> float | np.ndarray:
        """The share of the line a UAV at ``altitude`` adds: (1 - s) of its footprint."""
        return (1.0 - self.side_overlap) * self.camera.coverage_length(altitude)

    def altitude(self, share: float | np.ndarray) -> float | np.ndarray:
        """Altitude h of a UAV whose share of the line is ``share``."""
        return self.camera.altitude(self.footprint(share))

    def footprint_width(self, share: float | np.ndarray) -> float | np.ndarray:
        """Footprint width w along track of a UAV whose share of the line is ``share``."""
        return self.camera.footprint_width(self.footprint(share))

    def gsd(self, share: float | np.ndarray) -> float | np.ndarray:
        """Ground sample distance [m/px] of a UAV whose share of the line is ``share``."""
        return self.camera.gsd(self.footprint(share))


def formation_coverage_length(
    camera: Camera, fleet_size: int, coverage_length: float = 0.0, gsd: float = 0.0, side_overlap: float = 0.0
) -> float:
    """Formation coverage length L = sum of the shares, from exactly one of L or the surveillance GSD.

    The user states image quality either as L directly or as a GSD; with N UAVs in surveillance
    each adds L / N, a share (1 - s) of its footprint gsd * W_px, so L = N (1 - s) gsd W_px.
    """
    if int(fleet_size) != fleet_size or fleet_size < 1:
        raise InvalidQuality(f"fleet.size = {fleet_size!r}: must be a positive number of UAVs")
    for name, value in (("quality.coverage_length", coverage_length), ("quality.gsd", gsd)):
        if not math.isfinite(value) or value < 0.0:
            raise InvalidQuality(f"{name} = {value!r}: must be finite and >= 0 (0 = use the other)")
    if (coverage_length > 0.0) == (gsd > 0.0):
        raise InvalidQuality(
            f"quality.coverage_length = {coverage_length!r}, quality.gsd = {gsd!r}: "
            "set exactly one of them > 0 (the other 0)"
        )
    if coverage_length > 0.0:
        return float(coverage_length)
    return float(fleet_size * (1.0 - side_overlap) * camera.coverage_length_for_gsd(gsd))


def footprint_corners(centre: np.ndarray, yaw: float, length: float, width: float) -> np.ndarray:
    """Corners (4, 2), counter-clockwise, of a footprint centred at ``centre``: ``width`` along
    the heading ``yaw`` (map angle of F's +y), ``length`` across it."""
    along = np.array([math.cos(yaw), math.sin(yaw)])
    across = np.array([math.sin(yaw), -math.cos(yaw)])
    hl, hw = length / 2.0, width / 2.0
    c = np.asarray(centre, dtype=float)[:2]
    return np.array([c + s * hl * across + u * hw * along for s, u in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
