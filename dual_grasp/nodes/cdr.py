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
from types import SimpleNamespace

import numpy as np

from dual_grasp.errors import ConfigError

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


# ----------------------------------------------------------------------------- GraspPlan
_POSE_FIELDS = ("left_base", "left_tool", "right_base", "right_tool")
_SEQ_BEFORE_POSES = ("time_from_start", "s", "sd", "sdd", "sddd", "f_p", "fpd", "fpdd")
_SEQ_AFTER_TRAJECTORIES = ("f_left", "f_right", "t_left_n", "t_right_n")


class _PlanReader(_Reader):
    """The primitives of a GraspPlan body; float64 arrays as numpy views of the received bytes."""

    __slots__ = ()

    def f64(self) -> float:
        self.align(8)
        (v,) = struct.unpack_from("<d", self.data, self.off)
        self.off += 8
        return v

    def i32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from("<i", self.data, self.off)
        self.off += 4
        return v

    def boolean(self) -> bool:
        (v,) = struct.unpack_from("<?", self.data, self.off)
        self.off += 1
        return v

    def fixed(self, n: int) -> np.ndarray:
        """``n`` float64 of a fixed-size array (or n·k of k-double structs), aligned."""
        if n:
            self.align(8)
        end = self.off + 8 * n
        if end > len(self.data):
            raise ValueError("message ends inside an array")
        a = np.frombuffer(self.data, dtype="<f8", count=n, offset=self.off)
        self.off = end
        return a

    def sequence(self, width: int = 1) -> np.ndarray:
        """A sequence of structs of ``width`` float64 each (float64[]: 1, Pose: 7, Twist/Accel: 6), (n, width)."""
        n = self.u32()
        return self.fixed(n * width).reshape(n, width)

    def pose(self) -> SimpleNamespace:
        x, y, z, qx, qy, qz, qw = self.fixed(7).tolist()
        return SimpleNamespace(position=SimpleNamespace(x=x, y=y, z=z),
                               orientation=SimpleNamespace(x=qx, y=qy, z=qz, w=qw))


def decode_grasp_plan(data: bytes) -> tuple[SimpleNamespace, dict[str, np.ndarray]]:
    """A serialized dual_grasp_msgs/GraspPlan without building a Python message object per sample.

    rclpy's ``deserialize_message`` takes 56-120 ms for a 1074-sample plan here (a Pose, Twist, Accel and two
    JointTrajectoryPoints per sample), in the step thread of a controller whose partner declares it silent after
    20 ms. Returns the message's other fields by their .msg names (``header`` with ``stamp``; the four robot
    poses with ``position``/``orientation``) and the plan.json ``samples`` arrays, as
    :func:`dual_grasp.recording.plan_msg.plan_from_fields` takes them.

    Raises
    ------
    ConfigError
        ``<side>_trajectory.points[i].<positions|velocities>`` when a point does not hold 6 joint values,
        ``<side>_trajectory.joint_names`` when a trajectory does not name 6 joints.
    ValueError, struct.error
        When ``data`` is not a complete little-endian CDR GraspPlan.
    """
    r = _PlanReader(data)
    sec, nsec = r.i32(), r.u32()
    f = SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nsec), frame_id=r.string()))
    f.motion, f.fp_mode, f.friction_model = r.string(), r.string(), r.string()
    f.t_e, f.objective = r.f64(), r.f64()
    f.solver_name, f.solver_status, f.solver_success = r.string(), r.string(), r.boolean()
    f.iterations, f.solve_time, f.build_time, f.intervals, f.t_lb = r.i32(), r.f64(), r.f64(), r.i32(), r.f64()
    f.mass, f.inertia = r.f64(), r.fixed(9)
    f.mu, f.mu_star, f.contact_radius, f.width, f.e_x, f.e_y = (r.f64() for _ in range(6))
    f.r_bl, f.fp_min, f.fp_max, f.qd_max, f.u_max = r.fixed(9), r.f64(), r.f64(), r.fixed(6), r.fixed(2)
    f.k1, f.k2, f.g = r.f64(), r.f64(), r.f64()
    for name in _POSE_FIELDS:
        setattr(f, name, r.pose())
    f.path_yaml, f.extras_json = r.string(), r.string()
    seqs = {name: r.sequence()[:, 0] for name in _SEQ_BEFORE_POSES}
    samples = {"t": seqs.pop("time_from_start"), **seqs}
    poses = r.sequence(7)
    samples["r"] = poses[:, :3]
    twists, accels = r.sequence(6), r.sequence(6)
    samples["rd"], samples["omega"] = twists[:, :3], twists[:, 3:]
    samples["rdd"], samples["omegad"] = accels[:, :3], accels[:, 3:]
    samples["theta"] = r.sequence()[:, 0]
    for side in ("left", "right"):
        samples[f"q_{side}"], samples[f"qd_{side}"] = _trajectory(r, side)
    for name in _SEQ_AFTER_TRAJECTORIES:
        samples[name] = r.sequence()[:, 0]
    samples["t_left_N"], samples["t_right_N"] = samples.pop("t_left_n"), samples.pop("t_right_n")
    return f, samples


def _trajectory(r: _PlanReader, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(n, 6) positions and velocities of a trajectory_msgs/JointTrajectory's points."""
    r.i32(), r.u32()
    r.skip_string()
    names = r.u32()
    for _ in range(names):
        r.skip_string()
    if names != 6:
        raise ConfigError(f"{side}_trajectory.joint_names", f"must name 6 joints, got {names}")
    n = r.u32()
    fast = _uniform_points(r, n)
    if fast is not None:
        return fast
    points = []
    for _ in range(n):
        points.append((r.sequence(), r.sequence()))
        r.sequence(), r.sequence()  # accelerations, effort
        r.i32(), r.u32()  # time_from_start
    arrays = []
    for k, attr in enumerate(("positions", "velocities")):
        bad = next((i for i, p in enumerate(points) if len(p[k]) != 6), None)
        if bad is not None:
            raise ConfigError(f"{side}_trajectory.points[{bad}].{attr}",
                              f"must hold 6 joint values, got {len(points[bad][k])}")
        arrays.append(np.concatenate([p[k] for p in points]).reshape(n, 6) if n else np.empty((0, 6)))
    return arrays[0], arrays[1]


def _uniform_points(r: _PlanReader, n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``n`` JointTrajectoryPoints gathered with numpy when every one holds 6 positions, 6 velocities, no
    accelerations and no effort (how ``plan_to_msg`` writes them); None (nothing read) otherwise.

    Such a point is the positions' length, padding up to the doubles' 8-byte alignment (4 bytes or none), 48 bytes,
    the velocities' length, padding again, 48 bytes, two empty lengths and the Duration: 128 bytes from an 8-byte
    aligned start, which the next point then has too; 124 from a start 4 bytes past it.
    """
    if n == 0 or r.off % 4:
        return None
    size = len(r.data) - 4  # the body: CDR aligns relative to its start
    first = r.off - 4
    o = first + 128 * np.arange(n) - (4 * (np.arange(n) > 0) if first % 8 else 0)  # each point's start
    if o[-1] + 128 > size + 4 * (o[-1] % 8 != 0):
        return None
    u32 = np.frombuffer(r.data, dtype="<u4", count=size // 4, offset=4)
    f64 = np.frombuffer(r.data, dtype="<f8", count=size // 8, offset=4)
    q_at = o + 4 + np.where(o % 8 == 0, 4, 0)
    qd_at = q_at + 52 + np.where((q_at + 52) % 8 == 0, 0, 4)
    rest = (qd_at + 48) // 4
    if not (np.all(u32[o // 4] == 6) and np.all(u32[(q_at + 48) // 4] == 6) and not u32[rest].any()
            and not u32[rest + 1].any()):
        return None
    r.off = 4 + int(qd_at[-1]) + 64
    six = np.arange(6)
    return f64[(q_at // 8)[:, None] + six], f64[(qd_at // 8)[:, None] + six]
