"""Re-planning from a moving state (plan_grasp(start=...), dual-grasp plan --from/--at).

A re-plan starts at the running plan's exact state at T (s, ṡ, s̈, f_p, ḟ_p, f̈_p), read back
from plan.json; with the scene unchanged it is no costlier than the rest of the running plan;
a heavier box the squeeze at T cannot hold, a time outside the plan, another path or a plan
without its jerk profile are refused with one line naming the condition or the field.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path as FsPath

import numpy as np
import pytest

from dual_grasp import cli
from dual_grasp.errors import ConfigError, PhysicsError
from dual_grasp.model.path import motion_path
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import Scene
from dual_grasp.planning.planner import PlanOptions, plan_grasp, start_at
from dual_grasp.planning.trajectory import JerkProfile

FAST = PlanOptions(intervals=16, refine=False)


@pytest.fixture(scope="module", params=["variable", "constant"])
def running(request: pytest.FixtureRequest, scene: Scene, tmp_path_factory: pytest.TempPathFactory
            ) -> tuple[Plan, FsPath]:  # fmt: skip
    plan = plan_grasp(scene, motion_path("6d1"), request.param, FAST)
    file = tmp_path_factory.mktemp("replan") / f"{request.param}.json"
    plan.write_json(file)
    return plan, file


def state(plan: Plan, k: int) -> np.ndarray:
    """(3, 2) [σ, σ̇, σ̈] of s and f_p at sample k."""
    x = plan.samples
    return np.array([[x.s[k], x.f_p[k]], [x.sd[k], x.fpd[k]], [x.sdd[k], x.fpdd[k]]])


def remaining_cost(plan: Plan, t: float) -> float:
    """∫ (1 + k1 f_p + k2 uᵀu) dt over [t, t_e] of the running plan (eq 29a), on a 0.1 ms grid."""
    rec = plan.extras["profile"]
    prof = JerkProfile(np.array(rec["durations"]), np.array(rec["x0"]), np.array(rec["u"]))
    tt = np.linspace(t, prof.t_e, int((prof.t_e - t) / 1e-4) + 1)
    x, u = prof.sample(tt)
    p = plan.params
    return float(np.trapezoid(1 + p.k1 * x[:, 0, 1] + p.k2 * np.sum(u**2, axis=1), tt))


def test_replan_starts_at_the_running_plans_state_read_back_from_json(running, scene):
    plan, file = running
    k = len(plan.samples) // 3  # a sample time: the running plan's own state there is its sample
    at = float(plan.samples.t[k])
    start = start_at(Plan.read_json(file), at)
    np.testing.assert_allclose(start.x, state(plan, k), rtol=0.0, atol=1e-9)
    lighter = dataclasses.replace(scene, mass=0.85 * scene.mass)
    new = plan_grasp(lighter, motion_path("6d1"), plan.fp_mode, start=start)
    np.testing.assert_allclose(state(new, 0), state(plan, k), rtol=0.0, atol=1e-9)
    assert new.samples.s[-1] == pytest.approx(1.0, abs=1e-6) and abs(new.samples.sd[-1]) < 1e-6
    assert max(new.extras["recheck"].values()) <= 1.01
    assert new.extras["replanned_from"]["at"] == at and new.params.mass == lighter.mass
    assert new.solver.t_lb is None and new.extras["timing"]["bound_s"] < 0.05  # no bound: nothing to bound from


def test_replan_with_the_same_scene_is_no_costlier_than_the_rest_of_the_running_plan(running, scene):
    plan, _ = running
    at = 0.3 * plan.t_e
    new = plan_grasp(scene, motion_path("6d1"), plan.fp_mode, start=start_at(plan, at))
    assert new.objective <= remaining_cost(plan, at) * (1 + 1e-4)
    assert at + new.t_e == pytest.approx(plan.t_e, rel=0.05)


def test_a_heavier_box_the_squeeze_at_t_cannot_hold_is_refused_naming_the_need(running, scene):
    plan, _ = running
    heavier = dataclasses.replace(scene, mass=1.3 * scene.mass)
    refused = r"^re-plan at T = .* needs f_p ≥ [0-9.]+ N, more than the (constant )?squeeze"
    with pytest.raises(PhysicsError, match=refused):
        plan_grasp(heavier, motion_path("6d1"), plan.fp_mode, start=start_at(plan, 0.3 * plan.t_e))


@pytest.mark.parametrize("at", [-0.1, 1e3, float("nan")])
def test_a_time_outside_the_plan_is_refused(running, at):
    with pytest.raises(ConfigError, match=r"^at: the re-plan time must be in \[0, "):
        start_at(running[0], at)


def test_another_path_and_a_plan_without_profile_are_refused(running, scene):
    plan, _ = running
    with pytest.raises(ConfigError, match=r"^path: a re-plan follows the running plan's path '6d1'"):
        plan_grasp(scene, motion_path("3d1"), plan.fp_mode, start=start_at(plan, 1.0))
    bare = dataclasses.replace(plan, extras={k: v for k, v in plan.extras.items() if k != "profile"})
    with pytest.raises(ConfigError, match=r"^extras.profile: the plan records no jerk profile"):
        start_at(bare, 1.0)


def test_cli_replans_from_a_plan_file(running, tmp_path, capsys):
    plan, file = running
    scene_file = tmp_path / "light.yaml"
    text = (FsPath(cli.__file__).parents[1] / "config" / "scene.yaml").read_text(encoding="utf-8")
    scene_file.write_text(text.replace(f"mass: {plan.params.mass}", f"mass: {0.9 * plan.params.mass}"), "utf-8")
    out = tmp_path / "new.json"
    assert cli.main(["plan", "--from", str(file), "--at", "1.0", "--scene", str(scene_file), "--out", str(out)]) == 0
    new = Plan.read_json(out)
    assert new.fp_mode == plan.fp_mode and new.params.mass == pytest.approx(0.9 * plan.params.mass)
    np.testing.assert_allclose(state(new, 0), start_at(plan, 1.0).x, rtol=0.0, atol=1e-9)
    assert "re-planning from T = 1.000 s" in capsys.readouterr().out
    assert cli.main(["plan", "--motion", "6d1", "--at", "1.0", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("dual-grasp plan: error: --at:") and "\n" not in err
