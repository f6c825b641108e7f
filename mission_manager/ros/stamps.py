"""Time stamps, headers and yaw quaternions: the message helpers that need nothing of the
planning core (the independent coverage monitor uses them too)."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Quaternion
from std_msgs.msg import Header

FRAME = "map"


def to_time(seconds: float) -> TimeMsg:
    sec, nanosec = divmod(round(seconds * 1e9), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nanosec)


def from_time(stamp: TimeMsg) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def header(seconds: float) -> Header:
    return Header(stamp=to_time(seconds), frame_id=FRAME)


def yaw_quaternion(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_yaw(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
