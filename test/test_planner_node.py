"""planner_node in-process: the planner node and a client node in one executor.

Real PlanGrasp calls on small problems (N = 12 shooting intervals, ~1 s each): the typed
response, the transient-local plan topic, the busy answer, re-plans from the last published plan
with an inline scene (stamp and state continuity), and one-line errors that name
the offending request field.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator

import numpy as np
import pytest
import rclpy
from dual_grasp_msgs.msg import GraspPlan
from dual_grasp_msgs.srv import PlanGrasp
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from dual_grasp.nodes.convert import msg_to_plan
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC
from dual_grasp.nodes.interfaces import PLAN_SERVICE as SERVICE
from dual_grasp.nodes.planner_node import PlannerNode
from dual_grasp.planning.planner import start_at
from dual_grasp.resources import config_path

N = 12
TIMEOUT = 120.0


class Rig:
    """Planner node + client node spun by one MultiThreadedExecutor."""

    def __init__(self) -> None:
        self.planner = PlannerNode()
        self.client_node = Node("planner_test_client")
        self.client = self.client_node.create_client(PlanGrasp, SERVICE)
        self.executor = MultiThreadedExecutor(num_threads=3)
        self.executor.add_node(self.planner)
        self.executor.add_node(self.client_node)
        assert self.client.wait_for_service(timeout_sec=10.0)

    def spin_until(self, *futures: Future, timeout: float = TIMEOUT) -> None:
        """Spin until every future is done (or fail after ``timeout`` s)."""
        end = time.monotonic() + timeout
        while not all(f.done() for f in futures) and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        assert all(f.done() for f in futures), "no answer within the timeout"

    def call(self, **fields: object) -> PlanGrasp.Response:
        future = self.client.call_async(PlanGrasp.Request(**fields))
        self.spin_until(future)
        return future.result()


@pytest.fixture(scope="module")
def rig() -> Iterator[Rig]:
    rclpy.init()
    r = Rig()
    try:
        yield r
    finally:
        r.executor.shutdown()
        r.planner.destroy_node()
        r.client_node.destroy_node()
        rclpy.try_shutdown()


def test_plan_grasp_returns_a_typed_plan_and_publishes_it(rig):
    t_sent = rig.client_node.get_clock().now().nanoseconds * 1e-9
    resp = rig.call(motion="6d1", fp_mode="variable", intervals=N, start_delay=3.2)
    t_back = rig.client_node.get_clock().now().nanoseconds * 1e-9
    assert resp.success, resp.message
    assert isinstance(resp.plan, GraspPlan)
    assert resp.message.startswith("planned 6d1") and "\n" not in resp.message
    msg = resp.plan
    assert msg.motion == "6d1" and msg.fp_mode == "variable" and msg.intervals == N
    assert msg.solver_success and msg.t_e > 0 and msg.friction_model == "limit_surface"
    assert len(msg.time_from_start) == len(msg.object_poses) == len(msg.left_trajectory.points) > 100
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    assert t_sent + 3.2 <= stamp <= t_back + 3.2
    plan = msg_to_plan(msg)
    assert plan.t_e == msg.t_e and plan.samples.s[-1] == pytest.approx(1.0, abs=1e-6)

    received: list[GraspPlan] = []
    sub = rig.client_node.create_subscription(GraspPlan, PLAN_TOPIC, received.append, PLAN_QOS)
    try:
        end = time.monotonic() + 10.0
        while not received and time.monotonic() < end:
            rig.executor.spin_once(timeout_sec=0.1)
    finally:
        rig.client_node.destroy_subscription(sub)
    assert received, "a late subscriber must get the transient-local plan"
    assert received[-1].header.stamp == msg.header.stamp and list(received[-1].s) == list(msg.s)


def test_inline_path_yaml_with_node_defaults(rig):
    text = config_path("paths", "3d1.yaml").read_text(encoding="utf-8")
    resp = rig.call(motion="", path_yaml=text, fp_mode="constant", intervals=N, publish=False)
    assert resp.success, resp.message
    assert resp.message.startswith("planned path_yaml:")
    assert resp.plan.fp_mode == "constant" and "published" not in resp.message
    fp = list(resp.plan.f_p)
    assert max(fp) - min(fp) < 1e-9 * max(fp)


def test_request_while_busy_is_answered_before_the_plan(rig):
    """Of two requests sent together, one is planned and the other is answered "busy" while that plan
    is still being made (how soon is measured by benchmarks/timing_bench.py)."""
    futures = [rig.client.call_async(PlanGrasp.Request(motion="6d1", intervals=N, publish=False)) for _ in range(2)]
    end = time.monotonic() + TIMEOUT
    while not any(f.done() for f in futures) and time.monotonic() < end:
        rig.executor.spin_once(timeout_sec=0.01)
    first = [i for i, f in enumerate(futures) if f.done()]
    assert len(first) == 1, "exactly one answer comes first: the busy one, while the other request is planned"
    busy = futures[first[0]].result()
    assert not busy.success and busy.message.startswith("busy: planning 6d1 since"), busy.message
    assert len(busy.plan.time_from_start) == 0
    ok = futures[1 - first[0]]
    rig.spin_until(ok)
    assert ok.result().success, ok.result().message


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"motion": "no_such_motion"}, "motion"),
        ({"motion": "", "path_yaml": ""}, "motion"),
        ({"motion": "", "path_yaml": "name: [unclosed"}, "path_yaml"),
        ({"motion": "", "path_yaml": "name: x\ndegree: 4\n"}, "position_control_points"),
        ({"motion": "6d1", "fp_mode": "sometimes"}, "fp_mode"),
        ({"motion": "6d1", "friction_model": "coulomb"}, "friction_model"),
        ({"motion": "6d1", "intervals": -3}, "intervals"),
        ({"motion": "6d1", "intervals": 100000}, "intervals"),
        ({"motion": "6d1", "k1": math.nan}, "k1"),
        ({"motion": "6d1", "start_delay": math.inf}, "start_delay"),
    ],
)
def test_bad_request_gets_a_one_line_error_naming_the_field(rig, fields, field):
    resp = rig.call(**fields)
    assert not resp.success
    assert resp.message.startswith(f"{field}:"), resp.message
    assert "\n" not in resp.message
    assert len(resp.plan.time_from_start) == 0


def _scene_text(mass: float) -> str:
    text = config_path("scene.yaml").read_text(encoding="utf-8")
    head, sep, rest = text.partition("mass:")
    assert sep, "the shipped scene has a box mass"
    return f"{head}mass: {mass}  #{rest.split(chr(10), 1)[0]}\n{rest.split(chr(10), 1)[1]}"


def test_replan_from_the_last_published_plan_with_an_inline_scene(rig):
    fresh = rig.call(motion="6d1", intervals=N, start_delay=3.2)
    assert fresh.success, fresh.message
    old = msg_to_plan(fresh.plan)
    at = 0.4 * old.t_e
    resp = rig.call(motion="", replan_at=at, scene_yaml=_scene_text(0.85 * old.params.mass))
    assert resp.success, resp.message
    assert "\n" not in resp.message and resp.message.startswith("planned 6d1 from T =")
    new = msg_to_plan(resp.plan)
    assert new.params.mass == pytest.approx(0.85 * old.params.mass)
    stamp = lambda m: m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec  # noqa: E731
    assert stamp(resp.plan) - stamp(fresh.plan) == round(at * 1e9)
    x0 = start_at(old, at).x  # the running plan's exact state at T, rows s, f_p derivatives 0..2
    first = new.samples
    got = [[first.s[0], first.f_p[0]], [first.sd[0], first.fpd[0]], [first.sdd[0], first.fpdd[0]]]
    np.testing.assert_allclose(got, x0, rtol=0.0, atol=1e-9)
    assert new.extras["replanned_from"]["at"] == at and new.samples.s[-1] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(
    ("fields", "start"),
    [
        ({"replan_at": 1e6}, "replan_at:"),
        ({"replan_at": math.nan}, "replan_at:"),
        ({"replan_at": 0.5, "motion": "3d1"}, "motion:"),
        ({"replan_at": 0.5, "intervals": 8}, "intervals:"),
        ({"motion": "6d1", "scene_yaml": "box: [unclosed"}, "scene_yaml:"),
        ({"motion": "6d1", "scene_yaml": "box: {}"}, "scene_yaml:"),
        ({"replan_at": 1.0, "scene_yaml": _scene_text(3.0)}, "re-plan at T = 1.000 s"),
    ],
)
def test_bad_replan_gets_a_one_line_error(rig, fields, start):
    if rig.planner._last is None:
        assert rig.call(motion="6d1", intervals=N).success
    resp = rig.call(**{"motion": "", **fields})
    assert not resp.success
    assert resp.message.startswith(start), resp.message
    assert "\n" not in resp.message
