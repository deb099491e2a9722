"""Fast CDR (XCDR1, little endian) paths for the 500 Hz lockstep messages.

rclpy converts every received message into Python objects through their ``__init__``
(nested Header, Time, Vector3 …): ≈ 30 µs per WrenchStamped or JointState here, ≈ 200 µs per
lockstep step for the two controllers. Publishing a filled message costs its construction plus
``serialize``. The nodes therefore subscribe ``raw=True`` and publish ``bytes`` on the hot
topics, with the codecs below: a template of the serialized message is built once and only the
stamp and the numbers are packed into it per message; received bytes are read with
``struct.unpack_from``. The layouts are those of the ROS 2 .msg definitions (rosidl / Fast DDS
CDR: 4-byte encapsulation header, then each primitive aligned to its size relative to the
body); ``test/test_demo_cdr.py`` checks every codec against ``rclpy.serialization``.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

_ENCAP_LE = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_F6 = struct.Struct("<6d")


class _Writer:
    """Builds a CDR body with alignment; used once per template."""

    def __init__(self) -> None:
        self.buf = bytearray(_ENCAP_LE)

    def align(self, n: int) -> None:
        self.buf += b"\0" * ((-(len(self.buf) - 4)) % n)

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += _U32.pack(v)

    def string(self, s: str) -> None:
        b = s.encode() + b"\0"
        self.u32(len(b))
        self.buf += b

    def header(self, frame_id: str) -> int:
        """Stamp (zero) and frame_id; returns the stamp's offset."""
        self.align(4)
        off = len(self.buf)
        self.buf += bytes(8)
        self.string(frame_id)
        return off

    def doubles(self, n: int, prefixed: bool) -> int:
        """n zero doubles (with a sequence length when ``prefixed``); returns their offset."""
        if prefixed:
            self.u32(n)
        if n:
            self.align(8)
        off = len(self.buf)
        self.buf += bytes(8 * n)
        return off


class _Reader:
    """Reads a CDR body sequentially (little endian only: what Fast DDS sends on x86/ARM)."""

    __slots__ = ("data", "off")

    def __init__(self, data: bytes, off: int = 4) -> None:
        if len(data) < 4 or data[1] != 1:
            raise ValueError("not a little-endian CDR message")
        self.data = data
        self.off = off

    def align(self, n: int) -> None:
        self.off += (-(self.off - 4)) % n

    def u32(self) -> int:
        self.align(4)
        (v,) = _U32.unpack_from(self.data, self.off)
        self.off += 4
        return v

    def skip_string(self) -> None:
        n = self.u32()
        self.off += n

    def string(self) -> str:
        n = self.u32()
        s = self.data[self.off:self.off + n - 1].decode()
        self.off += n
        return s

    def doubles(self) -> tuple[float, ...]:
        n = self.u32()
        if n:
            self.align(8)
        v = struct.unpack_from(f"<{n}d", self.data, self.off)
        self.off += 8 * n
        return v


def stamp_ns(sec: int, nanosec: int) -> int:
    """builtin_interfaces/Time → ns."""
    return sec * 1_000_000_000 + nanosec


def split_ns(t_ns: int) -> tuple[int, int]:
    """ns → (sec, nanosec) of builtin_interfaces/Time."""
    return t_ns // 1_000_000_000, t_ns % 1_000_000_000


class _StampedDoublesCodec:
    """A stamped message with a fixed frame_id followed by ``n`` float64 (WrenchStamped: 6, PoseStamped: 7)."""

    def __init__(self, frame_id: str, n: int) -> None:
        w = _Writer()
        self._t = w.header(frame_id)
        self._at = w.doubles(n, prefixed=False)
        self._tmpl = bytes(w.buf)
        self._values = struct.Struct(f"<{n}d")

    def _encode(self, sec: int, nanosec: int, values: Sequence[float]) -> bytes:
        b = bytearray(self._tmpl)
        _STAMP.pack_into(b, self._t, sec, nanosec)
        self._values.pack_into(b, self._at, *values)
        return bytes(b)


class WrenchStampedCodec(_StampedDoublesCodec):
    """geometry_msgs/WrenchStamped with a fixed frame_id: ``encode(sec, nsec, w6) -> bytes``."""

    def __init__(self, frame_id: str) -> None:
        super().__init__(frame_id, 6)

    def encode(self, sec: int, nanosec: int, wrench: Sequence[float]) -> bytes:
        """[fx, fy, fz, tx, ty, tz] at the stamp (sec, nanosec)."""
        return self._encode(sec, nanosec, wrench)


def decode_wrench_stamped(data: bytes) -> tuple[int, tuple[float, ...]]:
    """(stamp ns, (fx, fy, fz, tx, ty, tz)) of a serialized geometry_msgs/WrenchStamped."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    r = _Reader(data, 12)
    r.skip_string()
    r.align(8)
    return stamp_ns(sec, nsec), _F6.unpack_from(data, r.off)


class JointStateCodec:
    """sensor_msgs/JointState with fixed names: ``encode(sec, nsec, q6, qd6) -> bytes`` (no effort)."""

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        w = _Writer()
        self._t = w.header(frame_id)
        w.u32(len(names))
        for n in names:
            w.string(n)
        self._n = len(names)
        self._fmt = struct.Struct(f"<{self._n}d")
        self._q = w.doubles(self._n, prefixed=True)
        self._qd = w.doubles(self._n, prefixed=True)
        w.doubles(0, prefixed=True)
        self._tmpl = bytes(w.buf)

    def encode(self, sec: int, nanosec: int, q: Sequence[float], qd: Sequence[float]) -> bytes:
        """Positions q (rad) and velocities qd (rad/s), in the order of the names."""
        b = bytearray(self._tmpl)
        _STAMP.pack_into(b, self._t, sec, nanosec)
        self._fmt.pack_into(b, self._q, *q)
        self._fmt.pack_into(b, self._qd, *qd)
        return bytes(b)


def decode_joint_state(data: bytes) -> tuple[int, tuple[str, ...], tuple[float, ...]]:
    """(stamp ns, names, positions) of a serialized sensor_msgs/JointState."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    r = _Reader(data, 12)
    r.skip_string()
    names = tuple(r.string() for _ in range(r.u32()))
    return stamp_ns(sec, nsec), names, r.doubles()


class PoseStampedCodec(_StampedDoublesCodec):
    """geometry_msgs/PoseStamped with a fixed frame_id."""

    def __init__(self, frame_id: str) -> None:
        super().__init__(frame_id, 7)

    def encode(self, sec: int, nanosec: int, position: Sequence[float], quat_xyzw: Sequence[float]) -> bytes:
        """Position (m) and orientation quaternion (x, y, z, w)."""
        return self._encode(sec, nanosec, (*position, *quat_xyzw))


def encode_clock(sec: int, nanosec: int) -> bytes:
    """rosgraph_msgs/Clock."""
    return _ENCAP_LE + _STAMP.pack(sec, nanosec)


def encode_float64_array(values: Sequence[float]) -> bytes:
    """std_msgs/Float64MultiArray with an empty layout."""
    n = len(values)
    return _ENCAP_LE + (struct.pack(f"<III4x{n}d", 0, 0, n, *values) if n else struct.pack("<III", 0, 0, 0))


def decode_float64_array(data: bytes) -> tuple[float, ...]:
    """The data of a serialized std_msgs/Float64MultiArray (any layout)."""
    r = _Reader(data)
    for _ in range(r.u32()):  # layout.dim: MultiArrayDimension {string label, uint32 size, uint32 stride}
        r.skip_string()
        r.off += 8
    r.u32()  # layout.data_offset
    return r.doubles()
