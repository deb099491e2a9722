"""planner_node's ``robust`` request field: a robust plan over the service, its set in extras_json."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
import rclpy
from dual_grasp_msgs.srv import PlanGrasp

from dual_grasp.model.grasp import static_fp_min
from dual_grasp.model.uncertainty import Member, member_scene
from dual_grasp.nodes.convert import msg_to_plan
from dual_grasp.nodes.planner_node import PlannerNode


@pytest.fixture(scope="module")
def node() -> Iterator[PlannerNode]:
    rclpy.init()
    n = PlannerNode()
    try:
        yield n
    finally:
        n.destroy_node()
        rclpy.try_shutdown()


def test_robust_request_plans_for_the_set(node):
    req = PlanGrasp.Request(motion="6d1", intervals=12, publish=False, robust=True)
    assert node.resolve(req).options.robust
    assert not node.resolve(PlanGrasp.Request(motion="6d1")).options.robust
    resp = node._on_plan_grasp(req, PlanGrasp.Response())
    assert resp.success, resp.message
    extras = json.loads(resp.plan.extras_json)
    assert extras["robust"] is True and extras["uncertainty"] == node.scene.uncertainty.to_dict()
    plan = msg_to_plan(resp.plan)
    assert plan.robust and plan.uncertainty == node.scene.uncertainty
    u = node.scene.uncertainty
    worst = member_scene(node.scene, Member(u.mass[1], u.e_x[1], u.e_y[0], u.mu[0]))
    assert plan.samples.f_p[0] * (1 - u.tracking_error) >= static_fp_min(worst, "limit_surface") * (1 - 1e-3)
    assert "robust" in resp.message
