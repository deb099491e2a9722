"""Robustness row 11 (docs/robustness.md): property-based fuzzing of the parsers.

Arbitrary and mutated data into the YAML loaders (``scene_from_dict``, ``Path.from_dict``), the
path class (any degree, knots and evaluation point) and the plan parsers (``Plan.from_dict``,
``msg_to_plan``): the only exceptions allowed out are the project's own (``DualGraspError``). And the
other half: valid scene, path and plan files drawn around the shipped ones are accepted and read back
with the values written.
"""

from __future__ import annotations

import copy
import os
import pathlib
import tempfile
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.errors import DualGraspError
from dual_grasp.model.path import Path, load_path
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import load_scene, scene_from_dict
from dual_grasp.resources import config_path

# one fixed draw per property unless DUAL_GRASP_FUZZ=random: a run on a clean clone is then repeatable, and a new
# finding comes from exploring (``DUAL_GRASP_FUZZ=random pytest test/test_robustness_fuzz.py --hypothesis-seed=K``)
FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                derandomize=os.environ.get("DUAL_GRASP_FUZZ") != "random")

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
SHIPPED_SCENE = load_scene()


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


# what DDS can carry: a CDR string ends at its first NUL, so a string with one never reaches a subscriber as it was
# set (seen once in CI: motion '\x00' against ''), and a lone surrogate has no UTF-8 form, so no message holding one
# can be serialised or published at all (seen once in CI: path_yaml '\ud800')
_WIRE_TEXT = st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",))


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
            setattr(msg, draw.draw(st.sampled_from(_TEXT)), draw.draw(st.text(_WIRE_TEXT, max_size=40)))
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
            msg.left_trajectory.joint_names = draw.draw(st.lists(st.text(_WIRE_TEXT, max_size=5), max_size=7))
    plan = _only_our_errors(msg_to_plan, msg)
    from rclpy.serialization import serialize_message

    from dual_grasp.nodes.convert import plan_from_cdr

    raw = _only_our_errors(plan_from_cdr, serialize_message(msg))  # the controllers' path: the same verdict
    assert (plan is None) == (raw is None)
    if plan is not None:
        assert plan.to_dict() == raw[0].to_dict()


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


# ----------------------------------------------------------------------------- valid inputs are accepted
# The other half of the fuzzing: a loader that rejected everything would pass the tests above. These draw
# VALID files around the shipped ones, write them, load them with the real loaders and read every value back.
VALID = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _num(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


@st.composite
def valid_scenes(draw: st.DrawFn) -> dict:
    """scene.yaml with every number redrawn inside its physical range (disc on the face, fp_min < fp_max,
    qd_max <= qd_hw_max), the shipped contact frame and robot rotations, inertia null or not."""
    d = copy.deepcopy(SCENE)
    radius = draw(_num(0.01, 0.05))
    d["box"]["size"] = [draw(_num(0.2, 0.4)), draw(_num(0.05, 0.3)), draw(_num(0.2, 0.4))]
    d["box"]["mass"] = draw(_num(0.2, 10.0))
    d["box"]["com_offset"] = [draw(_num(-0.04, 0.04)), draw(_num(-0.04, 0.04))]  # |e| + R <= 0.09 < half faces
    d["box"]["inertia"] = draw(st.one_of(st.none(), st.builds(
        lambda a, b, c: [[a + b, 0.0, 0.0], [0.0, b + c, 0.0], [0.0, 0.0, a + c]],  # triangle inequality holds
        _num(1e-3, 0.1), _num(1e-3, 0.1), _num(1e-3, 0.1))))
    d["contact"]["radius"] = radius
    d["contact"]["palm_thickness"] = draw(_num(0.0, 0.05))
    d["friction"] = {"mu": draw(_num(0.1, 1.5)), "safety_factor": draw(_num(0.5, 1.0)),
                     "model": draw(st.sampled_from(["limit_surface", "paper"]))}
    d["gravity"] = draw(_num(1.0, 20.0))
    fp_min = draw(_num(0.0, 20.0))
    hw = [draw(_num(0.5, 4.0)) for _ in range(6)]
    d["limits"] = {"fp_min": fp_min, "fp_max": fp_min + draw(_num(1.0, 100.0)),
                   "u_max": [draw(_num(0.1, 50.0)), draw(_num(0.1, 50.0))],
                   "qd_max": [h * draw(_num(0.1, 1.0)) for h in hw], "qd_hw_max": hw}
    d["weights"] = {"k1": draw(_num(0.0, 100.0)), "k2": draw(_num(0.0, 1.0))}
    for side in ("left", "right"):
        robot = d["robots"][side]
        robot["base_xyz"] = [x + draw(_num(-0.1, 0.1)) for x in robot["base_xyz"]]
        robot["home_q"] = [draw(_num(-3.1, 3.1)) for _ in range(6)]
    return d


def _written(tmp: pathlib.Path, name: str, d: dict) -> pathlib.Path:
    f = tmp / name
    f.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    return f


@VALID
@given(d=valid_scenes())
def test_valid_scene_files_are_accepted_and_read_back(d):
    """load_scene takes every valid scene file and returns exactly the values written."""
    with tempfile.TemporaryDirectory() as tmp:
        f = _written(pathlib.Path(tmp), "scene.yaml", d)
        scene = load_scene(f)
    assert scene.source == str(f)
    box, contact, lim = d["box"], d["contact"], d["limits"]
    assert scene.mass == box["mass"] and scene.box_size.tolist() == box["size"]
    assert [scene.e_x, scene.e_y] == box["com_offset"]
    if box["inertia"] is None:  # a uniform box: m/12 (b² + c²) about each axis
        a, b, c = box["size"]
        expected = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * box["mass"] / 12
        np.testing.assert_allclose(scene.inertia, expected, rtol=1e-12)
    else:
        assert scene.inertia.tolist() == box["inertia"]
    assert scene.contact_radius == contact["radius"] and scene.palm_thickness == contact["palm_thickness"]
    assert scene.R_bl.tolist() == contact["R_bl"]
    assert (scene.mu, scene.safety_factor, scene.friction_model) == tuple(d["friction"].values())
    assert scene.mu_star == pytest.approx(d["friction"]["mu"] * d["friction"]["safety_factor"], rel=1e-15)
    assert scene.g == d["gravity"] and (scene.fp_min, scene.fp_max) == (lim["fp_min"], lim["fp_max"])
    assert scene.u_max.tolist() == lim["u_max"] and scene.qd_max.tolist() == lim["qd_max"]
    assert scene.qd_hw_max.tolist() == lim["qd_hw_max"]
    assert (scene.k1, scene.k2) == (d["weights"]["k1"], d["weights"]["k2"])
    for side in ("left", "right"):
        robot, setup = d["robots"][side], getattr(scene, side)
        assert setup.base[:3, 3].tolist() == robot["base_xyz"] and setup.base[:3, :3].tolist() == robot["rotation"]
        assert setup.home_q.tolist() == robot["home_q"]
        assert setup.tool[2, 3] == contact["palm_thickness"]


@st.composite
def valid_paths(draw: st.DrawFn) -> dict:
    """The shipped 6d1 path with every control point moved up to 2 cm / 0.05 rad, a degree of 1-5, and
    knots null (clamped uniform) or clamped with distinct interior knots."""
    d = copy.deepcopy(PATH)
    count = len(d["position_control_points"])
    move = _num(-0.02, 0.02)
    turn = _num(-0.05, 0.05)
    d["position_control_points"] = [[x + draw(move) for x in p] for p in d["position_control_points"]]
    d["angle_control_points"] = [[x + draw(turn) for x in p] for p in d["angle_control_points"]]
    degree = draw(st.integers(min_value=1, max_value=5))
    d["degree"] = degree
    interior = draw(st.one_of(st.none(), st.lists(_num(0.01, 0.99), min_size=count - degree - 1,
                                                  max_size=count - degree - 1, unique=True)))
    d["knots"] = None if interior is None else [0.0] * (degree + 1) + sorted(interior) + [1.0] * (degree + 1)
    return d


@VALID
@given(d=valid_paths())
def test_valid_path_files_are_accepted_and_read_back(d):
    """load_path takes every valid path file, returns exactly the control points, degree and knots written
    (null: clamped uniform), and the clamped curve starts and ends on its first and last control points."""
    with tempfile.TemporaryDirectory() as tmp:
        path = load_path(_written(pathlib.Path(tmp), "path.yaml", d))
    back = path.to_dict()
    assert back["name"] == d["name"] and back["degree"] == d["degree"]
    assert back["position_control_points"] == d["position_control_points"]
    assert back["angle_control_points"] == d["angle_control_points"]
    count, p = len(d["position_control_points"]), d["degree"]
    expected = d["knots"] or [0.0] * p + [k / (count - p) for k in range(count - p + 1)] + [1.0] * p
    np.testing.assert_allclose(back["knots"], expected, rtol=0, atol=1e-15)
    for s, k in ((0.0, 0), (1.0, -1)):
        np.testing.assert_allclose(path.r(s)[0], d["position_control_points"][k], atol=1e-12)
        np.testing.assert_allclose(path.theta(s)[0], d["angle_control_points"][k], atol=1e-12)


@VALID
@given(x=_num(0.55, 0.65), y=_num(-0.05, 0.05), z=_num(0.35, 0.45), turn=_num(-0.1, 0.1), f_p=_num(10.0, 45.0),
       steps=st.integers(min_value=2, max_value=40))
def test_valid_plans_are_accepted_and_read_back(x, y, z, turn, f_p, steps):
    """A plan written to plan.json reads back with the same values: every sample array, t_e and params."""
    plan = hold_plan(SHIPPED_SCENE, np.array([x, y, z]), np.array([0.0, turn, 0.0]), f_p, duration=steps * 0.004)
    with tempfile.TemporaryDirectory() as tmp:
        f = pathlib.Path(tmp) / "plan.json"
        plan.write_json(f)
        back = Plan.read_json(f)
    assert len(back.samples.t) == steps + 1 and back.t_e == plan.t_e
    np.testing.assert_array_equal(back.samples.r, np.tile([x, y, z], (steps + 1, 1)))
    np.testing.assert_array_equal(back.samples.f_p, np.full(steps + 1, f_p))
    for name in ("theta", "q_left", "q_right", "f_left", "f_right"):
        np.testing.assert_array_equal(getattr(back.samples, name), getattr(plan.samples, name), err_msg=name)
    assert back.params.mu == SHIPPED_SCENE.mu and back.params.friction_model == SHIPPED_SCENE.friction_model
