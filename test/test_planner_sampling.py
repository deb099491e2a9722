"""Sampling a plan: the joint path on the 4 ms grid follows the coefficient table's IK branch.

The plan's samples take, at each s, the closed-form IK solution nearest the table's joint path
there instead of tracking the branch sample by sample; both must give the same joints, and a
sample off that branch must be refused rather than silently switched.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dual_grasp.errors import ReachabilityError
from dual_grasp.model import grasp
from dual_grasp.model.kinematics import Arm, track_ik
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import Path, motion_path
from dual_grasp.planning import PlanOptions
from dual_grasp.planning.constraints import SIDES, joint_path, path_coefficients
from dual_grasp.planning.planner import prepare


def test_plan_joints_equal_the_tracked_ik_branch(scene, short_plan):
    """q and q̇ of a real plan's samples against track_ik along the samples and J⁻¹ξ'ṡ."""
    s = short_plan.samples
    path = Path.from_dict(short_plan.path)
    unit = path.motion(s.s, np.ones_like(s.s), np.zeros_like(s.s))
    for side in SIDES:
        arm = Arm.from_setup(scene.robot(side))
        palm = palm_motion(scene, side, unit)
        q0 = arm.ik_nearest(palm.T[0], scene.robot(side).home_q)
        q = track_ik(arm, palm.T, q0, s.s, side)
        np.testing.assert_allclose(getattr(s, f"q_{side}"), q, atol=1e-12)
        qd = np.stack([np.linalg.solve(arm.jacobian(qi), xi) for qi, xi in zip(q, palm.twist, strict=True)])
        np.testing.assert_allclose(getattr(s, f"qd_{side}"), qd * s.sd[:, None], atol=1e-9)


def test_sample_off_the_tables_branch_is_refused(scene):
    """A table on another IK branch (elbow flipped by 2 rad) does not let the samples jump to it."""
    path = motion_path("6d1")
    table = path_coefficients(scene, path, np.linspace(0.0, 1.0, 241))
    moved = dataclasses.replace(table, q=table.q + np.r_[0, 0, 2.0, 0, 0, 0, np.zeros(6)])
    np.testing.assert_allclose(joint_path(scene, path, table.s, table)[0], table.q, atol=1e-12)
    with pytest.raises(ReachabilityError, match="left robot .*followed IK branch"):
        joint_path(scene, path, table.s, moved)


@pytest.mark.parametrize("model", ["paper", "limit_surface"])
def test_rest_squeeze_from_the_table_is_the_static_minimum(scene, model):
    """The re-plan's at-rest check (constant f_p) uses the table's closed form: it equals static_fp_min."""
    prob = prepare(scene, motion_path("6d2"), "constant", PlanOptions(friction_model=model))
    zero = np.zeros(prob.coeffs.s.size)
    need = prob.constraints.friction.required_fp(prob.coeffs, zero, zero)[::10]
    static = [grasp.static_fp_min(scene, model, th) for th in prob.path.theta(prob.coeffs.s[::10])]
    np.testing.assert_allclose(need, static, rtol=1e-9)
