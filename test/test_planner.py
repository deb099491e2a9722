"""Planner: real IPOPT solves on small problems, checked independently of the planner's own re-check.

The planner re-checks every plan with the math core and raises when a constraint is exceeded, so
asserting its re-check ratios here could not fail. Instead the plans are checked against an
independently written Newton-Euler model of the grasp (below), against closed-form answers of
straight-line paths, by finite differences of the sampled trajectory, and metamorphically.
"""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from dual_grasp.cli import main as cli_main
from dual_grasp.errors import PhysicsError
from dual_grasp.model import grasp
from dual_grasp.model.kinematics import Arm
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import Path, motion_path
from dual_grasp.planning import Plan, PlanOptions, plan_grasp
from dual_grasp.planning import bound as bound_module
from dual_grasp.planning.bound import convex_bound, warm_start
from dual_grasp.planning.ocp import ReducedOcp
from dual_grasp.planning.plain import dh_fk_casadi
from dual_grasp.planning.planner import WARM_SLOWDOWN, prepare, solve_ocp
from dual_grasp.planning.trajectory import JerkProfile, uniform_grid

N_SMALL = 24
MOTION = "6d1"
FAST = PlanOptions(intervals=N_SMALL, refine=False)  # uniform grid only: keeps the suite quick



@pytest.fixture(scope="module")
def plans(scene) -> dict[str, Plan]:
    path = motion_path(MOTION)
    return {mode: plan_grasp(scene, path, mode, FAST) for mode in ("constant", "variable")}


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_small_solve_converges_and_passes_recheck(plans, mode):
    plan = plans[mode]
    assert plan.solver.success and plan.solver.intervals == N_SMALL
    assert plan.dt <= 0.004 + 1e-12
    s = plan.samples
    assert s.s[0] == pytest.approx(0.0, abs=1e-9) and s.s[-1] == pytest.approx(1.0, abs=1e-6)
    assert abs(s.sd[0]) < 1e-9 and abs(s.sd[-1]) < 1e-6


def _rot_xyz(theta: np.ndarray) -> np.ndarray:
    """(n, 3, 3) R = Rx(θx)·Ry(θy)·Rz(θz), written out here rather than taken from the model."""
    cx, cy, cz = np.cos(theta).T
    sx, sy, sz = np.sin(theta).T
    return np.stack([
        np.stack([cy * cz, -cy * sz, sy], -1),
        np.stack([sx * sy * cz + cx * sz, -sx * sy * sz + cx * cz, -sx * cy], -1),
        np.stack([-cx * sy * cz + sx * sz, cx * sy * sz + sx * cz, cx * cy], -1),
    ], -2)  # fmt: skip


def independent_friction(plan: Plan, scene, model: str) -> np.ndarray:
    """(n, 2) friction utilisation of both palms from the plan's motion, by Newton-Euler written here.

    Uses only the sampled r, θ, f_p and the time grid: r̈ and ω, ω̇ come from central differences
    (ω from Ṙ·Rᵀ), the wrench is split as f_{l,r} = f_b/2 ± f_p·n_l with t_{l,r} = t_b/2 − r_{l,r} × f_{l,r}
    about each contact centre, and the friction conditions are the paper's (f_T ≤ μ*·f_N and
    |t_N| ≤ μ_t*·f_N) or the limit surface (f_T/μ*)² + (t_N/μ_t*)² ≤ f_N². Ends (2 samples) are skipped.
    """
    s, dt = plan.samples, plan.dt
    R = _rot_xyz(s.theta)
    rdd = (s.r[2:] - 2 * s.r[1:-1] + s.r[:-2]) / dt**2
    Rd = np.gradient(R, dt, axis=0)
    w_hat = Rd @ np.swapaxes(R, 1, 2)
    omega = np.stack([w_hat[:, 2, 1], w_hat[:, 0, 2], w_hat[:, 1, 0]], axis=1)
    omegad = np.gradient(omega, dt, axis=0)
    R, omega, omegad, f_p = R[1:-1], omega[1:-1], omegad[1:-1], s.f_p[1:-1]
    f_b = scene.mass * (rdd + np.array([0.0, 0.0, scene.g]))
    inertia = R @ scene.inertia @ np.swapaxes(R, 1, 2)  # about B, in F_0
    t_b = np.einsum("nij,nj->ni", inertia, omegad) + np.cross(omega, np.einsum("nij,nj->ni", inertia, omega))
    axes = R @ scene.R_bl  # F_l in F_0: x_l, y_l in the palm plane, z_l the left palm's normal
    n_l = axes[:, :, 2]
    out = []
    for sign, z in ((1.0, -0.5), (-1.0, 0.5)):  # left palm at z_l = −w/2, right at +w/2 in F_l
        f = f_b / 2 + sign * f_p[:, None] * n_l
        r_c = np.einsum("nij,j->ni", axes, [scene.e_x, scene.e_y, z * scene.width])  # contact centre − B
        t = t_b / 2 - np.cross(r_c, f)
        local = np.einsum("nji,nj->ni", axes, f)
        f_t, f_n, t_n = np.hypot(local[:, 0], local[:, 1]), sign * local[:, 2], np.einsum("ni,ni->n", n_l, t)
        mu, mu_t = scene.mu_star, 2 / 3 * scene.mu_star * scene.contact_radius
        if model == "paper":
            load = np.maximum(f_t / mu, np.abs(t_n) / mu_t)
        else:
            load = np.hypot(f_t / mu, t_n / mu_t)
        out.append(np.where(f_n > 0, load / f_n, np.inf))
    return np.stack(out, axis=1)


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_friction_holds_by_an_independent_newton_euler(plans, scene, mode):
    """The plan keeps both palms from slipping, and uses the cone, by a model not shared with the planner."""
    ratio = independent_friction(plans[mode], scene, "limit_surface")
    assert ratio.max() <= 1.012
    assert ratio.max() > 0.95, "a time-optimal plan should use the friction cone"


def test_stored_forces_match_the_independent_newton_euler(plans, scene):
    """The plan's contact forces are what Newton-Euler gives for its motion (so reports read true forces)."""
    plan = plans["variable"]
    s = plan.samples
    mu, mu_t = scene.mu_star, 2 / 3 * scene.mu_star * scene.contact_radius
    stored = np.hypot(np.hypot(s.f_left[:, 0], s.f_left[:, 1]) / mu, s.t_left_N / mu_t) / s.f_left[:, 2]
    np.testing.assert_allclose(independent_friction(plan, scene, "limit_surface")[:, 0], stored[1:-1], atol=5e-3)


@pytest.mark.parametrize("direction", [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)], ids=["vertical", "horizontal"])
def test_straight_translation_squeezes_with_the_closed_form_demand(scene, direction):
    """A straight translation in the palm plane at θ = 0 has a closed-form friction demand.

    Each palm carries f_b/2 = m(r̈ + g·ẑ)/2 in its plane, the torsion −z_l·(r_c × f_b/2) of the COM
    offset r_c, and f_N = f_p; the limit surface then needs f_p ≥ √((|f_b|/2μ*)² + (t_N/μ_t*)²). With
    k1 > 0 the optimal constant squeeze is the largest demand along the motion (to the 1 % between
    check points that the planner tolerates).
    """
    z_l = scene.R_bl[:, 2]  # the palm normal in F_0 at θ = 0
    assert abs(np.dot(z_l, direction)) < 1e-12, "the motion must lie in the palm plane"
    start = np.array([0.6, 0.0, 0.45])
    points = [start + 0.25 * k / 4 * np.array(direction) for k in range(5)]
    path = Path(points, np.zeros((5, 3)), degree=4, name="line")
    plan = plan_grasp(scene, path, "constant", FAST)
    s = plan.samples
    assert np.abs(s.theta).max() == 0.0
    rdd = (s.r[2:] - 2 * s.r[1:-1] + s.r[:-2]) / plan.dt**2
    half = scene.mass * (rdd + np.array([0.0, 0.0, scene.g])) / 2
    r_c = scene.R_bl @ np.array([scene.e_x, scene.e_y, -scene.width / 2])
    torsion = -np.cross(r_c, half) @ z_l
    mu_t = 2 / 3 * scene.mu_star * scene.contact_radius
    need = np.hypot(np.linalg.norm(half, axis=1) / scene.mu_star, torsion / mu_t)
    f_p = s.f_p[0]
    assert need[0] == pytest.approx(grasp.static_fp_min(scene), rel=1e-3), "at rest: the static minimum"
    assert np.linalg.norm(rdd, axis=1).max() > 0.3 and need.max() > need[0], "the acceleration adds to the demand"
    assert f_p <= need.max() * (1 + 1e-3)
    assert need.max() <= f_p * 1.012


def test_a_heavier_box_needs_a_higher_squeeze(scene, plans):
    """Metamorphic: 25 % more mass needs a higher squeeze, at least its own (25 % higher) static minimum."""
    heavy = scene.with_overrides(mass=1.25 * scene.mass)
    plan = plan_grasp(heavy, motion_path(MOTION), "constant", FAST)
    light = plans["constant"].samples.f_p[0]
    assert plan.samples.f_p[0] > 1.05 * light
    assert plan.samples.f_p[0] >= grasp.static_fp_min(heavy) > grasp.static_fp_min(scene)


def test_joint_trajectory_is_consistent_with_kinematics(plans, scene):
    """q(t) reproduces the palm pose, and q̇ integrates to q (eq 30b-c)."""
    plan = plans["variable"]
    s = plan.samples
    arm = Arm.from_setup(scene.robot("left"))
    path = motion_path(MOTION)
    palm = palm_motion(scene, "left", path.motion(s.s, s.sd, s.sdd))
    for i in range(0, len(s), 97):
        np.testing.assert_allclose(arm.fk(s.q_left[i]), palm.T[i], atol=1e-8)
    q_int = s.q_left[0] + np.cumsum((s.qd_left[1:] + s.qd_left[:-1]) / 2 * np.diff(s.t)[:, None], axis=0)
    np.testing.assert_allclose(q_int, s.q_left[1:], atol=2e-3)


def test_freeing_switching_times_lowers_the_objective_and_stays_verified(scene, plans):
    """The refinement contains the uniform grid, so it can only improve; it is re-checked too."""
    refined = plan_grasp(scene, motion_path(MOTION), "constant", PlanOptions(intervals=N_SMALL))
    assert refined.objective < plans["constant"].objective - 1e-6
    # stretched intervals are where violations between the check points would appear
    assert independent_friction(refined, scene, "limit_surface").max() <= 1.012


def test_constant_mode_keeps_f_p_constant(plans):
    f = plans["constant"].samples.f_p
    assert np.ptp(f) < 1e-9


def test_variable_mode_uses_its_freedom(plans):
    """Variable f_p costs no more than constant f_p (it contains it) and varies."""
    assert plans["variable"].objective <= plans["constant"].objective * (1 + 1e-3)
    assert np.ptp(plans["variable"].samples.f_p) > 0.5


def test_lower_bound_is_below_t_e(plans):
    for plan in plans.values():
        assert 0 < plan.solver.t_lb < plan.t_e


def test_f_p_starts_above_the_static_minimum(plans, scene):
    for plan in plans.values():
        assert plan.samples.f_p[0] >= grasp.static_fp_min(scene, "limit_surface") * 0.99


def test_fp_max_just_above_static_minimum_still_solves_and_uses_it(scene):
    fp_static = grasp.static_fp_min(scene, "limit_surface")
    tight = scene.with_overrides(fp_max=fp_static * 1.05)
    plan = plan_grasp(tight, motion_path("3d1"), "constant", FAST)
    assert plan.samples.f_p.max() == pytest.approx(tight.fp_max, rel=2e-3)
    assert independent_friction(plan, tight, "limit_surface").max() <= 1.012


def test_tighter_joint_limits_give_a_longer_motion(scene, plans):
    slow = scene.with_overrides(qd_max=scene.qd_max * 0.6)
    plan = plan_grasp(slow, motion_path(MOTION), "constant", FAST)
    assert plan.t_e > plans["constant"].t_e * 1.05
    # joint speeds by differences of the sampled q(t), not from the planner's q'(s)·ṡ
    s = plan.samples
    qd = np.abs(np.diff(np.hstack([s.q_left, s.q_right]), axis=0)) / np.diff(s.t)[:, None]
    use = qd / np.tile(slow.qd_max, 2)
    assert use.max() <= 1.012
    assert use.max() > 0.97, "with 60 % joint limits the fastest motion is joint-limited somewhere"


def test_fp_max_below_static_minimum_is_a_physics_error(scene):
    low = scene.with_overrides(fp_max=15.0)
    with pytest.raises(PhysicsError, match=r"needs f_p ≥ 27\.9 N .*20\.7 N.*fp_max = 15 N"):
        plan_grasp(low, motion_path(MOTION), "variable", FAST)


def test_cli_plan_writes_a_valid_plan(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert cli_main(["plan", "--motion", "3d1", "--fp-mode", "constant", "--intervals", "16",
                     "--out", str(out), "--plots", str(tmp_path)]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert "Tables 1 and 2" in text and "3d1" in text
    plan = Plan.read_json(out)
    assert json.loads(out.read_text())["schema"] == "dual_grasp.plan/1"
    assert plan.fp_mode == "constant" and len(list(tmp_path.glob("*.png"))) == 3


def test_cli_bad_input_exits_2_without_plan(tmp_path, capsys):
    scene_file = tmp_path / "scene.yaml"
    from dual_grasp.resources import config_path

    scene_file.write_text(config_path("scene.yaml").read_text().replace("fp_max: 50.0", "fp_max: 15.0"))
    out = tmp_path / "plan.json"
    code = cli_main(["plan", "--motion", MOTION, "--scene", str(scene_file), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and not out.exists()
    assert len(err) == 1 and "fp_max = 15 N" in err[0]


def test_jerk_profile_sampling_is_exact():
    rng = np.random.default_rng(0)
    x0 = np.array([[0.0, 20.0], [0.0, 0.0], [0.0, 0.0]])
    prof = JerkProfile(rng.uniform(0.1, 0.3, 10), x0, rng.uniform(-5, 5, (10, 2)))
    nodes = prof.nodes()
    x, _ = prof.sample(np.r_[prof.starts, prof.t_e])
    np.testing.assert_allclose(x, nodes, atol=1e-12)
    t = uniform_grid(prof.t_e, 0.004)
    assert np.diff(t).max() <= 0.004 + 1e-12 and t[-1] == prof.t_e
    xs, _ = prof.sample(t)
    # σ̇ is the derivative of σ: compare with central differences on the fine grid.
    np.testing.assert_allclose(np.gradient(xs[:, 0, :], t, axis=0)[5:-5], xs[5:-5, 1, :], atol=1e-3)


def test_symbolic_dh_kinematics_of_the_plain_formulation_matches_pinocchio(scene):
    rng = np.random.default_rng(1)
    for side in ("left", "right"):
        arm = Arm.from_setup(scene.robot(side))
        q = ca.SX.sym("q", 6)
        T, J = dh_fk_casadi(q, scene.robot(side).base, scene.robot(side).tool)
        f = ca.Function("fk", [q], [T, J])
        for _ in range(3):
            qi = rng.uniform(-np.pi, np.pi, 6)
            Ts, Js = (np.asarray(v) for v in f(qi))
            np.testing.assert_allclose(Ts, arm.fk(qi), atol=1e-10)
            np.testing.assert_allclose(Js, arm.jacobian(qi), atol=1e-10)


def _small_ocp(scene, mode: str):
    """A small problem of MOTION and its warm start (the planner's own pipeline)."""
    prob = prepare(scene, motion_path(MOTION), mode, PlanOptions(intervals=8))
    bound = convex_bound(prob.coeffs, prob.constraints)
    guess = warm_start(bound, prob.coeffs, prob.constraints, prob.setup, WARM_SLOWDOWN)
    return prob, guess


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_block_hessian_is_the_hessian_of_the_lagrangian(scene, mode):
    """The assembled per-interval Hessian equals central differences of CasADi's own ∇L."""
    prob, guess = _small_ocp(scene, mode)
    ocp = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=guess.x[:, 0])
    rng = np.random.default_rng(1)
    w0 = ocp.pack(guess) + 1e-3 * rng.standard_normal(ocp.pack(guess).size)
    lam = rng.standard_normal(ocp._lbg.size)
    grad_f, jac_g = ocp._solver.get_function("nlp_grad_f"), ocp._solver.get_function("nlp_jac_g")

    def grad_lag(w: np.ndarray) -> np.ndarray:
        return 0.7 * grad_f(w, [])[1].full().ravel() + jac_g(w, [])[1].full().T @ lam

    eps = 1e-6
    fd = np.column_stack([(grad_lag(w0 + eps * e) - grad_lag(w0 - eps * e)) / (2 * eps) for e in np.eye(w0.size)])
    hess = ocp._solver.get_function("nlp_hess_l")(w0, [], 0.7, lam).full()
    np.testing.assert_allclose(hess, np.triu(fd), atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("shaped", [False, True])
@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_block_jacobian_is_casadis_jacobian_of_the_constraints(scene, mode, shaped, monkeypatch):
    """The assembled (g, ∂g/∂w) equals CasADi's automatic Jacobian of the same constraint function,
    also with duration ties of a non-uniform grid shape (a re-plan's). Compiled kernels have no derivatives,
    so the reference differentiates the same problem built on the virtual machine's (equal to the bit)."""
    prob, guess = _small_ocp(scene, mode)
    setup = dataclasses.replace(prob.setup, grid=np.linspace(1.0, 2.0, prob.setup.intervals) if shaped else None)
    ocp = ReducedOcp(prob.coeffs, prob.constraints, setup, s_nodes=guess.x[:, 0])
    monkeypatch.setenv("DUAL_GRASP_COMPILE", "0")
    vm = ReducedOcp(prob.coeffs, prob.constraints, setup, s_nodes=guess.x[:, 0])
    w0 = ocp.pack(guess) + 1e-3 * np.random.default_rng(2).standard_normal(ocp.pack(guess).size)
    g_fun = vm._solver.get_function("nlp_g")
    w = ca.MX.sym("w", w0.size)
    reference = ca.Function("ref", [w], [ca.jacobian(g_fun(w, []), w)])(w0).full()
    g, jac = ocp._solver.get_function("nlp_jac_g")(w0, [])
    np.testing.assert_array_equal(g.full(), g_fun(w0, []).full())
    np.testing.assert_array_equal(g.full(), ocp._solver.get_function("nlp_g")(w0, []).full())
    np.testing.assert_allclose(jac.full(), reference, atol=1e-12 * np.abs(reference).max())


def test_compiled_point_kernels_equal_the_virtual_machines_to_the_bit(scene, monkeypatch, tmp_path):
    """The check-point kernels compiled to machine code give the SX virtual machine's numbers exactly, they
    are cached on disk by their code and loaded from there by the next build, and the spline they evaluate is
    CasADi's bspline interpolant of the table (same knots, coefficients fitted to ~1e-14)."""
    import casadi as ca

    from dual_grasp.planning import compiled, points

    monkeypatch.setenv("DUAL_GRASP_KERNEL_CACHE", str(tmp_path))
    prob, guess = _small_ocp(scene, "variable")
    args = (prob.coeffs, prob.constraints, prob.setup.intervals, 2, np.ones((3 * prob.setup.intervals + 1, 12), bool))
    points._KERNELS.clear()
    fast = points.CheckPoints(*args)
    libs = sorted(p.name for p in tmp_path.iterdir())
    assert compiled.enabled() and len(libs) == 3 and all(p.endswith(".so") for p in libs)
    assert all(k.class_name() == "External" for k in (fast.kernels.rows, fast.kernels.jac, fast.kernels.hess))
    monkeypatch.setenv("DUAL_GRASP_COMPILE", "0")
    vm = points.CheckPoints(*args)
    assert vm.kernels.hess.class_name() == "MXFunction"
    rng = np.random.default_rng(4)
    coefs = [ca.DM(v) for v in fast.spline.coefs]
    for s in [0.0, 1e-3, 0.37, 0.999, 1.0, -0.01, 1.02]:  # also just outside the table, where the clamp acts
        p = np.array([s, rng.uniform(0.1, 0.5), rng.uniform(-1, 1), rng.uniform(10, 40)])
        lam = rng.standard_normal(fast.per_point)
        for name, inputs in (("rows", [p, coefs[0]]), ("jac", [p, *coefs[:2]]), ("hess", [p, lam, *coefs])):
            a, b = getattr(fast.kernels, name)(*inputs), getattr(vm.kernels, name)(*inputs)
            for x, y in zip(a if isinstance(a, tuple) else [a], b if isinstance(b, tuple) else [b], strict=True):
                np.testing.assert_array_equal(x.full(), y.full(), err_msg=f"{name} at s = {s}")
    monkeypatch.delenv("DUAL_GRASP_COMPILE")
    points._KERNELS.clear()
    again = points.CheckPoints(*args)
    assert sorted(p.name for p in tmp_path.iterdir()) == libs, "the second build loads the cached libraries"
    assert again.kernels.hess.class_name() == "External"
    table = prob.coeffs.table()
    interp = ca.interpolant("coef", "bspline", [prob.coeffs.s], table.ravel(order="C"))
    x = ca.MX.sym("x")
    ours = ca.Function("ours", [x], [fast.spline.taylor(x, [ca.MX(ca.DM(v)) for v in fast.spline.coefs], 0)])
    for s in rng.uniform(0, 1, 20):
        np.testing.assert_allclose(ours(s).full().ravel(), interp(s).full().ravel(), rtol=0,
                                   atol=1e-12 * np.abs(table).max())


def test_joint_screening_keeps_the_binding_joints_and_the_optimum(scene):
    """Screened rows change nothing at the optimum; rows the optimum needs are found and added."""
    prob, guess = _small_ocp(scene.with_overrides(qd_max=0.5 * scene.qd_max), "constant")  # joint-limited
    full = ReducedOcp(prob.coeffs, prob.constraints, prob.setup)
    screened = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=guess.x[:, 0])
    assert screened.joints.sum() < 0.6 * full.joints.sum()
    a, b = full.solve(guess), screened.solve(guess)
    assert a.success and b.success
    # two IPOPT runs of this nonconvex problem with different row sets may stop at neighbouring KKT points: their
    # objectives were 7.5e-6 apart on an AMD EPYC VM and < 1e-6 elsewhere with CasADi's interpolant of the table,
    # 3.0e-5 with the same spline refitted (its coefficients differ by ~1e-14: 80 → 89 iterations); a binding
    # row left out would lower the objective by far more (all of them: −71 %), and missing_joints would name it
    assert b.objective == pytest.approx(a.objective, rel=1e-4)
    assert screened.missing_joints(b) is None
    # with no joint rows at all the optimum runs over the limits, and the check says where
    bare = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, joints=np.zeros_like(full.joints))
    grown = bare.missing_joints(bare.solve(guess))
    assert grown is not None and grown.any()
    fixed = solve_ocp(bare, guess, 0, lambda _msg: None)[-1]
    assert bare.missing_joints(fixed) is None, "after re-solving no joint row of any point is violated"
    assert fixed.objective == pytest.approx(a.objective, rel=1e-4)


def _negated_squeeze(ocp: ReducedOcp, w: np.ndarray) -> np.ndarray:
    """The decision vector ``w`` with f_p, its derivatives and its jerk negated."""
    dv, out = ocp.dv, w.copy()
    if not dv.mode.fp_is_state:
        out[-1] = -out[-1]
        return out
    x = out[dv.ix : dv.iu].reshape((dv.mode.nx, dv.n + 1), order="F")
    x[[1, 3, 5]] *= -1
    u = out[dv.iu : dv.iu + 2 * dv.n].reshape((2, dv.n), order="F")
    u[1] *= -1
    out[dv.ix : dv.iu], out[dv.iu : dv.iu + 2 * dv.n] = x.ravel(order="F"), u.ravel(order="F")
    return out


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_push_screening_keeps_the_optimum_and_a_pulling_palm_is_caught(scene, mode):
    """Without the push rows (σ f_N ≥ 0) the optimum is the one with them; a result where a palm pulls
    is caught, and the rows come back with ``with_rows``."""
    prob, guess = _small_ocp(scene, mode)
    screened = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=guess.x[:, 0])
    full = screened.with_rows(push=True)
    pts = screened.points
    assert not pts.push and full.points.push and np.array_equal(full.joints, screened.joints)
    assert full.points.n_kept - pts.n_kept == len(prob.constraints.friction.cones) * pts.n_points
    a, b = full.solve(guess), screened.solve(guess)
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-5)
    assert not screened.pulls(b) and not full.pulls(a)
    assert (np.asarray(screened._point_rows(b.raw["x"]))[pts.push_rows] > 0).all(), "every palm pushes"
    # the same motion with the squeeze negated: the palms pull, which only the push rows forbid
    mirrored = dataclasses.replace(b, raw={**b.raw, "x": _negated_squeeze(screened, b.raw["x"])})
    assert screened.pulls(mirrored) and not full.pulls(mirrored)


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_squeeze_rows_only_where_f_p_is_not_a_bounded_variable(scene, mode):
    """A node's f_p is a decision variable bounded to [f_p,min, f_p,max] (a state, or the constant), so only the
    interior points of a variable f_p carry the squeeze row; the optimum still keeps f_p within its bounds."""
    prob, guess = _small_ocp(scene, mode)
    ocp = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=guess.x[:, 0])
    pts = ocp.points
    carried = pts.keep.reshape(pts.n_points, pts.per_point)[:, prob.constraints.squeeze_rows()].ravel()
    n = prob.setup.intervals
    assert not carried[: n + 1].any()
    assert carried[n + 1 :].all() if mode == "variable" else not carried.any()
    res = ocp.solve(guess)
    f_p = np.asarray(ocp._point_rows(res.raw["x"]))[prob.constraints.squeeze_rows()].ravel()
    sq = prob.constraints.squeeze
    assert res.success and (f_p >= sq.fp_min - 1e-6).all() and (f_p <= sq.fp_max + 1e-6).all()


def test_the_bound_solver_built_once_serves_other_paths_and_tells_models_apart(scene):
    """A bound solved with a solver built for another path equals one from a fresh build, and a
    friction model with other cones gets its own solver (a lower bound: paper's conditions are laxer)."""
    probs = {m: prepare(scene, motion_path(m), "variable", PlanOptions()) for m in ("3d1", "6d1")}
    bound_module._SOLVERS.clear()
    fresh = convex_bound(probs["6d1"].coeffs, probs["6d1"].constraints).t_lb
    convex_bound(probs["3d1"].coeffs, probs["3d1"].constraints)
    assert len(bound_module._SOLVERS) == 1  # same structure: one solver
    assert convex_bound(probs["6d1"].coeffs, probs["6d1"].constraints).t_lb == pytest.approx(fresh, rel=1e-9)
    paper = prepare(scene, motion_path("6d1"), "variable", PlanOptions(friction_model="paper"))
    assert convex_bound(paper.coeffs, paper.constraints).t_lb <= fresh + 1e-6
    assert len(bound_module._SOLVERS) == 2
