"""Robust plans: every box of the uncertainty set is held, checked independently of the planner.

The planner re-checks its own plans, so these tests judge robust plans by the independent
Newton-Euler model of test_planner.py, applied to member boxes built here (mass and inertia
scaled, COM moved, held at the contact points the plan's palms are at, squeeze off by δ), on a
fine sample of the set drawn with another seed than the planner's. Small problems (N = 24, uniform grid).
"""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest
from test_planner import independent_friction

from dual_grasp.cli import main as cli_main
from dual_grasp.errors import ConfigError
from dual_grasp.model.path import motion_path, rot_xyz
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import scene_from_dict
from dual_grasp.model.uncertainty import Member, UncertaintySet
from dual_grasp.nodes.convert import msg_to_plan, plan_to_msg
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.planning import planner as planner_mod
from dual_grasp.planning import robust as robust_mod
from dual_grasp.resources import config_path, read_yaml

MOTION = "6d1"
ROBUST = PlanOptions(intervals=24, refine=False, robust=True)
NOMINAL = dataclasses.replace(ROBUST, robust=False)
SLACK = 1.012  # the independent model's finite differences (as in test_planner.py)


@pytest.fixture(scope="module")
def plans(scene) -> dict[str, Plan]:
    path = motion_path(MOTION)
    return {"robust": plan_grasp(scene, path, "variable", ROBUST), "nominal": plan_grasp(scene, path, "variable",
                                                                                         NOMINAL)}  # fmt: skip


def member_view(plan: Plan, scene, m: Member):
    """(plan, scene) of one member box as the independent model needs them, built here from the scene.

    The palms stay where the plan put them: the member's COM is the nominal contact point minus its
    own contact offset; the applied squeeze is m.squeeze·f_p.
    """
    box = scene.with_overrides(mass=m.mass, inertia=scene.inertia * m.mass / scene.mass, e_x=m.e_x, e_y=m.e_y,
                               mu=m.mu, uncertainty=None)  # fmt: skip
    smp = plan.samples
    axes = rot_xyz(smp.theta) @ scene.R_bl
    offset = np.array([scene.e_x - m.e_x, scene.e_y - m.e_y, 0.0])
    r = smp.r + np.einsum("nij,j->ni", axes, offset)
    return dataclasses.replace(plan, samples=dataclasses.replace(smp, r=r, f_p=smp.f_p * m.squeeze)), box


def worst_over(plan: Plan, scene, members) -> tuple[float, Member]:
    ratios = [independent_friction(*member_view(plan, scene, m), "limit_surface").max() for m in members]
    j = int(np.argmax(ratios))
    return float(ratios[j]), members[j]


def test_every_member_of_a_fine_sample_is_held(plans, scene):
    """All 32 corners and 300 members drawn with another seed hold, by the independent model."""
    u = scene.uncertainty
    worst, member = worst_over(plans["robust"], scene, [*u.corners(), *u.sample(300, seed=12345)])
    assert worst <= SLACK, member
    assert worst > 0.95, "a time-optimal robust plan should use the cone of its worst box"


def test_the_nominal_plan_lets_the_worst_box_slip(plans, scene):
    """The point of it: the plan made for 2.022 kg does not hold the set's heaviest, most slippery box."""
    u = scene.uncertainty
    worst, _ = worst_over(plans["nominal"], scene, u.binding_corners())
    assert worst > 1.1


def test_robust_squeeze_covers_the_worst_box_at_rest(plans, scene):
    """At s = 0 the box rests: f_p·(1 − ε) must carry the worst corner's static limit-surface load (closed form)."""
    u = scene.uncertainty
    m, mu = u.mass[1], scene.safety_factor * u.mu[0]
    f_t, t_n = m * scene.g / 2, max(abs(e) for e in u.e_x) * m * scene.g / 2
    need = np.hypot(f_t / mu, t_n / (2 / 3 * mu * scene.contact_radius))
    assert plans["robust"].samples.f_p[0] * (1 - u.tracking_error) >= need * (1 - 1e-3)
    assert plans["robust"].samples.f_p.min() > plans["nominal"].samples.f_p.max()


def test_plan_records_the_set_and_its_recheck(plans, scene, tmp_path):
    plan = plans["robust"]
    assert plan.robust and plan.uncertainty == scene.uncertainty
    check = plan.extras["robust_check"]
    assert check["corners"] == 32 and check["sampled"] == robust_mod.SAMPLE_SIZE and check["searched"] > 0
    assert len(check["imposed"]) >= 4
    f = tmp_path / "plan.json"
    plan.write_json(f)
    back = Plan.read_json(f)
    assert back.robust and back.uncertainty == scene.uncertainty
    assert not plans["nominal"].robust and plans["nominal"].uncertainty is None
    msg_back = msg_to_plan(plan_to_msg(plan, None))
    assert msg_back.robust and msg_back.uncertainty == scene.uncertainty


def test_a_one_point_set_is_the_nominal_plan(plans, scene):
    """A set holding only the scene's own box (no tracking error) gives the nominal optimum."""
    point = UncertaintySet(mass=(scene.mass,) * 2, e_x=(scene.e_x,) * 2, e_y=(scene.e_y,) * 2, mu=(scene.mu,) * 2)
    plan = plan_grasp(scene.with_overrides(uncertainty=point), motion_path(MOTION), "variable", ROBUST)
    assert plan.objective == pytest.approx(plans["nominal"].objective, rel=1e-9)
    assert plan.t_e == pytest.approx(plans["nominal"].t_e, rel=1e-9)


def test_a_box_left_out_of_the_constraints_is_found_and_imposed(scene, monkeypatch):
    """The search after each solve adds a member the constraints missed (here: all corners but one)."""
    only = robust_mod.corner_blocks(scene)[:1]
    monkeypatch.setattr(planner_mod, "corner_blocks", lambda _scene: only)
    said: list[str] = []
    plan = plan_grasp(scene, motion_path(MOTION), "constant", ROBUST, progress=said.append)
    assert any("imposing it too" in line for line in said)
    assert len(plan.extras["robust_check"]["imposed"]) > 1
    assert plan.extras["robust_check"]["worst_ratio"] <= 1 + 1e-3


def _scene_file(tmp_path, section) -> str:
    """The shipped scene with ``section`` merged into its uncertainty set (None: no set)."""
    d = copy.deepcopy(read_yaml(config_path("scene.yaml"), "scene"))
    if section is None:
        d.pop("uncertainty")
    else:
        d["uncertainty"].update(section)
    f = tmp_path / "scene.yaml"
    f.write_text(json.dumps(d), encoding="utf-8")  # JSON is YAML
    return str(f)


@pytest.mark.parametrize(("section", "start"), [
    (None, "uncertainty: "),
    ({"mass": [1.8, 2.8]}, "uncertainty.mass: the heaviest box (m_b = 2.8 kg) needs f_p = "),
    ({"mu": [0.3, 0.5317]}, "uncertainty.mu: the most slippery box"),
    ({"mass": [2.2, 1.8]}, "uncertainty.mass: the range [2.2, 1.8] is empty"),
    ({"e_x": [0.02, 0.04], "spin": 1}, "uncertainty.spin: unknown key"),
])  # fmt: skip
def test_cli_refuses_in_one_line(tmp_path, capsys, section, start):
    rc = cli_main(["plan", "--motion", MOTION, "--robust", "--scene", _scene_file(tmp_path, section),
                   "--intervals", "12", "--uniform", "--out", str(tmp_path / "p.json")])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith(f"dual-grasp plan: error: {start}"), err
    assert "\n" not in err and not (tmp_path / "p.json").exists()


def test_cli_robust_writes_a_robust_plan(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert cli_main(["plan", "--motion", MOTION, "--robust", "--intervals", "12", "--uniform", "--out", str(out)]) == 0
    assert "robust: 4 boxes of the set imposed" in capsys.readouterr().out
    d = json.loads(out.read_text(encoding="utf-8"))
    assert d["extras"]["robust"] is True and d["extras"]["uncertainty"]["mass"] == [1.8, 2.2]


def test_plan_of_another_schema_or_a_bad_set_is_refused(plans, tmp_path):
    d = plans["robust"].to_dict()
    with pytest.raises(ConfigError, match="^schema: "):
        Plan.from_dict({**d, "schema": "dual_grasp.plan/0"})
    bad = copy.deepcopy(d)
    bad["extras"]["uncertainty"]["mass"] = [2.2, 1.8]
    with pytest.raises(ConfigError, match=r"^extras\.uncertainty\.mass: "):
        Plan.from_dict(bad)
    old = copy.deepcopy(d)
    for key in ("robust", "uncertainty", "robust_check"):
        old["extras"].pop(key)
    assert not Plan.from_dict(old).robust
    f = tmp_path / "other.json"
    f.write_text(json.dumps({**d, "schema": "something/2"}), encoding="utf-8")
    assert cli_main(["simulate", "--plan", str(f), "--out", str(tmp_path / "run")]) == 2


def test_scene_overrides_keep_and_validate_the_set(scene):
    d = read_yaml(config_path("scene.yaml"), "scene")
    assert scene_from_dict(d).uncertainty == scene.uncertainty
    with pytest.raises(ConfigError, match=r"^uncertainty\.e_x: "):
        scene.with_overrides(contact_radius=0.065)  # the corners' discs no longer fit on the face
