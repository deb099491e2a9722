"""fake_hardware_node in realtime mode paces its steps in the executor's thread (FakeHardwareNode.spin)
and publishes from there, stamped on the system clock; pause_at stops the stepping at a stamp (what
the demo waits on)."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("dual_grasp_msgs")

from builtin_interfaces.msg import Time  # noqa: E402
from dual_grasp_msgs.msg import GraspPlan  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from dual_grasp.app.closed_loop import hold_plan  # noqa: E402
from dual_grasp.errors import ConfigError  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.nodes.convert import plan_to_msg  # noqa: E402
from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode  # noqa: E402
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC  # noqa: E402


def _cpu_dma_latency() -> int | None:
    """The kernel's effective CPU latency request (µs), None where it cannot be read."""
    try:
        with open("/dev/cpu_dma_latency", "rb") as f:
            return struct.unpack("i", f.read(4))[0]
    except OSError:
        return None


@pytest.mark.parametrize(("name", "value"), [("spin_wait", 0.01), ("realtime_priority", 120),
                                             ("cpu_dma_latency", -5)])
def test_bad_realtime_parameters_name_the_field(ros, name, value):
    with pytest.raises(ConfigError, match=f"^{name}: must be"):
        FakeHardwareNode([Parameter("mode", value="realtime"), Parameter(name, value=value)])


def test_a_parameter_of_the_wrong_type_is_one_line_and_exit_2():
    exe = Path(sys.executable).with_name("fake_hardware_node")
    proc = subprocess.run([str(exe), "--ros-args", "-p", "mode:=realtime", "-p", "cpu_dma_latency:=1.5"],
                          capture_output=True, text=True, timeout=60, env=os.environ.copy())
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, lines
    assert "cpu_dma_latency" in lines[0] and "must be an integer (>= -1 µs), got 1.5" in lines[0], lines


def _rig(mode: str):
    hw = FakeHardwareNode([Parameter("mode", value=mode), Parameter("fidelity", value="ideal")])  # stamps = sim time
    probe = Node("realtime_probe")
    stamps: list[float] = []
    probe.create_subscription(JointState, "/left/joint_states",
                              lambda m: stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec),
                              qos_profile_sensor_data)
    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)
    probe.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS).publish(plan_to_msg(plan, Time(sec=1)))
    ex = EventsExecutor()
    for n in (hw, probe):
        ex.add_node(n)
    return hw, probe, ex, stamps


def test_realtime_paces_its_steps_in_spin_and_reports_its_periods(ros):
    hw, probe, ex, stamps = _rig("realtime")
    deadline = time.monotonic() + 30.0
    t0 = None

    latency: list[int] = []

    def enough() -> bool:
        nonlocal t0
        if hw.sim is not None and t0 is None:
            t0 = time.monotonic()
            latency.append(_cpu_dma_latency())
        return len(stamps) >= 100 or time.monotonic() > deadline

    hw.spin(ex, until=enough)  # the probe's subscription is served while the node waits
    wall = time.monotonic() - t0
    assert len(stamps) >= 100, "no joint states from the realtime loop"
    assert np.all(np.diff(stamps) > 0) and hw.sim is not None and hw.steps >= 100
    steps = hw.steps
    s = hw.period_summary
    assert s.steps == steps - 1, "every step but the settling one is paced"
    assert s.rate > 0 and s.max_error >= s.p99_error >= 0.0
    assert hw.sim.t <= wall + 0.01, "sim time does not run ahead of the wall clock"
    periods = np.diff(stamps) / 0.002
    assert abs(stamps[-1] - time.time()) < 5.0 and np.allclose(periods, np.round(periods), atol=1e-3), \
        "stamps: the sim time counted from the system time at the scene's build"
    assert os.sched_getscheduler(0) == os.SCHED_OTHER, "the realtime priority ends with spin"
    if latency[0] is not None:  # the CPU latency request is held while stepping, and dropped after
        assert latency[0] == 0 and _cpu_dma_latency() != 0
    ex.spin_once(timeout_sec=0.05)
    assert hw.steps == steps, "no steps outside spin"
    for n in (hw, probe):
        n.destroy_node()


def test_pause_at_stops_lockstep_at_that_sim_time(ros):
    hw, probe, ex, stamps = _rig("lockstep")
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and hw.sim is None:
        ex.spin_once(timeout_sec=0.05)
    # no controllers here: answer the readings with zero commands by hand
    pubs = [probe.create_publisher(Float64MultiArray, f"/{s}/forward_velocity_controller/commands", 10)
            for s in ("left", "right")]
    done = hw.pause_at(0.02)
    while time.monotonic() < deadline and not done.done():
        for p in pubs:
            p.publish(Float64MultiArray(data=[0.0] * 6))
        ex.spin_once(timeout_sec=0.01)
    assert done.done() and hw.paused
    assert done.result() == pytest.approx(0.02, abs=1e-9) and hw.sim.t == done.result()
    steps = hw.steps
    for _ in range(20):
        for p in pubs:
            p.publish(Float64MultiArray(data=[0.0] * 6))
        ex.spin_once(timeout_sec=0.01)
    assert hw.steps == steps
    for n in (hw, probe):
        n.destroy_node()
