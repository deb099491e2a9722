"""Plan ⇄ GraspPlan conversion: lossless round trip and clear errors.

The plans here are synthetic (numpy): these tests check the translation, not planning. How fast the
conversion is, is measured by benchmarks/convert_bench.py, not asserted here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from dual_grasp_msgs.msg import GraspPlan
from geometry_msgs.msg import Point, Pose
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from trajectory_msgs.msg import JointTrajectoryPoint

from dual_grasp.errors import ConfigError
from dual_grasp.model.path import rot_xyz
from dual_grasp.model.plan import SAMPLE_FIELDS, Plan, PlanParams, PlanSamples, RobotFrames, SolverStats
from dual_grasp.nodes.convert import msg_to_plan, plan_from_cdr, plan_to_msg, seconds

STAMP = Time(sec=1_700_000_000, nanosec=250_000_000)


def _frame(rot: list[list[float]], xyz: list[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot
    T[:3, 3] = xyz
    return T


def fake_plan(n: int = 2000, t_lb: float | None = 1.234, seed: int = 0) -> Plan:
    """A plan with random samples on a 4 ms grid and the DESIGN.md scene parameters."""
    rng = np.random.default_rng(seed)
    dt = 0.004
    arrays = {name: rng.normal(size=(n, *tail)) for name, tail in SAMPLE_FIELDS.items()}
    arrays["t"] = np.arange(n) * dt
    arrays["theta"] = rng.uniform(-0.5, 0.5, size=(n, 3))
    params = PlanParams(
        mass=2.022, inertia=np.diag([0.01142, 0.01565, 0.00925]), mu=math.tan(math.radians(28)),
        mu_star=0.9 * math.tan(math.radians(28)), contact_radius=0.05, width=0.122, e_x=0.03, e_y=0.0,
        R_bl=np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]), fp_min=5.0, fp_max=50.0, qd_max=np.full(6, 1.05),
        u_max=np.array([5.0, 5.0]), k1=10.0, k2=0.01, g=9.81, friction_model="limit_surface",
    )  # fmt: skip
    tool = _frame(np.eye(3).tolist(), [0, 0, 0.02])
    robots = {
        "left": RobotFrames(base=_frame([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], [0, -0.75, 0]), tool=tool),
        "right": RobotFrames(base=_frame([[0, -1, 0], [1, 0, 0], [0, 0, 1]], [0, 0.75, 0]), tool=tool.copy()),
    }
    path = {
        "name": "fake", "degree": 4, "position_control_points": rng.normal(size=(6, 3)).tolist(),
        "angle_control_points": rng.normal(size=(6, 3)).tolist(), "knots": [0.0] * 5 + [0.5] + [1.0] * 5,
    }  # fmt: skip
    return Plan(
        motion="fake", fp_mode="variable", t_e=float(arrays["t"][-1]), objective=3.14159,
        solver=SolverStats(name="ipopt", status="Solve_Succeeded", success=True, iterations=42, wall_time_s=0.5,
                           intervals=60, build_time_s=0.1, t_lb=t_lb),
        params=params, robots=robots, path=path, samples=PlanSamples(**arrays),
        extras={"recheck": {"friction": 0.99, "qd": 0.5}},
    )  # fmt: skip


def _assert_same(a: Plan, b: Plan) -> None:
    for name in SAMPLE_FIELDS:
        np.testing.assert_array_equal(getattr(a.samples, name), getattr(b.samples, name), err_msg=name)
    da, db = a.to_dict(), b.to_dict()
    ra, rb = da.pop("robots"), db.pop("robots")
    assert da == db
    for side in ("left", "right"):
        for key in ("base", "tool"):
            np.testing.assert_allclose(rb[side][key], ra[side][key], atol=1e-15, err_msg=f"{side}.{key}")


@pytest.mark.parametrize("t_lb", [1.234, None])
def test_round_trip_is_exact(t_lb):
    plan = fake_plan(t_lb=t_lb)
    msg = plan_to_msg(plan, STAMP)
    back = msg_to_plan(msg)
    _assert_same(plan, back)
    assert back.solver == plan.solver and back.solver.t_lb == t_lb


def test_round_trip_through_cdr_serialization():
    plan = fake_plan(n=50)
    wire = serialize_message(plan_to_msg(plan, STAMP))
    msg = deserialize_message(wire, GraspPlan)
    assert msg.header.stamp == STAMP and msg.header.frame_id == "world"
    _assert_same(plan, msg_to_plan(msg))


@pytest.mark.parametrize("n", [2, 3, 51])  # the points' alignment alternates: odd and even counts
def test_raw_bytes_decode_to_the_same_plan(n):
    """What the controllers and the simulator subscribe to (``raw=True``): the serialized bytes, decoded without
    rclpy's message objects, give the plan ``msg_to_plan`` gives, and the header stamp."""
    plan = fake_plan(n=n)
    msg = plan_to_msg(plan, STAMP)
    wire = serialize_message(msg)
    back, stamp = plan_from_cdr(wire)
    _assert_same(msg_to_plan(deserialize_message(wire, GraspPlan)), back)
    _assert_same(plan, back)
    assert stamp == seconds(STAMP)
    # the points' general layout (accelerations sent too) takes the sequential reader: the same plan
    for traj in (msg.left_trajectory, msg.right_trajectory):
        for p in traj.points:
            p.accelerations = [0.5] * 6
    _assert_same(plan, plan_from_cdr(serialize_message(msg))[0])


@pytest.mark.parametrize("cut", [10, 300, 0.5, 0.9])  # in the header, the strings, the samples, the contact forces
def test_truncated_bytes_are_one_error(cut):
    wire = serialize_message(plan_to_msg(fake_plan(n=40), STAMP))
    end = int(len(wire) * cut) if isinstance(cut, float) else cut
    with pytest.raises(ConfigError) as info:
        plan_from_cdr(wire[:end])
    assert info.value.field == "GraspPlan" and "\n" not in str(info.value)


def test_every_cut_of_the_bytes_is_one_error_or_the_whole_plan():
    """Bytes cut anywhere (a message ends early, or only padding is lost) decode to the plan or give one ConfigError
    naming GraspPlan: never another exception in a node's callback."""
    plan = fake_plan(n=3)
    wire = serialize_message(plan_to_msg(plan, STAMP))
    for end in range(len(wire)):
        try:
            back, _ = plan_from_cdr(wire[:end])
        except ConfigError as exc:
            assert exc.field == "GraspPlan", (end, str(exc))
        else:
            _assert_same(plan, back)


def test_message_layout_for_ros_consumers():
    plan = fake_plan(n=20)
    msg = plan_to_msg(plan, STAMP)
    assert len(msg.time_from_start) == len(msg.object_poses) == len(msg.left_trajectory.points) == 20
    assert len(msg.theta) == len(msg.f_left) == 60
    assert msg.left_trajectory.joint_names[0] == "left_shoulder_pan_joint"
    assert msg.right_trajectory.joint_names[-1] == "right_wrist_3_joint"
    assert msg.right_trajectory.header.stamp == STAMP
    pt = msg.left_trajectory.points[7]
    assert pt.time_from_start.sec * 1e9 + pt.time_from_start.nanosec == round(plan.samples.t[7] * 1e9)
    np.testing.assert_array_equal(pt.positions, plan.samples.q_left[7])
    np.testing.assert_array_equal(pt.velocities, plan.samples.qd_left[7])
    q = msg.object_poses[7].orientation
    R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    np.testing.assert_allclose(R, rot_xyz(plan.samples.theta[7]), atol=1e-14)
    x, y, z = plan.samples.r[7]
    assert msg.object_poses[7] == Pose(position=Point(x=x, y=y, z=z), orientation=q)  # slot-built == __init__-built
    assert pt == JointTrajectoryPoint(positions=pt.positions, velocities=pt.velocities,
                                      time_from_start=Duration(sec=pt.time_from_start.sec,
                                                               nanosec=pt.time_from_start.nanosec))
    assert msg.object_twists[7].angular.y == plan.samples.omega[7, 1]
    assert msg.object_accels[7].linear.z == plan.samples.rdd[7, 2]
    assert list(msg.r_bl) == [1.0, 0, 0, 0, 0, 1, 0, -1, 0]
    assert msg.left_base.position.y == -0.75


def _drop_last(msg: GraspPlan, field: str) -> None:
    setattr(msg, field, getattr(msg, field)[:-1])


def _set(field: str, value):
    return lambda msg: setattr(msg, field, value)


def _time_backwards(msg: GraspPlan) -> None:
    t = np.array(msg.time_from_start)
    t[3], t[4] = t[4], t[3]
    msg.time_from_start = t.tolist()


def _nan_fp(msg: GraspPlan) -> None:
    msg.f_p[5] = float("nan")


def _short_point(msg: GraspPlan) -> None:
    msg.left_trajectory.points[3].positions = [0.0] * 5


def _no_quaternion(msg: GraspPlan) -> None:
    msg.right_tool.orientation.w = 0.0


@pytest.mark.parametrize(
    ("corrupt", "field"),
    [
        (lambda m: _drop_last(m, "s"), "s"),
        (lambda m: _drop_last(m, "object_poses"), "object_poses"),
        (lambda m: _drop_last(m, "t_right_n"), "t_right_n"),
        (lambda m: _drop_last(m, "theta"), "theta"),
        (_time_backwards, "time_from_start"),
        (_nan_fp, "f_p"),
        (_short_point, "left_trajectory.points[3].positions"),
        (_no_quaternion, "right_tool.orientation"),
        (_set("fp_mode", "sometimes"), "fp_mode"),
        (_set("friction_model", "coulomb"), "friction_model"),
        (_set("mass", float("nan")), "mass"),
        (_set("path_yaml", "[unclosed"), "path_yaml"),
        (_set("path_yaml", ""), "path_yaml"),
        (_set("extras_json", "{"), "extras_json"),
    ],
)
@pytest.mark.parametrize("decode", [msg_to_plan, lambda m: plan_from_cdr(serialize_message(m))],
                         ids=["message", "raw bytes"])
def test_malformed_message_names_the_field(corrupt, field, decode):
    msg = plan_to_msg(fake_plan(n=30), STAMP)
    corrupt(msg)
    with pytest.raises(ConfigError) as info:
        decode(msg)
    assert info.value.field == field, str(info.value)
    assert "\n" not in str(info.value)
