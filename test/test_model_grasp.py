"""Grasp model (eqs 1-16): matrix identities, equilibrium, Newton-Euler, friction, static minima."""

from __future__ import annotations

import numpy as np
import pytest

from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import FRICTION_MODELS
from dual_grasp.model.grasp import (
    G_weight,
    V,
    V_pinv,
    W_pinv,
    contact_forces,
    contact_wrenches,
    friction_ratio,
    grasp_matrix,
    internal_wrench,
    net_wrench,
    skew,
    sliding_ratio,
    static_fp_min,
    torsion_ratio,
)
from dual_grasp.model.path import ObjectMotion, rot_xyz
from dual_grasp.model.scene import Scene

RNG = np.random.default_rng(7)



def random_motion(n: int) -> ObjectMotion:
    theta = RNG.uniform(-0.8, 0.8, (n, 3))
    v = RNG.normal(0, 2, (7, n, 3))
    return ObjectMotion(s=np.linspace(0, 1, n), r=v[0], rd=v[1], rdd=v[2], rddd=v[3], theta=theta,
                        R=rot_xyz(theta), omega=v[4], omegad=v[5], omegadd=v[6])


def test_matrix_identities() -> None:
    rl, rr = RNG.normal(size=3), RNG.normal(size=3)
    W, Wp, Vm, Vp = grasp_matrix(rl, rr), W_pinv(rl, rr), V(rl, rr), V_pinv(rl, rr)
    assert W.shape == (6, 12) and Wp.shape == (12, 6) and Vm.shape == (12, 6) and Vp.shape == (6, 12)
    np.testing.assert_allclose(W @ Wp, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(W @ Vm, 0, atol=1e-12)
    np.testing.assert_allclose(Vp @ Vm, np.eye(6), atol=1e-12)
    G = G_weight()
    np.testing.assert_allclose(Wp, G @ W.T @ np.linalg.inv(W @ G @ W.T), atol=1e-12)
    # batched form agrees with the single one
    Wb = grasp_matrix(np.stack([rl, rr]), np.stack([rr, rl]))
    np.testing.assert_allclose(Wb[0], W)


def test_skew_is_cross() -> None:
    a, b = RNG.normal(size=(2, 5, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", skew(a), b), np.cross(a, b), atol=1e-12)


def test_eq10_reproduces_equilibrium_and_prestress(scene: Scene) -> None:
    m = random_motion(50)
    fp = RNG.uniform(5, 50, 50)
    h_l, h_r = contact_wrenches(scene, m, fp)
    rl, rr = m.R @ scene.r_BE("left"), m.R @ scene.r_BE("right")
    W = grasp_matrix(rl, rr)
    h = np.concatenate([h_l, h_r], axis=1)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", W, h), net_wrench(scene, m), atol=1e-10)   # eq 3
    h_p = internal_wrench(h_l, h_r, rl, rr)                                                        # eq 9
    np.testing.assert_allclose(h_p, np.einsum("nij,nj->ni", V_pinv(rl, rr), h), atol=1e-10)
    n_l = m.R @ scene.R_bl[:, 2]
    np.testing.assert_allclose(h_p[:, :3], fp[:, None] * n_l, atol=1e-10)
    np.testing.assert_allclose(h_p[:, 3:], 0, atol=1e-10)


def test_forces_match_direct_newton_euler(scene: Scene) -> None:
    """Each contact force is half the inertial/gravity load plus ±f_p n_l; torsion about z_l from moments."""
    m = random_motion(20)
    fp = 17.0
    cf = contact_forces(scene, m, fp)
    for k in range(m.n):
        R = m.R[k]
        f_total = scene.mass * (m.rdd[k] - np.array([0, 0, -scene.g]))   # Newton
        inertia = R @ scene.inertia @ R.T
        t_total = inertia @ m.omegad[k] + np.cross(m.omega[k], inertia @ m.omega[k])   # Euler about B
        R_0l = R @ scene.R_bl
        f_l = 0.5 * f_total + fp * R_0l[:, 2]
        f_r = 0.5 * f_total - fp * R_0l[:, 2]
        np.testing.assert_allclose(cf.f_left[k], R_0l.T @ f_l, atol=1e-10)
        np.testing.assert_allclose(cf.f_right[k], R_0l.T @ f_r, atol=1e-10)
        # moment balance about B: Σ (t_j + r_j × f_j) = t_total, each palm carries half of t_total
        r_l, r_r = R @ scene.r_BE("left"), R @ scene.r_BE("right")
        t_l = 0.5 * t_total - np.cross(r_l, f_l)
        t_r = 0.5 * t_total - np.cross(r_r, f_r)
        assert cf.t_left_N[k] == pytest.approx(R_0l[:, 2] @ t_l, abs=1e-10)
        assert cf.t_right_N[k] == pytest.approx(R_0l[:, 2] @ t_r, abs=1e-10)
    assert np.all(cf.normal[:, 0] == cf.f_left[:, 2]) and np.all(cf.normal[:, 1] == -cf.f_right[:, 2])


def test_friction_models(scene: Scene) -> None:
    m = random_motion(200)
    cf = contact_forces(scene, m, 30.0)
    paper = friction_ratio(cf, scene, "paper")
    ls = friction_ratio(cf, scene, "limit_surface")
    sl, tr = sliding_ratio(cf, scene), torsion_ratio(cf, scene)
    ok = np.isfinite(paper)
    np.testing.assert_allclose(paper[ok], np.maximum(sl, tr)[ok])
    np.testing.assert_allclose(ls[ok], np.hypot(sl, tr)[ok])
    np.testing.assert_allclose(sl[ok], (cf.tangential / (scene.mu_star * cf.normal))[ok])
    np.testing.assert_allclose(tr[ok], (np.abs(cf.torsion) / (scene.mu_t_star * cf.normal))[ok])
    assert np.all(ls[ok] >= paper[ok] - 1e-12)           # the coupled model is never looser
    assert np.all(np.isinf(paper[~ok]))                   # pulling palm (eq 12a-b) -> +inf
    assert np.all((cf.normal <= 0) == ~ok)
    assert friction_ratio(cf, scene).shape == (200, 2)    # default = scene.friction_model
    with pytest.raises(ConfigError, match="friction_model: unknown model .*limit_surface"):
        friction_ratio(cf, scene, "coulomb")
    assert set(FRICTION_MODELS) == {"paper", "limit_surface"}


def test_static_minima(scene: Scene) -> None:
    """DESIGN.md: 20.7 N with the paper's conditions, 27.9 N on the limit surface (θ = 0)."""
    fp_paper = static_fp_min(scene, "paper")
    fp_ls = static_fp_min(scene, "limit_surface")
    assert fp_paper == pytest.approx(20.7, abs=0.1)
    assert fp_ls == pytest.approx(27.9, abs=0.1)
    m_g = scene.mass * scene.g
    assert fp_paper == pytest.approx(m_g / (2 * scene.mu_star), rel=1e-9)
    assert fp_ls == pytest.approx(np.hypot(m_g / (2 * scene.mu_star), 0.5 * scene.e_x * m_g / scene.mu_t_star),
                                  rel=1e-9)
    rest = ObjectMotion.at_rest(np.zeros(3), np.zeros(3))
    assert friction_ratio(contact_forces(scene, rest, fp_ls), scene, "limit_surface").max() == pytest.approx(1.0)
    assert static_fp_min(scene) == pytest.approx(fp_ls)


def test_static_minimum_other_orientation(scene: Scene) -> None:
    """Tilted so gravity has a normal part: the minimum comes from the closed form per side."""
    theta = np.array([0.3, -0.2, 0.4])
    got = static_fp_min(scene, "paper", theta)
    rest = ObjectMotion.at_rest(np.zeros(3), theta)
    cf0 = contact_forces(scene, rest, 0.0)
    a_z = cf0.f_left[0, 2]
    k = max(cf0.tangential[0, 0] / scene.mu_star, abs(cf0.t_left_N[0]) / scene.mu_t_star)
    assert got == pytest.approx(max(k - a_z, k + a_z), rel=1e-9)


@pytest.mark.parametrize("model", ["paper", "limit_surface"])
def test_heavier_box_needs_proportionally_more_squeeze(scene: Scene, model: str) -> None:
    base = static_fp_min(scene, model)
    for factor in (0.5, 2.0, 3.0):
        heavier = scene.with_overrides(mass=scene.mass * factor, inertia=scene.inertia * factor)
        assert static_fp_min(heavier, model) == pytest.approx(factor * base, rel=1e-9)
