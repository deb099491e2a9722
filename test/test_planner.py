"""Planner (issue 4): real IPOPT solves on small problems, re-checked on the fine grid."""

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
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import load_scene
from dual_grasp.planning import Plan, PlanOptions, plan_grasp
from dual_grasp.planning.bound import convex_bound, warm_start
from dual_grasp.planning.ocp import ReducedOcp
from dual_grasp.planning.plain import dh_fk_casadi
from dual_grasp.planning.planner import WARM_SLOWDOWN, prepare, solve_ocp
from dual_grasp.planning.trajectory import JerkProfile, uniform_grid

N_SMALL = 24
MOTION = "6d1"
FAST = PlanOptions(intervals=N_SMALL, refine=False)  # uniform grid only: keeps the suite quick


@pytest.fixture(scope="module")
def scene():
    return load_scene()


@pytest.fixture(scope="module")
def plans(scene) -> dict[str, Plan]:
    path = motion_path(MOTION)
    return {mode: plan_grasp(scene, path, mode, FAST) for mode in ("constant", "variable")}


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_small_solve_converges_and_passes_recheck(plans, mode):
    plan = plans[mode]
    assert plan.solver.success and plan.solver.intervals == N_SMALL
    assert max(plan.extras["recheck"].values()) <= 1.01
    assert plan.dt <= 0.004 + 1e-12
    s = plan.samples
    assert s.s[0] == pytest.approx(0.0, abs=1e-9) and s.s[-1] == pytest.approx(1.0, abs=1e-6)
    assert abs(s.sd[0]) < 1e-9 and abs(s.sd[-1]) < 1e-6


def test_recheck_is_independent_of_the_ocp(plans, scene):
    """The stored forces equal a fresh math-core evaluation of the sampled motion."""
    plan = plans["variable"]
    s = plan.samples
    path = motion_path(MOTION)
    forces = grasp.contact_forces(scene, path.motion(s.s, s.sd, s.sdd, s.sddd), s.f_p)
    np.testing.assert_allclose(forces.f_left, s.f_left, atol=1e-9)
    ratio = grasp.friction_ratio(forces, scene, "limit_surface")
    assert ratio.max() <= 1.01
    assert ratio.max() > 0.9, "a time-optimal plan should use the friction cone"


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
    assert max(refined.extras["recheck"].values()) <= 1.01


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
    assert max(plan.extras["recheck"].values()) <= 1.01


def test_tighter_joint_limits_give_a_longer_motion(scene, plans):
    slow = scene.with_overrides(qd_max=scene.qd_max * 0.6)
    plan = plan_grasp(slow, motion_path(MOTION), "constant", FAST)
    assert plan.t_e > plans["constant"].t_e * 1.05
    assert plan.extras["recheck"]["left joint speed"] <= 1.01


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


def _small_ocp(scene, mode: str, **setup_changes):
    """A small ReducedOcp of MOTION and its warm start (the planner's own pipeline)."""
    prob = prepare(scene, motion_path(MOTION), mode, PlanOptions(intervals=8))
    setup = dataclasses.replace(prob.setup, **setup_changes)
    bound = convex_bound(prob.coeffs, prob.cones, setup)
    guess = warm_start(bound, prob.coeffs, prob.cones, setup, WARM_SLOWDOWN)
    return prob, setup, guess


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_block_hessian_is_the_hessian_of_the_lagrangian(scene, mode):
    """The assembled per-interval Hessian equals central differences of CasADi's own ∇L."""
    prob, setup, guess = _small_ocp(scene, mode)
    ocp = ReducedOcp(prob.coeffs, prob.cones, setup, s_nodes=guess.x[:, 0])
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


@pytest.mark.parametrize("mode", ["constant", "variable"])
def test_block_jacobian_is_casadis_jacobian_of_the_constraints(scene, mode):
    """The assembled (g, ∂g/∂w) equals CasADi's automatic Jacobian of the same constraint function."""
    prob, setup, guess = _small_ocp(scene, mode)
    ocp = ReducedOcp(prob.coeffs, prob.cones, setup, s_nodes=guess.x[:, 0])
    w0 = ocp.pack(guess) + 1e-3 * np.random.default_rng(2).standard_normal(ocp.pack(guess).size)
    g_fun = ocp._solver.get_function("nlp_g")
    w = ca.MX.sym("w", w0.size)
    reference = ca.Function("ref", [w], [ca.jacobian(g_fun(w, []), w)])(w0).full()
    g, jac = ocp._solver.get_function("nlp_jac_g")(w0, [])
    np.testing.assert_array_equal(g.full(), g_fun(w0, []).full())
    np.testing.assert_allclose(jac.full(), reference, atol=1e-12 * np.abs(reference).max())


def test_joint_screening_keeps_the_binding_joints_and_the_optimum(scene):
    """Screened rows change nothing at the optimum; rows the optimum needs are found and added."""
    prob, setup, guess = _small_ocp(scene, "constant", qd_max=0.5 * scene.qd_max)  # joint-limited
    full = ReducedOcp(prob.coeffs, prob.cones, setup)
    screened = ReducedOcp(prob.coeffs, prob.cones, setup, s_nodes=guess.x[:, 0])
    assert screened.joints.sum() < 0.6 * full.joints.sum()
    a, b = full.solve(guess), screened.solve(guess)
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-6)
    assert screened.missing_joints(b) is None
    # with no joint rows at all the optimum runs over the limits, and the check says where
    bare = ReducedOcp(prob.coeffs, prob.cones, setup, joints=np.zeros_like(full.joints))
    grown = bare.missing_joints(bare.solve(guess))
    assert grown is not None and grown.any()
    fixed = solve_ocp(bare, guess, 0, lambda _msg: None)[-1]
    assert bare.missing_joints(fixed) is None, "after re-solving no joint row of any point is violated"
    assert fixed.objective == pytest.approx(a.objective, rel=1e-4)
