"""B-spline path and XYZ Euler kinematics (eqs 17-22): derivatives, ω, chain rule, loader errors."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from dual_grasp.errors import ConfigError
from dual_grasp.model.path import A_dot, A_matrix, ObjectMotion, Path, load_path, motion_path, rot_xyz

RNG = np.random.default_rng(3)

DOC = {
    "name": "wiggle",
    "degree": 4,
    "position_control_points": [[0.6, 0.0, 0.4], [0.65, 0.1, 0.45], [0.55, 0.2, 0.5], [0.6, 0.1, 0.6],
                                [0.7, -0.1, 0.5], [0.6, 0.0, 0.45], [0.6, 0.05, 0.4]],
    "angle_control_points": [[0, 0, 0], [0.2, -0.1, 0.3], [0.5, 0.3, -0.2], [-0.3, 0.6, 0.4],
                             [0.1, -0.4, 0.7], [0.2, 0.1, 0.1], [0, 0, 0]],
}


@pytest.fixture(scope="module")
def path() -> Path:
    return Path.from_dict(DOC)


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_rot_xyz_is_rx_ry_rz() -> None:
    th = RNG.uniform(-3, 3, (10, 3))
    for t, R in zip(th, rot_xyz(th), strict=True):
        np.testing.assert_allclose(R, _rx(t[0]) @ _ry(t[1]) @ _rz(t[2]), atol=1e-14)
    assert rot_xyz(np.zeros(3)).shape == (3, 3)


def test_path_ends_and_clamping(path: Path) -> None:
    np.testing.assert_allclose(path.r([0.0, 1.0]), [DOC["position_control_points"][0],
                                                     DOC["position_control_points"][-1]], atol=1e-14)
    np.testing.assert_allclose(path.r([-0.5]), path.r([0.0]))   # s outside [0, 1] is clipped
    np.testing.assert_allclose(path.theta([1.7], 2), path.theta([1.0], 2))
    assert path.r(np.linspace(0, 1, 9), 3).shape == (9, 3)
    with pytest.raises(ValueError):
        path.r([0.5], 4)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_s_derivatives_match_finite_differences(path: Path, order: int) -> None:
    s = np.linspace(0.05, 0.95, 37)
    h = 1e-6
    for f in (path.r, path.theta):
        fd = (f(s + h, order - 1) - f(s - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(f(s, order), fd, atol=2e-5 * max(1.0, np.abs(fd).max()))


def _law(t: np.ndarray) -> tuple[np.ndarray, ...]:
    """A smooth motion law s(t) on t ∈ [0, 1] and its derivatives."""
    s = 0.2 + 0.5 * t + 0.1 * np.sin(3 * t)
    return s, 0.5 + 0.3 * np.cos(3 * t), -0.9 * np.sin(3 * t), -2.7 * np.cos(3 * t)


def test_motion_chain_rule_matches_time_differences(path: Path) -> None:
    t = np.linspace(0.05, 0.95, 25)
    h = 1e-5
    m, mp, mm = (path.motion(*_law(tt)) for tt in (t, t + h, t - h))

    def d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a - b) / (2 * h)

    np.testing.assert_allclose(m.rd, d(mp.r, mm.r), atol=1e-7)
    np.testing.assert_allclose(m.rdd, d(mp.rd, mm.rd), atol=1e-6)
    np.testing.assert_allclose(m.rddd, d(mp.rdd, mm.rdd), atol=1e-5)
    # ω from A(θ)θ̇ (eq 21a) equals the axial vector of Ṙ·Rᵀ
    rdot = d(mp.R, mm.R)
    w = np.einsum("nij,nkj->nik", rdot, m.R)
    np.testing.assert_allclose(m.omega, np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], axis=1), atol=1e-7)
    np.testing.assert_allclose(m.omegad, d(mp.omega, mm.omega), atol=1e-6)     # eq 21b
    np.testing.assert_allclose(m.omegadd, d(mp.omegad, mm.omegad), atol=1e-5)


def test_A_dot_is_derivative_of_A() -> None:
    th, thd = RNG.normal(size=(2, 6, 3))
    h = 1e-6
    np.testing.assert_allclose(A_dot(th, thd), (A_matrix(th + h * thd) - A_matrix(th - h * thd)) / (2 * h),
                               atol=1e-8)


def test_motion_is_affine_in_sd2_and_sdd(path: Path) -> None:
    """The planner reads coefficients by calling motion() with unit inputs: check exactness."""
    s = np.linspace(0, 1, 11)
    base, a, b = path.motion(s, 0, 0), path.motion(s, 1, 0), path.motion(s, 0, 1)
    m = path.motion(s, 1.7, -0.4)
    np.testing.assert_allclose(m.rdd, 1.7 ** 2 * a.rdd + -0.4 * b.rdd, atol=1e-12)
    np.testing.assert_allclose(m.omegad, 1.7 ** 2 * a.omegad + -0.4 * b.omegad, atol=1e-12)
    np.testing.assert_allclose(base.omegad, 0)
    assert np.all(path.motion(s, 1, 1).rddd == path.motion(s, 1, 1, 0.0).rddd)   # sddd=None means 0


def test_at_rest() -> None:
    m = ObjectMotion.at_rest([0.6, 0, 0.4], [0.1, 0.2, 0.3])
    assert m.n == 1 and np.all(m.rdd == 0) and m.R.shape == (1, 3, 3)


def test_round_trip(path: Path, tmp_path) -> None:
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump(path.to_dict()))
    back = load_path(f)
    s = np.linspace(0, 1, 13)
    np.testing.assert_allclose(back.r(s, 2), path.r(s, 2))
    assert back.name == "wiggle" and back.degree == 4


def _bad(**kw: object) -> dict:
    d = copy.deepcopy(DOC)
    for k, v in kw.items():
        if v is None:
            d.pop(k)
        else:
            d[k] = v
    return d


@pytest.mark.parametrize(("doc", "field"), [
    (_bad(degree=None), "degree"),                                                          # missing key
    (_bad(degree="four"), "degree"),                                                        # wrong type
    (_bad(degree=7), "degree"),                                                             # too high
    (_bad(degree=0), "degree"),
    (_bad(colour="red"), "colour"),                                                         # unknown key
    (_bad(angle_control_points=DOC["angle_control_points"][:-1]), "angle_control_points"),  # unequal counts
    (_bad(position_control_points=[[0, 0, float("nan")]] * 7), "position_control_points[0]"),  # NaN
    (_bad(position_control_points=[[0, 0]] * 7), "position_control_points[0]"),
    (_bad(knots=[0] * 5 + [0.6, 0.3] + [1] * 5), "knots"),                                  # non-monotone
    (_bad(knots=[0] * 5 + [0.5] + [1] * 5), "knots"),                                       # wrong length
    (_bad(knots=[0] * 4 + [0.2, 0.4, 0.6] + [1] * 5), "knots"),                             # not clamped
    (_bad(name=3), "name"),
])
def test_loader_errors_name_the_key(doc: dict, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        Path.from_dict(doc)
    assert err.value.field == field


def test_explicit_knots_accepted() -> None:
    p = Path.from_dict(_bad(knots=[0] * 5 + [0.2, 0.7] + [1] * 5))
    assert p.knots[5] == 0.2


def test_unknown_motion_lists_available() -> None:
    with pytest.raises(ConfigError, match="available"):
        motion_path("9d9")
