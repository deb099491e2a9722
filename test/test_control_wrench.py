"""Wrench estimate of the controller: F/T readings of both palms to h_p = V†·h_{l,r} (eq 9)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dual_grasp.control.wrench import estimate_wrench, palm_wrench
from dual_grasp.model.grasp import V, W_pinv

RNG = np.random.default_rng(7)


def _reading(h: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The F/T reading (environment on tool, tool frame) of a palm exerting h (F_0) on the object."""
    return np.concatenate([-(R.T @ h[:3]), -(R.T @ h[3:])])


def test_reading_becomes_the_palm_wrench_on_the_object():
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()  # tool x = world y
    h = palm_wrench(np.array([1.0, 0.0, -30.0, 0.5, 0.0, 0.0]), R)
    np.testing.assert_allclose(h, [0.0, -1.0, 30.0, 0.0, -0.5, 0.0], atol=1e-12)


def test_pure_squeeze_is_all_internal_force():
    a = 0.1
    n = np.array([0.0, 0.0, 1.0])
    R_l, R_r = np.eye(3), Rotation.from_euler("x", 180, degrees=True).as_matrix()  # palms face each other
    f = 30.0
    est = estimate_wrench(_reading(np.r_[f * n, 0, 0, 0], R_l), _reading(np.r_[-f * n, 0, 0, 0], R_r),
                          R_l, R_r, -a * n, a * n)
    np.testing.assert_allclose(est.h_p, [0, 0, f, 0, 0, 0], atol=1e-12)
    x, f_n = est.contact_loads(np.eye(3))
    np.testing.assert_allclose(f_n, [f, f])
    np.testing.assert_allclose(x, 0.0, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_estimate_recovers_the_internal_part_of_any_distribution(seed):
    """h_{l,r} = W†·h_b + V·h_p (eqs 7-8) for any net wrench h_b: the estimate returns h_p."""
    rng = np.random.default_rng(seed)
    r_l, r_r = rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1
    h_b, h_p = rng.normal(size=6) * 20, rng.normal(size=6) * 10
    h = W_pinv(r_l, r_r) @ h_b + V(r_l, r_r) @ h_p
    R_l, R_r = Rotation.random(2, random_state=seed).as_matrix()
    est = estimate_wrench(_reading(h[:6], R_l), _reading(h[6:], R_r), R_l, R_r, r_l, r_r)
    np.testing.assert_allclose(est.h_p, h_p, atol=1e-9)
    np.testing.assert_allclose(np.r_[est.h_l, est.h_r], h, atol=1e-9)


def test_contact_loads_split_tangential_torsion_and_pushing_normal():
    R_0l = Rotation.from_euler("y", 30, degrees=True).as_matrix()
    n = R_0l[:, 2]
    t_x = R_0l[:, 0]
    h_l = np.r_[25.0 * n + 3.0 * t_x, 0.2 * n]   # left palm pushes along +n_l
    h_r = np.r_[-20.0 * n + 4.0 * t_x, -0.1 * n]  # right palm pushes along −n_l
    est = estimate_wrench(_reading(h_l, np.eye(3)), _reading(h_r, np.eye(3)), np.eye(3), np.eye(3),
                          np.zeros(3), np.zeros(3))
    x, f_n = est.contact_loads(R_0l)
    np.testing.assert_allclose(f_n, [25.0, 20.0])
    np.testing.assert_allclose(np.abs(x), [[3.0, 0.0, 0.2], [4.0, 0.0, 0.1]], atol=1e-12)
    np.testing.assert_allclose(est.h_p[:3], 22.5 * n - 0.5 * t_x, atol=1e-12)
