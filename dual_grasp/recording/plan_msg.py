"""Reading a ``dual_grasp_msgs/GraspPlan`` message into a plan: the one reader of ``msg_to_plan`` and ``analyze``.

It reads fields by attribute access only, so it serves both rclpy messages (``nodes.convert.msg_to_plan``,
float64[] as ``array.array``) and rosbags' decoded dataclasses (``analysis.run``, float64[] as numpy
arrays): both have the .msg field names and both sequence types expose ``tobytes``. No ROS import.

Validation: the message's own shape (6 joint names, 6 values per trajectory point, 3·n entries of the
flattened arrays, finite non-zero base/tool quaternions, parsable ``path_yaml``/``extras_json``), then
that of plan.json (``Plan.from_dict``), whose key names are translated to the message's fields, so a
ConfigError says which GraspPlan field is wrong. The caller passes ``Plan.from_dict`` and the plan
schema because this room does not import the model (test/test_architecture.py).
"""

from __future__ import annotations

import contextlib
import gc
import json
import math
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from dual_grasp.errors import ConfigError

PlanT = TypeVar("PlanT")
SIDES = ("left", "right")
SCALAR_SAMPLES = ("s", "sd", "sdd", "sddd", "f_p", "fpd", "fpdd")  # per-sample float64[] fields, same name
_FLAT = ("theta", "f_left", "f_right")  # (n, 3) samples sent flattened, 3n entries
# libyaml's safe loader where PyYAML has it: the path's ~1000 tokens take 3 ms in pure Python, in a controller's
# step thread
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

# plan.json key → GraspPlan field, for error messages about a received message.
_MSG_FIELD = {
    "samples.t": "time_from_start", "samples.r": "object_poses", "samples.rd": "object_twists.linear",
    "samples.omega": "object_twists.angular", "samples.rdd": "object_accels.linear",
    "samples.omegad": "object_accels.angular", "samples.q_left": "left_trajectory.points.positions",
    "samples.qd_left": "left_trajectory.points.velocities", "samples.q_right": "right_trajectory.points.positions",
    "samples.qd_right": "right_trajectory.points.velocities", "samples.t_left_N": "t_left_n",
    "samples.t_right_N": "t_right_n", "params.R_bl": "r_bl", "params.friction_model": "friction_model",
    "solver": "solver_*", "path": "path_yaml",
}  # fmt: skip


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """No cyclic garbage collection while tens of thousands of small objects are created.

    Those allocations would trigger full collections of the whole process (~0.1 s in a
    node that has imported casadi and scipy); messages and sample tuples hold no reference cycles.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def plan_from_msg(msg: Any, from_dict: Callable[[dict[str, Any], str], PlanT], schema: str) -> PlanT:
    """A validated plan from a GraspPlan message (rclpy or rosbags).

    Parameters
    ----------
    msg : the message (n samples; ``theta``, ``f_left``, ``f_right`` flattened (3n,)).
    from_dict : ``Plan.from_dict`` (plan.json dict, source name → plan).
    schema : ``dual_grasp.model.plan.SCHEMA``.

    Raises
    ------
    ConfigError
        Naming the GraspPlan field that is malformed: arrays of different lengths, a
        flattened array whose length is not 3n, non-monotone or non-uniform time, NaN,
        unknown fp_mode/friction_model, unparsable path_yaml/extras_json.
    """
    with gc_paused():
        samples = _read_samples(msg)
    return plan_from_fields(msg, samples, from_dict, schema)


def plan_from_fields(msg: Any, samples: dict[str, Any], from_dict: Callable[[dict[str, Any], str], PlanT],
                     schema: str) -> PlanT:
    """:func:`plan_from_msg` for a message read elsewhere: ``msg`` has every GraspPlan field but the per-sample
    ones, which ``samples`` holds by their plan.json names (``theta``, ``f_left``, ``f_right`` still flattened,
    (3n,); ``r`` (n, 3), ``q_*``/``qd_*`` (n, 6)), e.g. from ``nodes.cdr.decode_grasp_plan``."""
    n = len(samples["t"])
    samples = {name: _rows(a, 3, name, n) if name in _FLAT else _arr(a) for name, a in samples.items()}
    try:
        path = yaml.load(msg.path_yaml, Loader=_YAML_LOADER)
    except yaml.YAMLError as exc:
        raise ConfigError("path_yaml", f"not valid YAML ({str(exc).splitlines()[0]})") from None
    try:
        extras = json.loads(msg.extras_json) if msg.extras_json else {}
    except json.JSONDecodeError as exc:
        raise ConfigError("extras_json", f"not valid JSON ({exc})") from None
    if not isinstance(extras, dict):
        raise ConfigError("extras_json", "must be a JSON object")

    d = {
        "schema": schema,
        "motion": msg.motion,
        "fp_mode": msg.fp_mode,
        "t_e": msg.t_e,
        "objective": msg.objective,
        "solver": {
            "name": msg.solver_name, "status": msg.solver_status, "success": msg.solver_success,
            "iterations": msg.iterations, "wall_time_s": msg.solve_time, "intervals": msg.intervals,
            "build_time_s": msg.build_time, "t_lb": None if math.isnan(msg.t_lb) else msg.t_lb,
        },
        "params": {
            "mass": msg.mass, "inertia": _arr(msg.inertia).reshape(3, 3), "mu": msg.mu, "mu_star": msg.mu_star,
            "contact_radius": msg.contact_radius, "width": msg.width, "e_x": msg.e_x, "e_y": msg.e_y,
            "R_bl": _arr(msg.r_bl).reshape(3, 3), "fp_min": msg.fp_min, "fp_max": msg.fp_max,
            "qd_max": _arr(msg.qd_max), "u_max": _arr(msg.u_max), "k1": msg.k1, "k2": msg.k2, "g": msg.g,
            "friction_model": msg.friction_model,
        },
        "robots": {
            side: {key: _matrix(getattr(msg, f"{side}_{key}"), f"{side}_{key}") for key in ("base", "tool")}
            for side in SIDES
        },
        "path": path,
        "samples": samples,
        "extras": extras,
    }  # fmt: skip
    try:
        return from_dict(d, "GraspPlan")
    except ConfigError as exc:
        raise _in_msg_terms(exc) from None


def _read_samples(msg: Any) -> dict[str, Any]:
    """The plan.json ``samples`` arrays of a message, ``theta``/``f_left``/``f_right`` flattened (shapes checked by
    :func:`plan_from_fields` and parse_samples)."""
    samples: dict[str, Any] = {"t": msg.time_from_start}
    for name in SCALAR_SAMPLES:
        samples[name] = getattr(msg, name)
    samples["r"] = np.array([(q.position.x, q.position.y, q.position.z) for q in msg.object_poses]).reshape(-1, 3)
    samples["rd"], samples["omega"] = _unpack_pairs(msg.object_twists)
    samples["rdd"], samples["omegad"] = _unpack_pairs(msg.object_accels)
    samples["theta"] = msg.theta
    for side in SIDES:
        traj = getattr(msg, f"{side}_trajectory")
        if len(traj.joint_names) != 6:
            raise ConfigError(f"{side}_trajectory.joint_names", f"must name 6 joints, got {len(traj.joint_names)}")
        samples[f"q_{side}"] = _points(traj.points, "positions", f"{side}_trajectory.points")
        samples[f"qd_{side}"] = _points(traj.points, "velocities", f"{side}_trajectory.points")
    samples["f_left"], samples["f_right"] = msg.f_left, msg.f_right
    samples["t_left_N"], samples["t_right_N"] = msg.t_left_n, msg.t_right_n
    return samples


def _arr(seq: Any) -> np.ndarray:
    """A float64 numpy copy of a sequence field (``array.array`` buffer or ndarray)."""
    return np.array(seq, dtype=np.float64)


def _rows(seq: Any, width: int, field: str, n: int) -> np.ndarray:
    a = _arr(seq)
    if a.size != width * n:
        raise ConfigError(field, f"has {a.size} entries, expected {width}·n = {width * n} (n = len(time_from_start))")
    return a.reshape(n, width)


def _unpack_pairs(items: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) linear and (n, 3) angular parts of Twist or Accel messages."""
    rows = np.array(
        [(v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z) for v in items]
    ).reshape(-1, 6)
    return rows[:, :3], rows[:, 3:]


def _points(points: list[Any], attr: str, field: str) -> np.ndarray:
    """(n, 6) ``attr`` of JointTrajectoryPoints, joined through their float64 buffers (the fast path)."""
    seqs = [getattr(p, attr) for p in points]
    bad = next((i for i, s in enumerate(seqs) if len(s) != 6), None)
    if bad is not None:
        raise ConfigError(f"{field}[{bad}].{attr}", f"must hold 6 joint values, got {len(seqs[bad])}")
    flat = np.frombuffer(b"".join(s.tobytes() for s in seqs), dtype=np.float64) if seqs else np.empty(0)
    return flat.reshape(-1, 6)


def _matrix(p: Any, field: str) -> np.ndarray:
    """A Pose as a (4, 4) homogeneous transform."""
    q = p.orientation
    quat = np.array([q.x, q.y, q.z, q.w])
    if not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
        raise ConfigError(f"{field}.orientation", "must be a finite, non-zero quaternion")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quat).as_matrix()
    T[:3, 3] = (p.position.x, p.position.y, p.position.z)
    return T


def _in_msg_terms(exc: ConfigError) -> ConfigError:
    """The same error with plan.json key names replaced by GraspPlan field names."""
    reason = str(exc)[len(exc.field) + 2 :]
    key = exc.field
    field = _MSG_FIELD.get(key)
    if field is None and key.startswith("robots."):
        _, side, which = key.split(".", 2)
        field = f"{side}_{which}"
    if field is None:
        field = key.split(".", 1)[1].lower() if key.startswith(("samples.", "params.")) else key
    return ConfigError(field, reason)
