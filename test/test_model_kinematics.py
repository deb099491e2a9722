"""UR10e kinematics: FK/Jacobian/IK against finite differences, round trips and an independent IK."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from dual_grasp.errors import ReachabilityError
from dual_grasp.model.kinematics import UR10E_DH, Arm, nearest_solution, nearest_solutions, track_ik
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import Path, rot_xyz
from dual_grasp.model.scene import Scene

RNG = np.random.default_rng(11)



@pytest.fixture(scope="module", params=["left", "right"])
def arm(request: pytest.FixtureRequest, scene: Scene) -> Arm:
    return Arm.from_setup(scene.robot(request.param))


def _axial(m: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def test_dh_constants() -> None:
    assert UR10E_DH["d"] == (0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655)
    assert UR10E_DH["a"][1:3] == (-0.6127, -0.57155)


def test_palm_is_flange_plus_tool(arm: Arm) -> None:
    q = RNG.uniform(-math.pi, math.pi, 6)
    np.testing.assert_allclose(arm.fk(q), arm.fk_flange(q) @ arm.tool, atol=1e-14)
    T, J = arm.fk_jacobian(q)
    np.testing.assert_allclose(T, arm.fk(q), atol=1e-14)
    np.testing.assert_allclose(J, arm.jacobian(q), atol=1e-14)
    assert arm.manipulability(q) == pytest.approx(math.sqrt(abs(np.linalg.det(J @ J.T))), rel=1e-9)


def test_jacobian_matches_finite_differences(arm: Arm) -> None:
    h = 1e-7
    for _ in range(5):
        q = RNG.uniform(-math.pi, math.pi, 6)
        J = arm.jacobian(q)
        T0 = arm.fk(q)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            Tp, Tm = arm.fk(q + dq), arm.fk(q - dq)
            np.testing.assert_allclose(J[:3, i], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-7)
            w = _axial((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T)
            np.testing.assert_allclose(J[3:, i], w, atol=1e-7)


def test_every_branch_reproduces_the_pose(arm: Arm) -> None:
    for _ in range(50):
        q = RNG.uniform(-math.pi, math.pi, 6)
        T = arm.fk(q)
        sols = arm.ik(T)
        assert sols.shape == (8, 6)
        good = sols[~np.isnan(sols).any(axis=1)]
        assert len(good) >= 2
        for s in good:
            np.testing.assert_allclose(arm.fk(s), T, atol=1e-9)
        # round trip: the original configuration is one of the branches (mod 2π)
        np.testing.assert_allclose(nearest_solution(sols, q), q, atol=1e-9)
        np.testing.assert_allclose(arm.ik_nearest(T, q + 2 * math.pi), q + 2 * math.pi, atol=1e-9)


def test_branch_order_is_shoulder_wrist_elbow(arm: Arm) -> None:
    q = np.array([0.3, -1.2, 1.4, -1.0, 1.1, 0.5])
    sols = arm.ik(arm.fk(q))
    assert np.allclose(sols[0:4, 0], sols[0, 0]) and np.allclose(sols[4:8, 0], sols[4, 0])
    assert not np.isclose(sols[0, 0], sols[4, 0])
    np.testing.assert_allclose(sols[[0, 1, 4, 5], 4], -sols[[2, 3, 6, 7], 4])          # wrist sign
    np.testing.assert_allclose(sols[0::2, 2], -sols[1::2, 2])                          # elbow sign
    assert np.all(sols[0::2, 2] >= 0)


def test_unreachable_pose(arm: Arm) -> None:
    T = np.eye(4)
    T[:3, 3] = arm.base[:3, 3] + [3.0, 0.0, 0.5]
    assert np.isnan(arm.ik(T)).all()
    with pytest.raises(ReachabilityError, match="out of reach"):
        arm.ik_nearest(T, np.zeros(6), s=0.25)


def test_many_poses_at_once_equal_one_at_a_time(arm: Arm) -> None:
    """``ik`` of (n, 4, 4) poses, reachable and not, gives each pose's (8, 6) branches as for that pose alone."""
    qs = np.random.default_rng(7).uniform(-math.pi, math.pi, (40, 6))  # own draws: RNG's sequence stays the others'
    T = np.stack([arm.fk(q) for q in qs])
    T[::7, :3, 3] += [3.0, 0.0, 0.5]  # out of reach: all NaN
    many = arm.ik(T)
    assert many.shape == (40, 8, 6)
    for Ti, sols in zip(T, many, strict=True):
        one = arm.ik(Ti)
        np.testing.assert_array_equal(np.isnan(sols), np.isnan(one))
        np.testing.assert_allclose(sols, one, atol=1e-12)
    assert np.isnan(many[::7]).all() and not np.isnan(many[1]).all()


def test_nearest_of_many_poses_equals_one_at_a_time(arm: Arm) -> None:
    """``nearest_solutions`` picks, for each pose, the 2π-shifted branch ``nearest_solution`` picks for it
    alone, and a NaN row where the pose has none."""
    rng = np.random.default_rng(11)
    qs = rng.uniform(-math.pi, math.pi, (30, 6))
    T = np.stack([arm.fk(q) for q in qs])
    T[::5, :3, 3] += [3.0, 0.0, 0.5]  # out of reach
    ref = qs + rng.normal(0.0, 0.3, qs.shape) + 2 * math.pi * rng.integers(-1, 2, qs.shape)
    sols = arm.ik(T)
    many = nearest_solutions(sols, ref)
    for i in range(len(qs)):
        one = nearest_solution(sols[i], ref[i])
        if one is None:
            assert np.isnan(many[i]).any()
        else:
            np.testing.assert_array_equal(many[i], one)
    assert np.isnan(many[::5]).any(axis=1).all() and not np.isnan(many[1]).any()


def test_against_ur_analytic_ik() -> None:
    """Independent closed-form UR IK (ur-analytic-ik): same DH base/flange convention (FK agrees)."""
    uik = pytest.importorskip("ur_analytic_ik")
    arm = Arm(np.eye(4), np.eye(4))
    for _ in range(30):
        q = RNG.uniform(-math.pi, math.pi, 6)
        T = arm.fk_flange(q)
        np.testing.assert_allclose(uik.ur10e.forward_kinematics(*q), T, atol=1e-12)
        theirs = np.array(uik.ur10e.inverse_kinematics(T))
        ours = arm.ik(T)
        ours = ours[~np.isnan(ours).any(axis=1)]
        assert len(theirs) == len(ours) >= 4   # some poses have only one shoulder's elbows
        for s in theirs:   # same set of solutions, compared modulo 2π
            d = np.angle(np.exp(1j * (ours - s)))
            assert np.min(np.abs(d).max(axis=1)) < 1e-8


def test_palm_motion_derivatives(scene: Scene) -> None:
    doc = {"name": "t", "degree": 4,
           "position_control_points": [[0.6, 0, 0.4], [0.65, 0.1, 0.5], [0.5, 0.05, 0.55], [0.55, -0.1, 0.45],
                                       [0.6, 0, 0.4]],
           "angle_control_points": [[0, 0, 0], [0.3, 0.2, -0.1], [-0.2, 0.4, 0.2], [0.1, -0.3, 0.1], [0, 0, 0]]}
    path = Path.from_dict(doc)
    t = np.linspace(0.1, 0.9, 9)
    h = 1e-5

    def law(tt: np.ndarray):
        return path.motion(0.5 * tt + 0.2 * tt ** 2, 0.5 + 0.4 * tt, 0.4)

    for side in ("left", "right"):
        pm, pp, pmm = (palm_motion(scene, side, law(tt)) for tt in (t, t + h, t - h))
        np.testing.assert_allclose(pm.twist[:, :3], (pp.T[:, :3, 3] - pmm.T[:, :3, 3]) / (2 * h), atol=1e-7)
        for k in range(t.size):
            w = _axial((pp.T[k, :3, :3] - pmm.T[k, :3, :3]) / (2 * h) @ pm.T[k, :3, :3].T)
            np.testing.assert_allclose(pm.twist[k, 3:], w, atol=1e-7)
        np.testing.assert_allclose(pm.twist_dot, (pp.twist - pmm.twist) / (2 * h), atol=1e-6)
    m0 = law(np.zeros(1))
    n_l = m0.R[0] @ scene.R_bl[:, 2]
    np.testing.assert_allclose(palm_motion(scene, "left", m0).T[0, :3, 2], n_l, atol=1e-14)
    np.testing.assert_allclose(palm_motion(scene, "right", m0).T[0, :3, 2], -n_l, atol=1e-14)


def _straight(scene: Scene, side: str, start: list[float], end: list[float], theta_end: list[float], n: int):
    path = Path([start, end], [[0, 0, 0], theta_end], degree=1)
    s = np.linspace(0, 1, n)
    return s, palm_motion(scene, side, path.motion(s, 0, 0)).T


def test_track_ik_follows_one_branch_and_matches_jacobian(scene: Scene) -> None:
    arm = Arm.from_setup(scene.left)
    s, T = _straight(scene, "left", [0.6, 0, 0.4], [0.5, 0.1, 0.55], [0.3, 0.2, 0.1], 201)
    q = track_ik(arm, T, scene.left.home_q, s, "left")
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.05
    for k in (0, 100, 200):
        np.testing.assert_allclose(arm.fk(q[k]), T[k], atol=1e-9)
    # J·q' equals the palm twist per unit ṡ (eq 30b)
    path = Path([[0.6, 0, 0.4], [0.5, 0.1, 0.55]], [[0, 0, 0], [0.3, 0.2, 0.1]], degree=1)
    xi = palm_motion(scene, "left", path.motion(s[100:101], 1.0, 0.0)).twist[0]
    dq = (q[101] - q[99]) / (s[101] - s[99])
    np.testing.assert_allclose(arm.jacobian(q[100]) @ dq, xi, atol=2e-4)


def test_track_ik_errors(scene: Scene) -> None:
    arm = Arm.from_setup(scene.left)
    s, T = _straight(scene, "left", [0.6, 0, 0.4], [1.6, 0, 0.4], [0, 0, 0], 101)
    with pytest.raises(ReachabilityError, match="out of reach") as err:
        track_ik(arm, T, scene.left.home_q, s, "left")
    assert err.value.robot == "left" and 0.2 < err.value.s < 1.0
    s, T = _straight(scene, "left", [0.6, 0, 0.4], [0.5, 0.1, 0.5], [0.5, 0, 0.5], 3)
    with pytest.raises(ReachabilityError, match="branch jump"):
        track_ik(arm, T, scene.left.home_q, s, "left", max_step=0.05)
    # turning the palm normal onto the shoulder axis (q5 -> 0) is a wrist singularity
    with pytest.raises(ReachabilityError, match="near singularity"):
        s, T = _straight(scene, "left", [0.6, 0, 0.45], [0.6, 0, 0.45], [0, 0, 1.0], 241)
        track_ik(arm, T, scene.left.home_q, s, "left")


def test_home_postures_hold_the_box_elbow_up(scene: Scene) -> None:
    for side in ("left", "right"):
        arm = Arm.from_setup(scene.robot(side))
        q = scene.robot(side).home_q
        assert arm.manipulability(q) > 0.1
        assert abs(math.sin(q[4])) > 0.3                      # wrist away from singular
        pin.forwardKinematics(arm.model, arm.data, q)
        elbow_z = arm.data.oMi[3].translation[2]
        assert elbow_z > arm.data.oMi[4].translation[2] and elbow_z > 0.5
        palm = arm.fk(q)
        assert abs(palm[1, 3]) < 0.1                            # palm near the midplane, facing it
        np.testing.assert_allclose(palm[:3, 2], [0, 1 if side == "left" else -1, 0], atol=1e-2)
    np.testing.assert_allclose(rot_xyz(np.zeros(3)), np.eye(3))
