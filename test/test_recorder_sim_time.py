"""recorder_node under ``use_sim_time``: topic discovery runs on a steady wall-clock timer, so topics that
appear while ``/clock`` stands still (or before it starts) are found; log times stay in sim time."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.parameter import Parameter  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from dual_grasp.nodes.recorder_node import RecorderNode, drain, make_executor  # noqa: E402


def _spin(ex, seconds: float, until=lambda: False) -> None:
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end and not until():
        ex.spin_once(timeout_sec=0.02)


def test_discovery_goes_on_while_sim_time_stands_still(ros, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    rec = RecorderNode(parameter_overrides=[Parameter("output", value=str(out)), Parameter("use_sim_time", value=True),
                                            Parameter("topics", value=["/late", "/clock"])])
    node = rclpy.create_node("publisher")
    ex = make_executor()
    ex.add_node(rec)
    ex.add_node(node)
    _spin(ex, 0.3)
    late = node.create_publisher(String, "/late", 10)  # appears after the recorder's first look, no /clock yet
    _spin(ex, 5.0, until=late.get_subscription_count)
    assert late.get_subscription_count() == 1, "the recorder did not discover /late while /clock was silent"
    late.publish(String(data="at sim time 0"))
    _spin(ex, 5.0, until=lambda: rec.counts().get("/late") == 1)
    clock = node.create_publisher(Clock, "/clock", 10)
    _spin(ex, 5.0, until=clock.get_subscription_count)
    msg = Clock()
    msg.clock.sec = 7
    _spin(ex, 5.0, until=lambda: (clock.publish(msg), rec.get_clock().now().nanoseconds == 7_000_000_000)[1])
    late.publish(String(data="at sim time 7"))
    drain(ex, rec)
    rec.destroy_node()
    node.destroy_node()
    with AnyReader([out]) as reader:
        times = {reader.deserialize(raw, c.msgtype).data: t for c, t, raw in reader.messages() if c.topic == "/late"}
    assert times == {"at sim time 0": 0, "at sim time 7": 7_000_000_000}
