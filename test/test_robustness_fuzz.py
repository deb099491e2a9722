"""Robustness row 11 (issue 7, docs/robustness.md): property-based fuzzing of the parsers.

Arbitrary and mutated data into the YAML loaders (``scene_from_dict``, ``Path.from_dict``), the
path class (any degree, knots and evaluation point) and the plan parsers (``Plan.from_dict``,
``msg_to_plan``): the only exceptions allowed out are the project's own (``DualGraspError``).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.errors import DualGraspError
from dual_grasp.model.path import Path
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import load_scene, scene_from_dict
from dual_grasp.resources import config_path

FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=10**300, max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
)
data = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                      st.dictionaries(st.text(max_size=6), inner, max_size=5)),
                    max_leaves=20)


def _mutate(doc: Any, draw: st.DrawFn) -> Any:
    """A copy of ``doc`` with one nested value replaced, one key deleted or one list cut or grown."""
    doc = copy.deepcopy(doc)
    node, steps = doc, draw(st.integers(min_value=0, max_value=4))
    for _ in range(steps):
        if isinstance(node, dict) and node:
            key = draw(st.sampled_from(sorted(node, key=str)))
        elif isinstance(node, list) and node:
            key = draw(st.integers(min_value=0, max_value=len(node) - 1))
        else:
            break
        if not isinstance(node[key], dict | list) or not node[key]:
            break
        node = node[key]
    if isinstance(node, dict) and node:
        key = draw(st.sampled_from(sorted(node, key=str)))
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            node[key] = draw(data)
        elif action == "delete":
            del node[key]
        else:
            node[draw(st.text(max_size=6))] = draw(data)
    elif isinstance(node, list) and node:
        action = draw(st.sampled_from(["replace", "cut", "grow"]))
        i = draw(st.integers(min_value=0, max_value=len(node) - 1))
        if action == "replace":
            node[i] = draw(data)
        elif action == "cut":
            del node[i:]
        else:
            node.append(draw(data))
    return doc


def _only_our_errors(fn, *args: Any) -> Any:
    try:
        return fn(*args)
    except DualGraspError:
        return None


SCENE = yaml.safe_load(config_path("scene.yaml").read_text(encoding="utf-8"))
PATH = yaml.safe_load(config_path("paths", "6d1.yaml").read_text(encoding="utf-8"))


@FUZZ
@given(st.one_of(data, st.dictionaries(st.sampled_from(sorted(SCENE)), data)))
def test_scene_loader_arbitrary_data(d):
    _only_our_errors(scene_from_dict, d)


@FUZZ
@given(st.data())
def test_scene_loader_mutated_scene(draw):
    _only_our_errors(scene_from_dict, _mutate(SCENE, draw.draw))


@FUZZ
@given(st.one_of(data, st.dictionaries(st.sampled_from(["name", "degree", "position_control_points",
                                                         "angle_control_points", "knots"]), data)))
def test_path_loader_arbitrary_data(d):
    _only_our_errors(Path.from_dict, d)


@FUZZ
@given(st.data())
def test_path_loader_mutated_path(draw):
    _only_our_errors(Path.from_dict, _mutate(PATH, draw.draw))


finite = st.floats(min_value=-1e6, max_value=1e6)


@FUZZ
@given(
    count=st.integers(min_value=1, max_value=10),
    degree=st.integers(min_value=-1, max_value=12),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    knot_kind=st.sampled_from(["none", "sorted", "random", "repeated"]),
    s=st.lists(st.floats(allow_nan=False), min_size=1, max_size=5),
    order=st.integers(min_value=0, max_value=3),
)
def test_path_class_any_degree_knots_and_s(count, degree, seed, knot_kind, s, order):
    rng = np.random.default_rng(seed)
    p, o = rng.uniform(-2, 2, (count, 3)), rng.uniform(-3, 3, (count, 3))
    n_knots = count + max(degree, 0) + 1
    knots = {"none": None, "sorted": np.sort(rng.uniform(0, 1, n_knots)), "random": rng.uniform(-1, 2, n_knots),
             "repeated": np.r_[np.zeros(max(degree, 0) + 1), np.full(max(count - degree - 1, 0), 0.5),
                               np.ones(max(degree, 0) + 1)]}[knot_kind]
    if knot_kind == "sorted" and degree >= 0:
        knots[: degree + 1], knots[-degree - 1:] = 0.0, 1.0
    path = _only_our_errors(Path, p, o, degree, knots)
    if path is None:
        return
    r, th = path.r(s, order), path.theta(s, order)
    assert r.shape == th.shape == (len(s), 3)
    assert np.all(np.isfinite(r)) and np.all(np.isfinite(th))
    m = path.motion(np.clip(s, 0, 1), 0.5, 0.1, 0.0)
    assert np.all(np.isfinite(m.omega))


@pytest.fixture(scope="module")
def plan_dict() -> dict:
    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.012)
    return plan.to_dict()


@FUZZ
@given(draw=st.data())
def test_plan_parser_mutated_plan(plan_dict, draw):
    _only_our_errors(Plan.from_dict, _mutate(plan_dict, draw.draw))


@FUZZ
@given(d=data)
def test_plan_parser_arbitrary_data(d):
    _only_our_errors(Plan.from_dict, d)


# ----------------------------------------------------------------------------- GraspPlan messages
_FLOAT_SEQ = ("time_from_start", "s", "sd", "sdd", "sddd", "f_p", "fpd", "fpdd", "theta", "f_left", "f_right",
              "t_left_n", "t_right_n")
_FLOAT = ("t_e", "objective", "mass", "mu", "mu_star", "contact_radius", "width", "e_x", "e_y", "fp_min", "fp_max",
          "k1", "k2", "g", "t_lb", "solve_time", "build_time")
_TEXT = ("motion", "fp_mode", "friction_model", "path_yaml", "extras_json", "solver_status")
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@pytest.fixture(scope="module")
def plan_msg(plan_dict):
    pytest.importorskip("dual_grasp_msgs")
    from builtin_interfaces.msg import Time

    from dual_grasp.nodes.convert import plan_to_msg

    return plan_to_msg(Plan.from_dict(plan_dict), Time(sec=5))


@FUZZ
@given(draw=st.data())
def test_msg_to_plan_mutated_message(plan_msg, draw):
    from dual_grasp.nodes.convert import msg_to_plan

    msg = copy.deepcopy(plan_msg)
    for _ in range(draw.draw(st.integers(min_value=1, max_value=3))):
        kind = draw.draw(st.sampled_from(["seq", "float", "text", "poses", "points", "names"]))
        if kind == "seq":
            name = draw.draw(st.sampled_from(_FLOAT_SEQ))
            setattr(msg, name, draw.draw(st.lists(floats, max_size=12)))
        elif kind == "float":
            setattr(msg, draw.draw(st.sampled_from(_FLOAT)), draw.draw(floats))
        elif kind == "text":
            setattr(msg, draw.draw(st.sampled_from(_TEXT)), draw.draw(st.text(max_size=40)))
        elif kind == "poses":
            msg.object_poses = msg.object_poses[: draw.draw(st.integers(min_value=0, max_value=len(msg.object_poses)))]
            msg.left_base.orientation.w = draw.draw(floats)
        elif kind == "points":
            traj = msg.right_trajectory
            keep = draw.draw(st.integers(min_value=0, max_value=len(traj.points)))
            traj.points = traj.points[:keep]
            if traj.points:
                traj.points[0].positions = draw.draw(st.lists(floats, max_size=8))
        else:
            msg.left_trajectory.joint_names = draw.draw(st.lists(st.text(max_size=5), max_size=7))
    _only_our_errors(msg_to_plan, msg)


def test_fuzzing_findings_stay_fixed(plan_dict):
    """What the fuzzing found: integers beyond float range (OverflowError from the scene, path and plan
    parsers) and interior knots repeated beyond the degree (scipy ValueError from the path)."""
    d = copy.deepcopy(SCENE)
    d["box"]["mass"] = 10**400
    with pytest.raises(DualGraspError, match="box.mass"):
        scene_from_dict(d)
    with pytest.raises(DualGraspError, match=r"position_control_points\[0\]"):
        Path.from_dict({**PATH, "position_control_points": [[10**400, 0, 0]] + PATH["position_control_points"][1:]})
    bad = copy.deepcopy(plan_dict)
    bad["t_e"] = 10**400
    with pytest.raises(DualGraspError, match="t_e"):
        Plan.from_dict(bad)
    bad = copy.deepcopy(plan_dict)
    bad["samples"]["s"][0] = 10**400
    with pytest.raises(DualGraspError, match="samples.s"):
        Plan.from_dict(bad)
    with pytest.raises(DualGraspError, match="knots"):
        Path.from_dict({**PATH, "knots": [10**400] * 18})
    with pytest.raises(DualGraspError, match="repeat each at most 1 time"):
        Path(np.zeros((4, 3)), np.zeros((4, 3)), 1, [0, 0, 0.5, 0.5, 1, 1])
