"""The demo's params.yaml: the two controllers are distinct nodes (``admittance_left``/``admittance_right``)
and each takes its own section, side included, from the one file."""

from __future__ import annotations

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
from dual_grasp.app.demo import DemoOptions, write_params  # noqa: E402
from dual_grasp.nodes.admittance_node import AdmittanceNode  # noqa: E402


def test_each_controller_reads_its_own_section(tmp_path):
    f = write_params(DemoOptions(out=tmp_path), tmp_path / "run.mcap", 3.2)
    sections = yaml.safe_load(f.read_text(encoding="utf-8"))
    assert "admittance_node" not in sections
    rclpy.init(args=["--ros-args", "--params-file", str(f)])
    try:
        nodes = [AdmittanceNode(name=f"admittance_{s}") for s in ("left", "right")]
        assert [(n.get_name(), n.side, n.get_parameter("trigger").value) for n in nodes] == [
            ("admittance_left", "left", "joint_states"), ("admittance_right", "right", "joint_states")]
        for n in nodes:
            n.destroy_node()
    finally:
        rclpy.try_shutdown()
