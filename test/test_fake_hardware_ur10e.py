"""fake_hardware_node on the ur10e profile, as the controllers see it through ROS: two drivers' stamps, the
driver's state topics and services with their names and types, faults, ground truth, one-line errors, and what it
offers before a plan (the scene at a shipped motion's start, rebuilt where a plan starts elsewhere; one driver down).

The model behind it (noise, bias, drift, command path, stops) is tested element by element in
test_sim_driver.py; here each element is checked where it reaches the graph.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from dual_grasp_msgs.msg import GraspPlan
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import Trigger

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.nodes.convert import plan_to_msg
from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode, start_posture
from dual_grasp.nodes.interfaces import (
    LATCHED_QOS,
    PLAN_QOS,
    PLAN_TOPIC,
    command_topic,
    driver_service,
    joint_states_topic,
    pad_pose_topic,
    program_running_topic,
    speed_scaling_topic,
    wrench_topic,
)


def _s(stamp: Time) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class Probe:
    """The fake hardware in lockstep and a probe that answers every reading with a command, like two controllers
    (each stepping on its own arm's joint state), recording what the graph carries."""

    def __init__(self, params: list[Parameter]) -> None:
        self.hw = FakeHardwareNode([Parameter("mode", value="lockstep"), *params])
        self.node = Node("ur10e_probe")
        self.js: dict[str, list[float]] = {s: [] for s in SIDES}
        self.w: dict[str, list[tuple[float, str, np.ndarray]]] = {s: [] for s in SIDES}
        self.running: dict[str, list[bool]] = {s: [] for s in SIDES}
        self.scaling: dict[str, list[float]] = {s: [] for s in SIDES}
        self.pads: dict[str, int] = {s: 0 for s in SIDES}
        self.qd = {s: [0.0] * 6 for s in SIDES}
        self.cmd = {s: self.node.create_publisher(Float64MultiArray, command_topic(s), 10) for s in SIDES}
        for s in SIDES:
            self.node.create_subscription(JointState, joint_states_topic(s), lambda m, s=s: self._on_js(s, m),
                                          qos_profile_sensor_data)
            self.node.create_subscription(WrenchStamped, wrench_topic(s), lambda m, s=s: self.w[s].append(
                (_s(m.header.stamp), m.header.frame_id, np.array([m.wrench.force.x, m.wrench.force.y,
                                                                 m.wrench.force.z]))), qos_profile_sensor_data)
            self.node.create_subscription(Bool, program_running_topic(s), lambda m, s=s: self.running[s].append(m.data),
                                          LATCHED_QOS)
            self.node.create_subscription(Float64, speed_scaling_topic(s), lambda m, s=s: self.scaling[s].append(
                m.data), 10)
            self.node.create_subscription(PoseStamped, pad_pose_topic(s), lambda m, s=s: self.pads.__setitem__(
                s, self.pads[s] + 1), 10)
        self.pub_plan = self.node.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.hw)
        self.ex.add_node(self.node)

    def _on_js(self, side: str, m: JointState) -> None:
        self.js[side].append(_s(m.header.stamp))
        self.cmd[side].publish(Float64MultiArray(data=self.qd[side]))

    def spin_until(self, done: Callable[[], bool], timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < end, "timed out"
            self.ex.spin_once(timeout_sec=0.05)

    def start(self) -> None:
        plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)
        self.pub_plan.publish(plan_to_msg(plan, Time(sec=1)))
        self.spin_until(lambda: self.hw.started)

    def call(self, side: str, name: str) -> Trigger.Response:
        client = self.node.create_client(Trigger, driver_service(side, name))
        assert client.wait_for_service(timeout_sec=10.0), name
        future = client.call_async(Trigger.Request())
        self.spin_until(future.done)
        self.node.destroy_client(client)
        return future.result()

    def close(self) -> None:
        self.ex.shutdown()
        self.hw.destroy_node()
        self.node.destroy_node()


@pytest.fixture()
def probe() -> Iterator[Probe]:
    rclpy.init()
    p = Probe([Parameter("seed", value=3)])
    try:
        yield p
    finally:
        p.close()
        rclpy.try_shutdown()


def test_two_drivers_stamp_apart_and_the_lockstep_keeps_their_stamps(probe: Probe) -> None:
    probe.start()
    probe.spin_until(lambda: min(len(v) for v in probe.js.values()) >= 200)
    n = min(len(v) for v in probe.js.values())
    left, right = np.array(probe.js["left"][:n]), np.array(probe.js["right"][:n])
    assert not np.intersect1d(left, right).size, "two drivers never share a stamp"
    offset = right - left
    assert np.all(offset > -1e-4) and np.all(offset < 2.1e-3), "the right arm runs 0-2 ms after the left one"
    periods = np.diff(left)
    assert np.all(np.abs(periods - 0.002) < 2.5e-4) and np.std(periods) > 1e-6, "500 Hz with jitter, not exact"
    for s in SIDES:
        w_stamps = {round(t, 9) for t, _, _ in probe.w[s]}
        gaps = [min((w - t for w in w_stamps if w >= t), default=np.inf) for t in probe.js[s][:50]]
        assert all(1e-5 <= g <= 5e-5 for g in gaps), "each wrench is stamped tens of µs after its joint state"
        assert {fid for _, fid, _ in probe.w[s]} == {f"{s}_tool0_controller"}, "frame_id as driver >= 3.8.0 sets it"
        assert probe.pads[s] > 0, "pad pose published (ground truth)"


def test_driver_state_and_services_answer_as_the_drivers_do(probe: Probe) -> None:
    """robot_program_running latched true; speed scaling 1.0; stop: program off, commands ignored, arm at rest;
    play: running again; zero_ftsensor: success and the reading at rest near zero."""
    probe.start()
    probe.spin_until(lambda: all(probe.running[s] and probe.scaling[s] for s in SIDES))
    assert all(probe.running[s][-1] is True and probe.scaling[s][-1] == 1.0 for s in SIDES)
    before = np.mean([w for _, _, w in probe.w["left"][-50:]], axis=0)
    resp = probe.call("left", "zero_ftsensor")
    assert resp.success and resp.message
    n0 = len(probe.w["left"])
    probe.spin_until(lambda: len(probe.w["left"]) >= n0 + 200)
    after = np.mean([w for _, _, w in probe.w["left"][-200:]], axis=0)
    assert np.linalg.norm(after) < 0.5 < np.linalg.norm(before), (before, after)  # bias gone, residual left
    probe.qd["left"] = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0]
    probe.spin_until(lambda: probe.hw.sim.readings().qd["left"][0] > 0.04)
    assert probe.call("left", "stop").success
    probe.spin_until(lambda: probe.running["left"][-1] is False)
    probe.spin_until(lambda: abs(probe.hw.sim.readings().qd["left"][0]) < 1e-3, timeout=30.0)
    q_stop = probe.hw.sim.readings().q["left"][0]
    n0 = len(probe.js["left"])
    probe.spin_until(lambda: len(probe.js["left"]) >= n0 + 100)
    # the 0.05 rad/s command would have moved the joint by 0.01 rad in these 0.2 s
    assert abs(probe.hw.sim.readings().q["left"][0] - q_stop) < 1e-3, "commands ignored while the program is off"
    assert probe.call("left", "play").success
    probe.spin_until(lambda: probe.running["left"][-1] is True)
    probe.spin_until(lambda: probe.hw.sim.readings().qd["left"][0] > 0.04)


def test_a_stall_fault_stops_one_arms_streams_and_the_lockstep_goes_on(tmp_path: Path) -> None:
    rclpy.init()
    p = Probe([Parameter("fault", value="stall:right@-0.9+100ms")])  # plan time: s = 0 at t = 1 s
    try:
        p.start()
        p.spin_until(lambda: len(p.js["left"]) >= 300)
        right = np.array(p.js["right"])
        gaps = np.diff(right)
        assert gaps.max() == pytest.approx(0.1, abs=0.006), "the right streams stopped for the stall's 100 ms"
        assert np.diff(p.js["left"]).max() < 0.003, "the left arm's went on"
    finally:
        p.close()
        rclpy.try_shutdown()


@pytest.mark.parametrize(("args", "expected"), [
    (["-p", "ft_noise_force:=-1.0"], "ft_noise_force: must be"),
    (["-p", "cmd_latency:=1.0"], "cmd_latency: must be 0 ... 0.5 s, got 1"),
    (["-p", "fidelity:=perfect"], "fidelity: must be 'ur10e' | 'ideal', got 'perfect'"),
    (["-p", "fault:=stall:left"], "fault: 'stall:left': "),
    (["-p", "fault:=crash:left@1"], "fault: 'crash:left@1': unknown kind 'crash'"),
    (["-p", "fault:=sign:middle"], "fault: 'sign:middle': "),
])
def test_a_bad_fidelity_parameter_or_fault_is_one_line_and_exit_2(args: list[str], expected: str) -> None:
    proc = subprocess.run([str(Path(sys.executable).parent / "fake_hardware_node"), "--ros-args", *args],
                          capture_output=True, text=True, timeout=60)
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and expected in lines[0], (proc.returncode, lines)


def test_the_support_keeps_the_box_when_the_controllers_never_squeeze(probe: Probe) -> None:
    """No squeeze (the probe commands zero velocity throughout): past the plan's s = 0 the support still holds
    the box where it was, instead of letting go on the clock and dropping it."""
    probe.start()
    z0 = probe.hw.sim.object_pose()[2, 3]
    probe.spin_until(lambda: probe.hw.sim.t > 1.5)  # the plan's stamp is t = 1 s
    assert probe.hw.sim.supported
    assert abs(probe.hw.sim.object_pose()[2, 3] - z0) < 1e-3


def test_before_a_plan_lockstep_stands_still_and_the_driver_answers(probe: Probe) -> None:
    """Lockstep before any plan: the scene stands at the start of the shipped 6d1, nothing is stepped or streamed (the
    lockstep clock starts with the plan), yet the program state is latched and the services answer."""
    probe.spin_until(lambda: all(probe.running[s] for s in SIDES))
    assert probe.call("left", "zero_ftsensor").success
    assert not probe.hw.started and probe.hw.steps == 0 and not any(probe.js.values()) and probe.hw.sim.t == 0.0
    box, q_left, q_right = start_posture(load_scene(), "6d1")
    r = probe.hw.sim.readings()
    assert np.allclose(r.q["left"], q_left) and np.allclose(r.q["right"], q_right)
    assert np.allclose(probe.hw.sim.object_pose(), box, atol=5e-5)  # the support weld sags 27 µm under the box


def test_a_plan_starting_elsewhere_moves_the_arms_there(probe: Probe) -> None:
    """Every shipped motion starts at r = (0.6, 0, 0.40) m, θ = 0; a hold 0.1 m higher rebuilds the scene there,
    and the clock runs on."""
    sim = probe.hw.sim
    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.5]), np.zeros(3), 30.0, duration=0.2)
    probe.pub_plan.publish(plan_to_msg(plan, Time(sec=1)))
    probe.spin_until(lambda: probe.hw.started)
    assert probe.hw.sim is not sim, "rebuilt at the plan's start"
    r = probe.hw.sim.readings()
    assert np.allclose(r.q["left"], plan.samples.q_left[0], atol=1e-4)
    assert np.allclose(r.q["right"], plan.samples.q_right[0], atol=1e-4)
    assert probe.hw.sim.object_pose()[2, 3] == pytest.approx(0.5, abs=1e-3)


def test_a_plan_that_starts_where_the_scene_stands_keeps_it() -> None:
    rclpy.init()
    p = Probe([Parameter("motion", value="3d1")])
    try:
        sim = p.hw.sim
        path = motion_path("3d1")
        plan = hold_plan(load_scene(), np.ravel(path.r(0.0)), np.ravel(path.theta(0.0)), 30.0, duration=0.2)
        p.pub_plan.publish(plan_to_msg(plan, Time(sec=1)))
        p.spin_until(lambda: p.hw.started)
        assert p.hw.sim is sim, "a plan that starts where the scene stands does not rebuild it"
    finally:
        p.close()
        rclpy.try_shutdown()


def test_one_driver_down_offers_only_the_other_arms_topics_and_services() -> None:
    rclpy.init()
    p = Probe([Parameter("drivers", value="left")])
    try:
        p.spin_until(lambda: joint_states_topic("left") in dict(p.node.get_topic_names_and_types()))
        p.start()
        p.spin_until(lambda: len(p.js["left"]) >= 50)
        names = {n for n, _ in p.node.get_topic_names_and_types()}
        services = {n for n, _ in p.node.get_service_names_and_types()}
        assert joint_states_topic("left") in names and driver_service("left", "stop") in services
        assert p.node.count_publishers(joint_states_topic("right")) == 0 and not p.js["right"]
        assert driver_service("right", "stop") not in services
    finally:
        p.close()
        rclpy.try_shutdown()
