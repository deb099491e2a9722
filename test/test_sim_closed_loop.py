"""Closed loop: planner → both admittance controllers → MuJoCo, no ROS, no mocks.

A short 6D motion planned with the default limit-surface model is carried without slipping and
with the planned normal forces; the same motion squeezed at 8 N drops the box; a plan made with
the paper's friction model slips measurably more.
"""

from __future__ import annotations

import dataclasses

import pytest

from dual_grasp.app.closed_loop import run_closed_loop, with_constant_fp
from dual_grasp.control.gains import load_gains
from dual_grasp.model.path import Path
from dual_grasp.planning import PlanOptions, plan_grasp

PATH = {
    "name": "short6d", "degree": 4,
    "position_control_points": [[0.6, 0.0, 0.4], [0.65, 0.05, 0.45], [0.6, 0.1, 0.5], [0.6, 0.05, 0.6],
                                [0.55, 0.0, 0.65]],
    "angle_control_points": [[0, 0, 0], [0.1, 0, 0.05], [0.2, 0.1, 0.1], [0.15, 0.1, 0.2], [0.1, 0.05, 0.2]],
    "knots": None,
}



@pytest.fixture(scope="module")
def gains():
    return dataclasses.replace(load_gains(), presqueeze_time=1.8, squeeze_ramp_time=1.2)


@pytest.fixture(scope="module")
def plans(scene):
    path = Path.from_dict(PATH)
    return {model: plan_grasp(scene, path, "variable", PlanOptions(intervals=24, friction_model=model))
            for model in ("limit_surface", "paper")}


@pytest.fixture(scope="module")
def default_run(scene, gains, plans):
    return run_closed_loop(plans["limit_surface"], scene, gains, hold_time=0.3)


def test_limit_surface_plan_is_carried_without_slip(default_run):
    m = default_run.metrics
    assert m["aborted"] == 0.0
    assert m["slip_mm"] <= 2.0 and m["slip_deg"] <= 1.0
    for side in ("left", "right"):
        assert abs(m[f"eps_med_{side}"]) <= 3.0
        assert abs(m[f"eps_max_{side}"]) <= 10.0
    assert m["inside_cone"] == 1.0


def test_squeeze_held_at_8N_drops_the_box(scene, gains, plans):
    run = run_closed_loop(with_constant_fp(plans["limit_surface"], 8.0), scene, gains, hold_time=0.0)
    assert run.metrics["slip_mm"] > 10.0


def test_paper_friction_model_slips_more(scene, gains, plans, default_run):
    run = run_closed_loop(plans["paper"], scene, gains, hold_time=0.3)
    assert run.metrics["slip_mm"] > 3 * default_run.metrics["slip_mm"]
    assert run.metrics["slip_deg"] > 3 * default_run.metrics["slip_deg"]
