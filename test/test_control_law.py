"""Admittance law: eq 31 and the quaternion stiffness of eq 32 settle where the static balance says,
the commanded twist carries the offsets and the pose feedback, eq 34 keeps the joint-speed limits."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dual_grasp.control.gains import load_gains
from dual_grasp.control.law import AdmittanceLaw, joint_velocities, rotation_error
from dual_grasp.control.reference import PalmSample

DT = 0.002
Z3 = np.zeros(3)


@pytest.fixture(scope="module")
def fast():
    """Gains with a fast admittance (poles ≈ 5-10 s⁻¹) so a few seconds reach the steady state."""
    return dataclasses.replace(load_gains(), M_t=[1.0, 2.0, 1.0], D_t=[20.0, 30.0, 20.0], K_t=[100.0, 50.0, 200.0],
                               M_r=[0.1, 0.1, 0.1], D_r=[2.0, 2.0, 2.0], K_r=[10.0, 10.0, 10.0])


I3 = np.eye(3)


def _sample(p=Z3, R=I3, v=Z3, w=Z3) -> PalmSample:
    return PalmSample(s=0.0, f_p=0.0, n=np.array([0.0, 0.0, 1.0]), p=np.asarray(p, float), R=R,
                      v=np.asarray(v, float), w=np.asarray(w, float), a=Z3, wd=Z3, R_other=np.eye(3),
                      r_BEl=Z3, r_BEr=Z3, R_0l=np.eye(3))


def _pose(p, R) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def test_constant_force_error_settles_at_force_over_stiffness(fast):
    law = AdmittanceLaw(fast)
    df = np.array([5.0, -2.0, 10.0])
    for _ in range(int(6.0 / DT)):
        law.integrate(df, Z3, DT)
    np.testing.assert_allclose(law.offsets.dr, df / fast.K_t, rtol=1e-4)
    np.testing.assert_allclose(law.offsets.dr_dot, 0.0, atol=1e-5)
    np.testing.assert_array_equal(law.offsets.Q_cd, [1.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("torque", [0.5, 3.0, 8.0])
def test_constant_torque_error_settles_where_the_quaternion_stiffness_balances_it(fast, torque):
    """K_r' ε = 2(ηI − ε̃)ᵀK_r ε with K_r = k·I is 2kη·ε = k·sin θ along the axis: θ = asin(t/k)."""
    law = AdmittanceLaw(fast)
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for _ in range(int(8.0 / DT)):
        law.integrate(Z3, torque * axis, DT)
    Q = law.offsets.Q_cd
    assert Q @ Q == pytest.approx(1.0, abs=1e-12)
    theta = 2.0 * math.atan2(np.linalg.norm(Q[1:]), Q[0])
    assert theta == pytest.approx(math.asin(torque / 10.0), rel=1e-4)
    np.testing.assert_allclose(Q[1:] / np.linalg.norm(Q[1:]), axis, atol=1e-9)
    np.testing.assert_allclose(law.offsets.dw, 0.0, atol=1e-6)


def test_offsets_decay_back_to_zero_without_input(fast):
    law = AdmittanceLaw(fast)
    for _ in range(500):
        law.integrate(np.array([10.0, 0, 0]), np.array([0, 1.0, 0]), DT)
    assert np.linalg.norm(law.offsets.dr) > 1e-3
    for _ in range(int(10.0 / DT)):
        law.integrate(Z3, Z3, DT)
    np.testing.assert_allclose(law.offsets.dr, 0.0, atol=1e-6)
    np.testing.assert_allclose(law.offsets.Q_cd, [1, 0, 0, 0], atol=1e-6)
    law.integrate(np.ones(3), np.ones(3), DT)
    law.reset()
    np.testing.assert_array_equal(law.offsets.dr, Z3)


def test_commanded_twist_is_the_desired_one_plus_offsets_plus_pose_feedback(fast):
    law = AdmittanceLaw(fast)
    R_d = Rotation.from_euler("xyz", [0.3, -0.2, 0.5]).as_matrix()
    ref = _sample(p=[0.5, 0.1, 0.4], R=R_d, v=[0.1, 0.0, -0.05], w=[0.0, 0.2, 0.0])
    offset, xi = law.commanded_twist(ref, _pose(ref.p, R_d))  # measured = desired, no offsets
    np.testing.assert_allclose(offset, 0.0)
    np.testing.assert_allclose(xi, np.r_[ref.v, ref.w], atol=1e-15)
    # palm measured 2 mm behind along F_0 x and 0.01 rad about F_0 z: feedback k_pose brings it back
    R_m = Rotation.from_euler("z", -0.01).as_matrix() @ R_d
    _, xi = law.commanded_twist(ref, _pose(ref.p - [0.002, 0, 0], R_m))
    np.testing.assert_allclose(xi[:3], ref.v + fast.k_pose * np.array([0.002, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(xi[3:], ref.w + fast.k_pose * np.array([0, 0, 0.01]), atol=1e-5)  # sin θ ≈ θ
    # an admittance offset in the palm frame shows up rotated into F_0
    law.offsets.dr = np.array([0.0, 0.0, 0.001])
    law.offsets.dr_dot = np.array([0.0, 0.0, 0.01])
    offset, xi = law.commanded_twist(ref, _pose(ref.p + R_d @ law.offsets.dr, R_d))
    np.testing.assert_allclose(offset, R_d[:, 2] * 0.001, atol=1e-15)
    np.testing.assert_allclose(xi[:3], ref.v + 0.01 * R_d[:, 2] + np.cross(ref.w, offset), atol=1e-12)


def test_rotation_error_is_the_small_rotation_vector():
    R_m = Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix()
    rv = np.array([0.001, -0.002, 0.0015])
    R_c = Rotation.from_rotvec(rv).as_matrix() @ R_m
    np.testing.assert_allclose(rotation_error(R_c, R_m), rv, rtol=1e-5)


def test_joint_velocities_solve_eq34_and_scale_uniformly_to_the_limits():
    J = np.diag([1.0, 2.0, 1.0, 1.0, 0.5, 1.0])
    qd_max = np.full(6, 2.0)
    xi = np.array([0.1, 0.2, 0.0, 0.0, 0.3, -0.4])
    np.testing.assert_allclose(joint_velocities(J, xi, qd_max), [0.1, 0.1, 0.0, 0.0, 0.6, -0.4])
    qd = joint_velocities(J, 10 * xi, qd_max)  # joint 5 wants 6 rad/s: everything scaled by 1/3
    np.testing.assert_allclose(qd, np.array([1.0, 1.0, 0.0, 0.0, 6.0, -4.0]) / 3.0)
    assert not np.all(np.isfinite(joint_velocities(J, np.full(6, np.nan), qd_max)))
