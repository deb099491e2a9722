"""Closed loop over ROS topics in lockstep: fake_hardware_node + two admittance_nodes in one
EventsExecutor hold a squeezed box at the planned force after the support is removed."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("dual_grasp_msgs")

from builtin_interfaces.msg import Time  # noqa: E402
from dual_grasp_msgs.msg import AdmittanceState, GraspPlan  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from dual_grasp.app.closed_loop import hold_plan  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.nodes.admittance_node import AdmittanceNode  # noqa: E402
from dual_grasp.nodes.convert import plan_to_msg  # noqa: E402
from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode  # noqa: E402
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC  # noqa: E402
from dual_grasp.resources import config_path  # noqa: E402

T_START = 1.2  # s of sim time at which s = 0 (support removed)


def test_lockstep_nodes_hold_the_box(tmp_path):
    gains = yaml.safe_load(config_path("admittance.yaml").read_text())
    gains.update(presqueeze_time=T_START, squeeze_ramp_time=0.8)
    gains_file = tmp_path / "gains.yaml"
    gains_file.write_text(yaml.safe_dump(gains))
    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)
    rclpy.init()
    try:
        # lockstep: the simulator waits for the controllers, so no silence watchdog
        ctrls = [AdmittanceNode([Parameter("side", value=side), Parameter("trigger", value="joint_states"),
                                 Parameter("watchdog", value=False), Parameter("use_sim_time", value=True),
                                 Parameter("gains_file", value=str(gains_file))], name=f"admittance_{side}")
                 for side in ("left", "right")]
        hw = FakeHardwareNode([Parameter("mode", value="lockstep")])
        probe = Node("lockstep_probe")
        states: dict[str, AdmittanceState] = {}
        for side in ("left", "right"):
            probe.create_subscription(AdmittanceState, f"/{side}/admittance/state",
                                      lambda m, s=side: states.__setitem__(s, m), 10)
        pub = probe.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        ex = EventsExecutor()
        for n in [*ctrls, hw, probe]:
            ex.add_node(n)
        pub.publish(plan_to_msg(plan, Time(sec=int(T_START), nanosec=int(round(T_START % 1 * 1e9)))))
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and (hw.sim is None or hw.sim.t < T_START + 0.6):
            ex.spin_once(timeout_sec=0.05)
        assert hw.sim is not None and hw.sim.t >= T_START + 0.6, "lockstep did not advance"
        assert not hw.sim.supported
        for side in ("left", "right"):
            st = states[side]
            assert st.state_name == "HOLDING", st.reason
            assert st.f_p_estimated == pytest.approx(30.0, rel=0.03)
            mm, rad = hw.sim.slip(side)
            assert mm < 1.0 and np.degrees(rad) < 1.0
        ex.shutdown()
        for n in [*ctrls, hw, probe]:
            n.destroy_node()
    finally:
        rclpy.try_shutdown()
