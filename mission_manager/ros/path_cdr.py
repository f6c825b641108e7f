"""Read a serialised nav_msgs/Path straight into numpy arrays, and write PoseStamped messages
straight from them.

rclpy's ``deserialize_message`` builds one Python object per pose (and per header, point and
quaternion) while holding the GIL: 0.4 s for the 18 000 poses of a fine grid, during which no
other thread of the process runs — in `bringup` that stalls the setpoint stream. The waypoints
are read here instead, vectorised, from the CDR bytes (little- or big-endian XCDR1, as every
ROS 2 RMW sends them): a Path whose poses all carry the same frame_id (what the coverage planner
publishes) is a header, a count and fixed-size records after the first one. Anything else
falls back to ``deserialize_message`` and gives the same arrays. The other way, the setpoint
stream's N PoseStamped per tick are written as CDR bytes from one numpy array
(``pose_stamped_cdr``): building and serialising 50 message objects took 1 ms a tick, a
tenth of the period at 100 Hz; rclpy publishes the bytes as they are.

CDR layout (alignment relative to the byte after the 4-byte encapsulation header):
``Path = {Header header; PoseStamped[] poses}``, ``Header = {int32 sec; uint32 nanosec;
string frame_id}`` (string = uint32 length with the NUL, the bytes, the NUL),
``PoseStamped = {Header; Point (3 float64, aligned 8); Quaternion (4 float64)}``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
from nav_msgs.msg import Path
from rclpy.serialization import deserialize_message

ENCAPSULATION = 4


@dataclass(frozen=True)
class PathArrays:
    """A Path's frame and its poses: positions (k, 3) and orientations (k, 4) as x, y, z, w."""

    frame_id: str
    positions: np.ndarray
    orientations: np.ndarray


def from_message(msg: Path) -> PathArrays:
    """The arrays of a Path message (the reference the fast reader is tested against)."""
    pos = np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in msg.poses], dtype=float)
    q = np.array(
        [(p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w) for p in msg.poses],
        dtype=float,
    )
    return PathArrays(msg.header.frame_id, pos.reshape(-1, 3), q.reshape(-1, 4))


def header_stamp(raw: bytes) -> float:
    """header.stamp [s] of any serialised message whose first field is a std_msgs/Header
    (int32 sec, uint32 nanosec right after the encapsulation), without deserialising it."""
    order = "<" if raw[1] == 1 else ">"
    sec, nanosec = struct.unpack_from(order + "iI", raw, ENCAPSULATION)
    return sec + nanosec * 1e-9


def _align(offset: int, n: int) -> int:
    rel = offset - ENCAPSULATION
    return offset + (-rel) % n


def read_path(raw: bytes) -> PathArrays:
    """The arrays of a serialised Path, without a Python object per pose."""
    fast = _read_uniform(raw)
    return fast if fast is not None else from_message(deserialize_message(raw, Path))


def _read_uniform(raw: bytes) -> PathArrays | None:
    """The fast path: None when the bytes are not a Path of uniform records (then the caller
    deserialises)."""
    if len(raw) < ENCAPSULATION + 16 or raw[0] != 0 or raw[1] not in (0, 1):
        return None
    order = "<" if raw[1] == 1 else ">"
    buf = memoryview(raw)

    def uint(offset: int) -> int:
        return int(np.frombuffer(buf, f"{order}u4", 1, offset)[0])

    def string(offset: int) -> tuple[str, int, int]:
        """(text, start of its length field, end) of the CDR string at ``offset``."""
        offset = _align(offset, 4)
        n = uint(offset)
        if n == 0 or offset + 4 + n > len(raw):
            raise ValueError("bad string")
        return bytes(buf[offset + 4 : offset + 4 + n - 1]).decode("utf-8"), offset, offset + 4 + n

    try:
        frame, _, at = string(ENCAPSULATION + 8)  # after the Path's stamp
        at = _align(at, 4)
        count = uint(at)
        at += 4
        values = []  # offset of the 7 doubles of the first and second records
        records = []
        for _ in range(min(count, 2)):
            rec = _align(at, 4)
            _, s0, s1 = string(rec + 8)  # after the pose's stamp
            values.append(_align(s1, 8))
            records.append((rec, s0 - rec, s1 - rec))
            at = values[-1] + 56
        if at > len(raw):
            return None
        f8 = f"{order}f8"
        out = np.empty((count, 7))
        if count:
            out[0] = np.frombuffer(buf, f8, 7, values[0])
        if count > 1:
            # From the second record on every record starts 8-aligned: with one frame_id they all
            # have the second one's size, so the rest is a strided view.
            rec, s0, s1 = records[1]
            stride = at - rec
            if rec + stride * (count - 1) > len(raw):
                return None
            block = np.lib.stride_tricks.as_strided(
                np.frombuffer(buf, np.uint8, len(raw) - rec, rec), shape=(count - 1, stride), strides=(stride, 1)
            )
            if not np.all(block[:, s0:s1] == block[0, s0:s1]):
                return None  # another frame_id somewhere: not uniform
            v0 = values[1] - rec
            out[1:] = np.ascontiguousarray(block[:, v0 : v0 + 56]).view(f8).reshape(count - 1, 7)
        return PathArrays(frame, out[:, :3].copy(), out[:, 3:].copy())
    except (ValueError, IndexError, UnicodeDecodeError):
        return None


_CDR_LE = b"\x00\x01\x00\x00"  # the encapsulation of little-endian XCDR1 (what rclpy sends on x86-64)


def pose_stamped_cdr(positions: np.ndarray, orientation: np.ndarray, stamp: float, frame_id: str) -> list[bytes]:
    """One serialised geometry_msgs/PoseStamped per row of ``positions`` (k, 3), all with
    ``orientation`` (x, y, z, w), ``stamp`` [s] and ``frame_id``: byte for byte what
    ``serialize_message`` gives (a test checks it), built as one array."""
    frame = frame_id.encode("utf-8") + b"\x00"
    head = 12 + len(frame)  # sec, nanosec, length, the string (offsets after the encapsulation)
    pad = -head % 8  # the Point's float64s are 8-aligned
    size = 4 + head + pad + 56
    sec, nanosec = divmod(round(stamp * 1e9), 1_000_000_000)  # as stamps.to_time
    prefix = _CDR_LE + struct.pack("<iII", sec, nanosec, len(frame)) + frame + b"\x00" * pad
    k = len(positions)
    out = np.empty((k, size), dtype=np.uint8)
    out[:, : len(prefix)] = np.frombuffer(prefix, np.uint8)
    values = np.empty((k, 7), dtype="<f8")
    values[:, :3] = positions
    values[:, 3:] = np.asarray(orientation, dtype=float)
    out[:, len(prefix) :] = values.view(np.uint8).reshape(k, 56)
    data = out.tobytes()
    return [data[i * size : (i + 1) * size] for i in range(k)]
