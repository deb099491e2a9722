"""Robustness rows 1, 4, 5, 8, 10 and 12 through the nodes (docs/robustness.md).

Real planner_node / admittance_node objects and client/probe nodes in one executor, talking
over DDS on loopback: PlanGrasp answers to bad, oversized and failing requests; 20 concurrent
calls; malformed and good GraspPlans and dead or NaN sensor streams fed to an admittance_node.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import yaml
from builtin_interfaces.msg import Time
from dual_grasp_msgs.msg import AdmittanceState, GraspPlan
from dual_grasp_msgs.srv import PlanGrasp
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.control import State
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.nodes.admittance_node import AdmittanceNode
from dual_grasp.nodes.convert import joint_names, plan_to_msg
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC
from dual_grasp.nodes.interfaces import PLAN_SERVICE as SERVICE
from dual_grasp.nodes.planner_node import MAX_CONTROL_POINTS, MAX_PATH_YAML, PlannerNode
from dual_grasp.resources import config_path

N = 8  # shooting intervals: small problems, ~0.5 s solves
TIMEOUT = 120.0




def _spin_until(executor, done: Callable[[], bool], timeout: float = TIMEOUT) -> None:
    end = time.monotonic() + timeout
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    assert done(), "timed out"


class PlannerRig:
    """planner_node (with parameter overrides) + a client node with ``clients`` PlanGrasp clients."""

    def __init__(self, params: list[Parameter] | None = None, clients: int = 1) -> None:
        self.planner = PlannerNode(params)
        self.node = Node("robustness_client")
        self.clients = [self.node.create_client(PlanGrasp, SERVICE) for _ in range(clients)]
        self.plans: list[GraspPlan] = []
        self.node.create_subscription(GraspPlan, PLAN_TOPIC, self.plans.append, PLAN_QOS)
        self.executor = MultiThreadedExecutor(num_threads=3)
        self.executor.add_node(self.planner)
        self.executor.add_node(self.node)
        assert all(c.wait_for_service(timeout_sec=10.0) for c in self.clients)
        end = time.monotonic() + 1.0  # the service being listed is not every reply writer matched (Fast DDS)
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, **fields: object) -> PlanGrasp.Response:
        future = self.clients[0].call_async(PlanGrasp.Request(**fields))
        _spin_until(self.executor, future.done)
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.planner.destroy_node()
        self.node.destroy_node()


@pytest.fixture()
def planner(ros) -> Iterator[PlannerRig]:
    rig = PlannerRig()
    yield rig
    rig.close()


def _path_yaml(**changes: object) -> str:
    d = yaml.safe_load(config_path("paths", "3d1.yaml").read_text(encoding="utf-8"))
    d.update(changes)
    return yaml.safe_dump({k: v for k, v in d.items() if v is not None})


BAD_INLINE = {
    "missing key": (_path_yaml(degree=None), "degree: missing key in path_yaml; add it"),
    "NaN": (_path_yaml(position_control_points=[[math.nan, 0, 0]] * 8), "position_control_points[0]: must be finite"),
    "unequal counts": (_path_yaml(angle_control_points=[[0, 0, 0]] * 7),
                       "angle_control_points: path_yaml: has 7 points"),
    "unknown key": (_path_yaml(speed=3), "speed: unknown key in path_yaml"),
    "python tag (row 12)": ("!!python/object/apply:os.system ['true']", "path_yaml: not valid YAML"),
}


@pytest.mark.parametrize("case", list(BAD_INLINE))
def test_row1_bad_inline_path_yaml_is_answered_success_false(planner, case):
    text, start = BAD_INLINE[case]
    resp = planner.call(motion="", path_yaml=text, intervals=N)
    assert not resp.success and resp.message.startswith(start), resp.message
    assert "\n" not in resp.message and len(resp.plan.time_from_start) == 0


def test_row4_solver_failure_is_answered_and_nothing_is_published(ros):
    rig = PlannerRig([Parameter("max_iter", value=2)])
    try:
        resp = rig.call(motion="3d1", intervals=N, publish=True)
        assert not resp.success
        assert resp.message.startswith("solver status Maximum_Iterations_Exceeded: IPOPT did not converge")
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rig.executor.spin_once(timeout_sec=0.05)
        assert rig.plans == [], "a failed solve must publish nothing on /dual_grasp/plan"
    finally:
        rig.close()


def test_row10_twenty_concurrent_calls_are_each_answered(ros):
    """20 calls sent at once: the node plans one at a time and answers every call that arrives meanwhile
    "busy" at once; the 20 requests arrive within milliseconds, the solve takes ~0.5 s, so exactly one is
    planned and 19 are busy."""
    rig = PlannerRig(clients=20)
    try:
        futures = [c.call_async(PlanGrasp.Request(motion="3d1", intervals=N, publish=False)) for c in rig.clients]
        _spin_until(rig.executor, lambda: all(f.done() for f in futures))
        answers = [f.result() for f in futures]
        planned = [a for a in answers if a.success]
        busy = [a for a in answers if not a.success]
        assert (len(planned), len(busy)) == (1, 19), [a.message for a in answers]
        assert all(a.message.startswith("busy: planning 3d1 since") for a in busy), [a.message for a in busy]
        assert all(len(a.plan.time_from_start) > 0 for a in planned)
        again = rig.call(motion="3d1", intervals=N, publish=False)
        assert again.success, "the node keeps serving after the burst"
    finally:
        rig.close()


def test_row12_request_sizes_are_bounded(planner):
    big = "# padding\n" * (MAX_PATH_YAML // 10 + 1) + _path_yaml()
    resp = planner.call(motion="", path_yaml=big)
    assert not resp.success and resp.message.startswith("path_yaml: is ")
    assert f"more than {MAX_PATH_YAML}" in resp.message
    n = MAX_CONTROL_POINTS + 1
    many = _path_yaml(position_control_points=[[0.6, 0.0, 0.4 + 1e-4 * i] for i in range(n)],
                      angle_control_points=[[0.0, 0.0, 0.0]] * n)
    resp = planner.call(motion="", path_yaml=many)
    assert not resp.success and resp.message.startswith(f"path_yaml: has {n} control points"), resp.message
    resp = planner.call(motion="3d1", intervals=1_000_000)
    assert not resp.success and resp.message.startswith("intervals: must be an integer in [4, 1000]")


# ------------------------------------------------------------------------------ admittance_node
PRESQUEEZE = 0.5  # s
T_PLAN = 10.0  # s, stamp (s = 0) of the good plan


def _gains_file(tmp_path, **changes: float) -> str:
    gains = yaml.safe_load(config_path("admittance.yaml").read_text(encoding="utf-8"))
    gains.update(presqueeze_time=PRESQUEEZE, squeeze_ramp_time=0.3, **changes)
    f = tmp_path / "gains.yaml"
    f.write_text(yaml.safe_dump(gains), encoding="utf-8")
    return str(f)


def _stamp(t: float) -> Time:
    return Time(sec=int(t), nanosec=int(round((t % 1.0) * 1e9)))


class ControllerRig:
    """One admittance_node (left) and a probe publishing plans, joint states and both wrenches."""

    def __init__(self, params: list[Parameter]) -> None:
        # a state message per step: each step is checked; one controller alone: no partner to supervise
        self.ctrl = AdmittanceNode([Parameter("side", value="left"), Parameter("state_decimation", value=1),
                                    Parameter("supervise", value=False), *params], name="admittance_left")
        self.probe = Node("robustness_probe")
        self.states: list[AdmittanceState] = []
        self.probe.create_subscription(AdmittanceState, "/left/admittance/state", self.states.append, 10)
        self.pub_plan = self.probe.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        self.pub_js = self.probe.create_publisher(JointState, "/left/joint_states", qos_profile_sensor_data)
        self.pub_w = {s: self.probe.create_publisher(WrenchStamped, f"/{s}/force_torque_sensor_broadcaster/wrench",
                                                     qos_profile_sensor_data) for s in SIDES}
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.ctrl)
        self.executor.add_node(self.probe)
        _spin_until(self.executor, lambda: self.pub_js.get_subscription_count() > 0
                    and all(p.get_subscription_count() > 0 for p in self.pub_w.values()), 10.0)

    def publish_plan(self, msg: GraspPlan) -> None:
        self.pub_plan.publish(msg)
        end = time.monotonic() + 0.3  # let the node take (or reject) it
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def inputs(self, t: float, q: np.ndarray, wrench_left: np.ndarray | None = None) -> None:
        """Joint state q and both F/T readings at t: palms pressed with 30 N unless ``wrench_left`` is given."""
        sent = time.monotonic()
        for side in SIDES:
            w = WrenchStamped()
            w.header.stamp = _stamp(t)
            w.header.frame_id = f"{side}_tool0_controller"  # what a UR driver >= 3.8.0 publishes
            w.wrench.force.z = -30.0
            if side == "left" and wrench_left is not None:
                w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = map(float, wrench_left[:3])
            self.pub_w[side].publish(w)
        # the controller steps on the joint state with the newest wrenches: let this step's arrive first (topics
        # are not ordered against each other)
        _spin_until(self.executor, lambda: min(self.ctrl._rx[f"{s} wrench"] for s in SIDES) >= sent, 10.0)
        js = JointState(name=joint_names("left"), position=[float(x) for x in q])
        js.header.stamp = _stamp(t)
        self.pub_js.publish(js)

    def start(self, msg: GraspPlan, q: np.ndarray) -> None:
        """Publish a plan and take it at a reading just before its pre-squeeze (a plan that leaves less than the
        pre-squeeze time is refused)."""
        self.publish_plan(msg)
        t_take = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec - PRESQUEEZE - 0.01
        assert self.step(t_take, q).state == State.IDLE

    def step(self, t: float, q: np.ndarray, wrench_left: np.ndarray | None = None) -> AdmittanceState:
        """Lockstep: one controller step at time t; returns the state it published."""
        count = len(self.states)
        self.inputs(t, q, wrench_left)
        _spin_until(self.executor, lambda: len(self.states) > count, 10.0)
        return self.states[-1]

    def close(self) -> None:
        self.ctrl.destroy_node()
        self.probe.destroy_node()


@pytest.fixture(scope="module")
def good_plan():
    return hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.5)


@pytest.fixture()
def lockstep(ros, tmp_path) -> Iterator[ControllerRig]:
    rig = ControllerRig([Parameter("trigger", value="joint_states"), Parameter("watchdog", value=False),
                         Parameter("gains_file", value=_gains_file(tmp_path))])
    yield rig
    rig.close()


def _malformed(msg: GraspPlan, how: str) -> GraspPlan:
    msg.f_p = [40.0] * len(msg.f_p)  # the bad plan would also squeeze harder
    if how == "different lengths":
        msg.s = list(msg.s)[:-1]
    elif how == "non-monotone time":
        t = list(msg.time_from_start)
        t[3], t[4] = t[4], t[3]
        msg.time_from_start = t
    else:
        sd = list(msg.sd)
        sd[5] = math.nan
        msg.sd = sd
    return msg


MALFORMED = {"different lengths": "s: has", "non-monotone time": "time_from_start: time must be strictly increasing",
             "NaN": "sd: contains NaN"}


@pytest.mark.parametrize("how", list(MALFORMED))
def test_row8_malformed_plan_is_rejected_and_the_previous_one_kept(lockstep, good_plan, how, capfd):
    q0 = good_plan.samples.q_left[0]
    lockstep.start(plan_to_msg(good_plan, _stamp(T_PLAN)), q0)
    st = lockstep.step(T_PLAN + 0.1, q0)
    assert st.state == State.EXECUTING and st.f_p_desired == pytest.approx(30.0)
    capfd.readouterr()
    lockstep.publish_plan(_malformed(plan_to_msg(good_plan, _stamp(T_PLAN + 20.0)), how))
    err = capfd.readouterr().err
    assert "plan rejected, previous plan kept: " + MALFORMED[how] in err, err
    st = lockstep.step(T_PLAN + 0.2, q0)
    assert st.state == State.EXECUTING and st.f_p_desired == pytest.approx(30.0), "the good plan still runs"
    lockstep.step(T_PLAN + 0.6, q0)
    assert lockstep.step(T_PLAN + 0.602, q0).state == State.HOLDING, "and finishes"


def test_row5_nan_wrench_through_the_node_halts_and_holds(lockstep, good_plan):
    q0 = good_plan.samples.q_left[0]
    lockstep.start(plan_to_msg(good_plan, _stamp(T_PLAN)), q0)
    assert lockstep.step(T_PLAN + 0.1, q0).state == State.EXECUTING
    st = lockstep.step(T_PLAN + 0.102, q0, np.full(6, math.nan))
    assert st.state == State.STOPPING and st.reason == "halt: NaN or inf in the left wrench"
    assert list(st.commanded_qd) == [0.0] * 6, "blind: the plan's joint velocities (a plan at rest: zero)"
    st = lockstep.step(T_PLAN + 0.104, q0)
    assert st.state == State.STOPPING and st.f_p_desired > 0, "good data again: the halt closes the loop"
    st = lockstep.step(T_PLAN + 0.45, q0)
    assert st.state == State.HOLDING and "squeeze kept" in st.reason, "at rest, holding the box"
    lockstep.publish_plan(plan_to_msg(good_plan, _stamp(T_PLAN + 1.0)))
    assert lockstep.step(T_PLAN + 0.47, q0).state == State.IDLE, "a new plan in time re-arms"
    assert lockstep.step(T_PLAN + 0.9, q0).state == State.PRESQUEEZE


def test_row5_dead_sensor_stream_through_the_node_aborts(ros, tmp_path, good_plan):
    rig = ControllerRig([Parameter("rate", value=100.0), Parameter("gains_file", value=_gains_file(tmp_path))])
    try:
        rig.inputs(0.0, good_plan.samples.q_left[0])  # one reading of each stream, then they stop
        _spin_until(rig.executor, lambda: rig.states and rig.states[-1].reason == "no plan", 10.0)
        now = rig.ctrl.get_clock().now().nanoseconds * 1e-9
        rig.publish_plan(plan_to_msg(good_plan, _stamp(now + PRESQUEEZE + 0.05)))  # pre-squeeze is due at once
        _spin_until(rig.executor, lambda: rig.states[-1].state == State.ABORTED, 10.0)
        st = rig.states[-1]
        assert st.reason.startswith("joint state is ") and st.reason.endswith(
            " ms old (limit 20 ms), for more than 0.3 s in the pre-squeeze"), st.reason  # paused for halt_time first
        assert any(m.state == State.PRESQUEEZE and m.reason.startswith("pre-squeeze paused: joint state is ")
                   for m in rig.states)
        assert list(st.commanded_qd) == [0.0] * 6
    finally:
        rig.close()


def test_row5_silence_watchdog_halts_a_joint_state_triggered_controller_and_holds(ros, tmp_path, good_plan):
    """trigger joint_states (the hardware cycle drives the steps): when the readings stop, no step comes
    to notice it; the watchdog does, names the silent stream, halts and, at rest, commands zero velocity."""
    # stale_timeout 200 ms: the feeding loop below must stay inside it on a loaded machine too
    rig = ControllerRig([Parameter("trigger", value="joint_states"),
                         Parameter("gains_file", value=_gains_file(tmp_path, stale_timeout=0.2))])
    commands: list[list[float]] = []
    rig.probe.create_subscription(Float64MultiArray, "/left/forward_velocity_controller/commands",
                                  lambda m: commands.append(list(m.data)), 10)
    try:
        q0 = good_plan.samples.q_left[0]
        rig.start(plan_to_msg(good_plan, _stamp(T_PLAN)), q0)
        t = T_PLAN + 0.1
        for _ in range(20):  # 500 Hz readings, each answered: EXECUTING
            count = len(rig.states)
            rig.inputs(t, q0)
            _spin_until(rig.executor, lambda n=count: len(rig.states) > n, 10.0)
            assert rig.states[-1].state == State.EXECUTING
            t += 0.002
            end = time.monotonic() + 0.002
            while time.monotonic() < end:
                rig.executor.spin_once(timeout_sec=0.001)
        assert any(any(c) for c in commands), "the controller moved the arm while fed"
        # this process descheduled for 0.5 s (as by a SIGSTOP), its readings 0.3 s old when it runs again: the first
        # tick after the stall does not judge, and the next counts the silence from then, not from the readings
        node, now = rig.ctrl, time.monotonic()
        node._t_watch, node._rx = now - 0.5, dict.fromkeys(node._rx, now - 0.3)
        node._on_watchdog()
        node._on_watchdog()
        assert rig.ctrl.ctrl.state == State.EXECUTING, "its own stall is not the streams' silence"
        # moving: the fail-safe halt, blind; then at rest with the box held, zero velocity until the readings return
        _spin_until(rig.executor, lambda: rig.states[-1].reason.startswith("holding blind: "), 10.0)
        assert any(m.reason.startswith("halt: ") for m in rig.states), "the halt came first"
        st = rig.states[-1]
        assert st.state == State.HOLDING
        silent = re.fullmatch(r"holding blind: (joint state|left wrench|right wrench) silent for ([0-9.]+) ms "
                              r"\(limit 200 ms\); zero velocity until the inputs return", st.reason)
        assert silent, st.reason  # the stream that went quiet first is named (here the first one sent each cycle)
        assert float(silent[2]) > 200.0, "fires only past the limit (how soon: benchmarks/timing_bench.py)"
        assert list(st.commanded_qd) == [0.0] * 6
        _spin_until(rig.executor, lambda: commands and commands[-1] == [0.0] * 6, 10.0)
    finally:
        rig.close()
