"""Plan ⇄ ``dual_grasp_msgs/GraspPlan``: a lossless translation, nothing else.

Every sample array and parameter survives ``msg_to_plan(plan_to_msg(plan, stamp))``
bit for bit; the robot frames (4×4 → Pose → 4×4) to rounding (~1e-16). Orientations of
the object are sent as quaternions for ROS consumers *and* as the XYZ Euler angles
θ the plan holds, because a quaternion does not give back the Euler branch.

Reading a received message is :func:`dual_grasp.recording.plan_msg.plan_from_msg`, the same
reader ``dual-grasp analyze`` uses on recorded plans: the message's own shape, then plan.json's
validation (:meth:`Plan.from_dict`), with errors naming the message field.

Float64 sequences go through ``array.array``/``numpy`` buffers; only the per-sample
messages (Pose, Twist, Accel, JointTrajectoryPoint) are built one by one, with
slot-filling constructors (a 2000-sample plan converts in ~10-20 ms).
"""

from __future__ import annotations

import array
import json
import math
import struct
from collections.abc import Callable
from typing import Any

import numpy as np
import yaml
from builtin_interfaces.msg import Duration, Time
from dual_grasp_msgs.msg import GraspPlan
from geometry_msgs.msg import Accel, Point, Pose, Quaternion, Twist, Vector3
from scipy.spatial.transform import Rotation
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from dual_grasp.errors import ConfigError
from dual_grasp.model.kinematics import UR10E_JOINT_NAMES
from dual_grasp.model.path import rot_xyz
from dual_grasp.model.plan import SCHEMA, Plan, plain_data
from dual_grasp.nodes import cdr
from dual_grasp.recording.plan_msg import SCALAR_SAMPLES, gc_paused, plan_from_fields, plan_from_msg

FRAME_ID = "world"  # F_0

# Per-sample messages are built by filling their slots: rosidl_generator_py messages (Jazzy)
# keep field <name> in slot _<name> next to _check_fields, and their __init__ builds
# throw-away defaults for every field and imports inside each call, which makes a 2000-sample
# plan (26 000 small messages) ~6x slower. The layout is checked once, here.
_LAYOUT = {
    Point: ("x", "y", "z"), Quaternion: ("x", "y", "z", "w"), Pose: ("position", "orientation"),
    Vector3: ("x", "y", "z"), Twist: ("linear", "angular"), Accel: ("linear", "angular"),
    Duration: ("sec", "nanosec"),
    JointTrajectoryPoint: ("positions", "velocities", "accelerations", "effort", "time_from_start"),
}  # fmt: skip
for _cls, _fields in _LAYOUT.items():
    if list(_cls.__slots__) != [*(f"_{f}" for f in _fields), "_check_fields"]:
        raise ImportError(f"{_cls.__name__}: unexpected rosidl message layout {_cls.__slots__}; "
                          "dual_grasp.nodes.convert supports the ROS 2 Jazzy generator")  # fmt: skip
_new = object.__new__


def _point(x: float, y: float, z: float) -> Point:
    m = _new(Point)
    m._x, m._y, m._z, m._check_fields = x, y, z, False
    return m


def _vector3(x: float, y: float, z: float) -> Vector3:
    m = _new(Vector3)
    m._x, m._y, m._z, m._check_fields = x, y, z, False
    return m


def _pose_msg(x: float, y: float, z: float, qx: float, qy: float, qz: float, qw: float) -> Pose:
    q = _new(Quaternion)
    q._x, q._y, q._z, q._w, q._check_fields = qx, qy, qz, qw, False
    m = _new(Pose)
    m._position, m._orientation, m._check_fields = _point(x, y, z), q, False
    return m


def _twist(linear: Vector3, angular: Vector3) -> Twist:
    m = _new(Twist)
    m._linear, m._angular, m._check_fields = linear, angular, False
    return m


def _accel(linear: Vector3, angular: Vector3) -> Accel:
    m = _new(Accel)
    m._linear, m._angular, m._check_fields = linear, angular, False
    return m


def _trajectory_point(positions: list[float], velocities: list[float], sec: int, nanosec: int) -> JointTrajectoryPoint:
    d = _new(Duration)
    d._sec, d._nanosec, d._check_fields = sec, nanosec, False
    m = _new(JointTrajectoryPoint)
    m._positions, m._velocities = array.array("d", positions), array.array("d", velocities)
    m._accelerations, m._effort, m._time_from_start, m._check_fields = array.array("d"), array.array("d"), d, False
    return m


def seconds(stamp: Time) -> float:
    """A ``builtin_interfaces/Time`` (header stamp) in seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


def joint_names(side: str) -> list[str]:
    """UR joint names of one robot, prefixed ``<side>_`` (docs/design.md, "ROS interfaces")."""
    return [f"{side}_{name}" for name in UR10E_JOINT_NAMES]


def plan_to_msg(plan: Plan, stamp: Time) -> GraspPlan:
    """Translate a plan into a GraspPlan message.

    Parameters
    ----------
    plan:
        The plan (n samples).
    stamp:
        Time at which s = 0 is executed; becomes ``header.stamp`` of the plan and of both
        joint trajectories.

    Returns
    -------
    GraspPlan
        Sample arrays of n entries (3n for ``theta``, ``f_left``, ``f_right``).
    """
    p, smp, solver = plan.params, plan.samples, plan.solver
    msg = GraspPlan()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME_ID
    msg.motion = plan.motion
    msg.fp_mode = plan.fp_mode
    msg.friction_model = p.friction_model
    msg.t_e = float(plan.t_e)
    msg.objective = float(plan.objective)

    msg.solver_name = solver.name
    msg.solver_status = solver.status
    msg.solver_success = bool(solver.success)
    msg.iterations = int(solver.iterations)
    msg.solve_time = float(solver.wall_time_s)
    msg.build_time = float(solver.build_time_s)
    msg.intervals = int(solver.intervals)
    msg.t_lb = math.nan if solver.t_lb is None else float(solver.t_lb)

    for name in ("mass", "mu", "mu_star", "contact_radius", "width", "e_x", "e_y", "fp_min", "fp_max",
                 "k1", "k2", "g"):
        setattr(msg, name, float(getattr(p, name)))
    msg.inertia = _f64(p.inertia, 9)
    msg.r_bl = _f64(p.R_bl, 9)
    msg.qd_max = _f64(p.qd_max, 6)
    msg.u_max = _f64(p.u_max, 2)

    msg.left_base = _pose(plan.robots["left"].base)
    msg.left_tool = _pose(plan.robots["left"].tool)
    msg.right_base = _pose(plan.robots["right"].base)
    msg.right_tool = _pose(plan.robots["right"].tool)

    msg.path_yaml = yaml.safe_dump(plain_data(plan.path), sort_keys=False)
    msg.extras_json = json.dumps(plain_data(plan.extras)) if plan.extras else ""

    msg.time_from_start = _seq(smp.t)
    for name in SCALAR_SAMPLES:
        setattr(msg, name, _seq(getattr(smp, name)))
    with gc_paused():
        _fill_per_sample(msg, plan, stamp)
    msg.theta = _seq(smp.theta)
    msg.f_left = _seq(smp.f_left)
    msg.f_right = _seq(smp.f_right)
    msg.t_left_n = _seq(smp.t_left_N)
    msg.t_right_n = _seq(smp.t_right_N)
    return msg


def _fill_per_sample(msg: GraspPlan, plan: Plan, stamp: Time) -> None:
    """The per-sample message arrays: object poses/twists/accelerations, joint trajectories."""
    smp = plan.samples
    quats = Rotation.from_matrix(rot_xyz(smp.theta)).as_quat()  # (n, 4) x y z w
    msg.object_poses = [
        _pose_msg(x, y, z, qx, qy, qz, qw)
        for (x, y, z), (qx, qy, qz, qw) in zip(smp.r.tolist(), quats.tolist(), strict=True)
    ]
    msg.object_twists = _vector_pairs(_twist, smp.rd, smp.omega)
    msg.object_accels = _vector_pairs(_accel, smp.rdd, smp.omegad)
    durations = _durations(smp.t)
    msg.left_trajectory = _trajectory("left", stamp, smp.q_left, smp.qd_left, durations)
    msg.right_trajectory = _trajectory("right", stamp, smp.q_right, smp.qd_right, durations)


def msg_to_plan(msg: GraspPlan) -> Plan:
    """A GraspPlan message as a validated plan; a ConfigError names the malformed field
    (:func:`dual_grasp.recording.plan_msg.plan_from_msg`, shared with the analysis of recorded plans)."""
    return plan_from_msg(msg, Plan.from_dict, SCHEMA)


# ----------------------------------------------------------------------------- helpers
def _f64(a: np.ndarray, size: int) -> np.ndarray:
    """A fresh float64 copy of ``a``, flattened row-major, for a fixed-size array field."""
    return np.array(a, dtype=np.float64).reshape(size)


def _seq(a: np.ndarray) -> array.array:
    """A float64[] sequence field from an array of any shape (flattened row-major), via its buffer."""
    return array.array("d", np.ascontiguousarray(a, dtype=np.float64).tobytes())


def _vector_pairs(
    make: Callable[[Vector3, Vector3], Twist | Accel], linear: np.ndarray, angular: np.ndarray
) -> list[Any]:
    """Twist or Accel messages (``make`` = their constructor) from (n, 3) linear and angular parts."""
    return [
        make(_vector3(a, b, c), _vector3(d, e, f))
        for (a, b, c), (d, e, f) in zip(linear.tolist(), angular.tolist(), strict=True)
    ]


def _durations(t: np.ndarray) -> list[tuple[int, int]]:
    """(sec, nanosec) of each sample time, rounded to the nanosecond."""
    ns = np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)
    sec, nsec = np.divmod(ns, 1_000_000_000)
    return list(zip(sec.tolist(), nsec.tolist(), strict=True))


def _trajectory(
    side: str, stamp: Time, q: np.ndarray, qd: np.ndarray, durations: list[tuple[int, int]]
) -> JointTrajectory:
    traj = JointTrajectory()
    traj.header.stamp = stamp
    traj.header.frame_id = FRAME_ID
    traj.joint_names = joint_names(side)
    traj.points = [
        _trajectory_point(pos, vel, sec, nsec)
        for pos, vel, (sec, nsec) in zip(q.tolist(), qd.tolist(), durations, strict=True)
    ]
    return traj


def _pose(T: np.ndarray) -> Pose:
    """A (4, 4) homogeneous transform as a Pose."""
    x, y, z = np.asarray(T, dtype=float)[:3, 3].tolist()
    qx, qy, qz, qw = Rotation.from_matrix(np.asarray(T, dtype=float)[:3, :3]).as_quat().tolist()
    return Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def plan_from_cdr(data: bytes) -> tuple[Plan, float]:
    """A serialized GraspPlan (a ``raw=True`` subscription's bytes) as a validated plan and its ``header.stamp`` (s),
    like :func:`msg_to_plan` but without rclpy's message objects (:func:`dual_grasp.nodes.cdr.decode_grasp_plan`:
    ~2 ms instead of 60-130 ms for a 1000-sample plan); a ConfigError names the malformed field, or ``GraspPlan``
    for bytes that are not a whole message."""
    try:
        fields, samples = cdr.decode_grasp_plan(data)
    except (ValueError, struct.error, UnicodeDecodeError) as exc:
        raise ConfigError("GraspPlan", f"not a complete serialized message ({exc})") from None
    return plan_from_fields(fields, samples, Plan.from_dict, SCHEMA), seconds(fields.header.stamp)
