"""A little-endian XCDR1 writer (what every ROS 2 RMW sends on x86-64), for the messages the
setpoint stream publishes every tick: building a message of Python objects (a Point per agent)
and serialising it cost a third of a millisecond a tick at N = 50, written here from numpy
arrays it is a few tens of microseconds. rclpy publishes the bytes as they are; a test checks
that rclpy reads back exactly the message ``conversions`` would have built.

Alignment is relative to the byte after the 4-byte encapsulation header; a primitive of size
n is n-aligned; a sequence is a uint32 count, then its elements (no alignment when empty);
a string is a uint32 length with the NUL, the UTF-8 bytes and the NUL.
"""

from __future__ import annotations

import struct

import numpy as np

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE


class CdrWriter:
    """Append fields in declaration order; ``bytes()`` gives the serialised message."""

    def __init__(self) -> None:
        self._buf = bytearray(ENCAPSULATION)

    def _align(self, n: int) -> None:
        self._buf += b"\x00" * (-(len(self._buf) - 4) % n)

    def u8(self, value: int) -> None:
        self._buf.append(value & 0xFF)

    def u32(self, value: int) -> None:
        self._align(4)
        self._buf += struct.pack("<I", value)

    def i32(self, value: int) -> None:
        self._align(4)
        self._buf += struct.pack("<i", value)

    def f64(self, *values: float) -> None:
        self._align(8)
        self._buf += struct.pack(f"<{len(values)}d", *values)

    def string(self, text: str) -> None:
        data = text.encode("utf-8") + b"\x00"
        self.u32(len(data))
        self._buf += data

    def stamp(self, seconds: float, frame_id: str) -> None:
        """A std_msgs/Header (as ``stamps.to_time`` rounds the time)."""
        sec, nanosec = divmod(round(seconds * 1e9), 1_000_000_000)
        self.i32(sec)
        self.u32(nanosec)
        self.string(frame_id)

    def f64_array(self, values: np.ndarray, width: int = 1) -> None:
        """A sequence of float64 (``width`` 1) or of a struct of ``width`` float64 (Point,
        Vector3: 3): ``values`` (k,) or (k, width)."""
        a = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
        self.u32(len(a) // width)
        if len(a):
            self._align(8)
            self._buf += a.tobytes()

    def bool_array(self, values: np.ndarray) -> None:
        a = np.asarray(values, dtype=bool)
        self.u32(len(a))
        self._buf += a.astype(np.uint8).tobytes()

    def bytes(self) -> bytes:
        return bytes(self._buf)
