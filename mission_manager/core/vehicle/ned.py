"""ROS ENU (REP-103) <-> MAVLink local NED, and the position targets the bridge sends (SPEC §10).

A vehicle's LOCAL_NED frame has its origin where its estimator put it (usually where it was
armed or booted), x north, y east, z down; yaw is measured from north, clockwise. The `map`
frame is east-north-up with yaw from east, counter-clockwise. With ``offset`` the map-frame
position of the vehicle's local origin:

    x_N = y_E - offset_y,  y_N = x_E - offset_x,  z_N = -(z_E - offset_z),  yaw_N = pi/2 - yaw_E

Velocities convert like positions without the offset. The conversion is its own inverse up to
the offset, which the tests use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# POSITION_TARGET_TYPEMASK bits (MAVLink common.xml): a set bit means "ignore this field".
IGNORE_X, IGNORE_Y, IGNORE_Z = 1, 2, 4
IGNORE_VX, IGNORE_VY, IGNORE_VZ = 8, 16, 32
IGNORE_AX, IGNORE_AY, IGNORE_AZ = 64, 128, 256
IGNORE_YAW, IGNORE_YAW_RATE = 1024, 2048
IGNORE_ACCELERATION = IGNORE_AX | IGNORE_AY | IGNORE_AZ
IGNORE_VELOCITY = IGNORE_VX | IGNORE_VY | IGNORE_VZ
#: position, velocity feed-forward and yaw; no acceleration, no yaw rate
MASK_POSITION_VELOCITY_YAW = IGNORE_ACCELERATION | IGNORE_YAW_RATE
#: position and yaw only (a hold, or no feed-forward)
MASK_POSITION_YAW = MASK_POSITION_VELOCITY_YAW | IGNORE_VELOCITY


def wrap(angle: float) -> float:
    """``angle`` in (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def enu_to_ned(v: np.ndarray) -> np.ndarray:
    """A vector (..., 3) from ENU to NED axes: (n, e, d) = (y, x, -z)."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v: np.ndarray) -> np.ndarray:
    """A vector (..., 3) from NED to ENU axes: (x, y, z) = (e, n, -d)."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def yaw_enu_to_ned(yaw: float) -> float:
    """Heading from north, clockwise, of an ENU yaw (from east, counter-clockwise)."""
    return wrap(math.pi / 2.0 - yaw)


def yaw_ned_to_enu(yaw: float) -> float:
    return wrap(math.pi / 2.0 - yaw)


@dataclass(frozen=True)
class PositionTarget:
    """The fields of one SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED)."""

    position: tuple[float, float, float]  # x north, y east, z down [m] in the vehicle's local frame
    velocity: tuple[float, float, float]  # feed-forward, NED [m/s] (zeros when ignored)
    yaw: float  # [rad] from north, clockwise
    type_mask: int


def position_target(
    position_map: np.ndarray, yaw_map: float, offset_map: np.ndarray, velocity_map: np.ndarray | None
) -> PositionTarget:
    """The local-NED target of a map-frame setpoint for a vehicle whose local origin sits at
    ``offset_map``; ``velocity_map`` None sends position and yaw only."""
    p = enu_to_ned(np.asarray(position_map, dtype=float) - np.asarray(offset_map, dtype=float))
    if velocity_map is None:
        v, mask = np.zeros(3), MASK_POSITION_YAW
    else:
        v, mask = enu_to_ned(velocity_map), MASK_POSITION_VELOCITY_YAW
    return PositionTarget(
        (float(p[0]), float(p[1]), float(p[2])), (float(v[0]), float(v[1]), float(v[2])), yaw_enu_to_ned(yaw_map), mask
    )


def pose_in_map(position_ned: np.ndarray, offset_map: np.ndarray) -> np.ndarray:
    """The map-frame position of a LOCAL_POSITION_NED reading."""
    return ned_to_enu(position_ned) + np.asarray(offset_map, dtype=float)
