"""admittance_node's exit paths that happen after its command publisher exists: zero velocity reaches the arm."""

from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from dual_grasp.errors import DualGraspError  # noqa: E402
from dual_grasp.nodes.admittance_node import AdmittanceNode  # noqa: E402


def test_a_rejected_gains_file_commands_zero_velocity_before_the_error(ros, tmp_path):
    bad = tmp_path / "gains.yaml"
    bad.write_text("translational: {M: [1, 2]}\n", encoding="utf-8")
    probe = Node("exit_probe")
    got: list[list[float]] = []
    probe.create_subscription(Float64MultiArray, "/left/forward_velocity_controller/commands",
                              lambda m: got.append(list(m.data)), 10)
    ex = SingleThreadedExecutor()
    ex.add_node(probe)
    with pytest.raises(DualGraspError, match="rotational: missing"):
        # the publisher exists before the file is read; the node waits for the subscription to match
        AdmittanceNode([Parameter("side", value="left"), Parameter("gains_file", value=str(bad))])
    end = time.monotonic() + 5.0
    while not got and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    probe.destroy_node()
    assert got and all(c == [0.0] * 6 for c in got)
