"""recorder_node: every topic with its exact count, rosbag2 layout, SIGINT/SIGTERM finalisation, SIGKILL recovery.

conftest.py confines DDS to loopback and picks a fresh domain before rclpy is imported.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from dual_grasp.recording.bag import BagWriter, is_finalised, iter_complete_records, parse_qos_yaml, recover

rclpy = pytest.importorskip("rclpy")
from dual_grasp_msgs.msg import GraspPlan  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from dual_grasp.nodes.recorder_node import RecorderNode, drain, make_executor  # noqa: E402

PLAN_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Publisher:
    """Publishes a latched plan (before the recorder exists), 500 Hz wrenches, 100 Hz joint states
    and, 0.5 s in, a topic that did not exist when the recorder started."""

    def __init__(self, node: rclpy.node.Node) -> None:
        self.node = node
        self.count = {"/dual_grasp/plan": 1, "/left/force_torque_sensor_broadcaster/wrench": 0,
                      "/left/joint_states": 0, "/late/chatter": 0}
        self.plan = node.create_publisher(GraspPlan, "/dual_grasp/plan", PLAN_QOS)
        self.plan.publish(GraspPlan(motion="3d1", t_e=1.5))
        self.wrench = node.create_publisher(WrenchStamped, "/left/force_torque_sensor_broadcaster/wrench", 10)
        self.joints = node.create_publisher(JointState, "/left/joint_states", 10)
        self.late = None
        self.t0 = time.monotonic()
        self.timers = [node.create_timer(0.002, self._wrench), node.create_timer(0.01, self._joints)]

    def _wrench(self) -> None:
        if self.wrench.get_subscription_count() == 0:
            return  # the recorder has not subscribed yet: nothing is lost, nothing is sent
        m = WrenchStamped()
        m.header.stamp = self.node.get_clock().now().to_msg()
        m.wrench.force.z = -float(self.count["/left/force_torque_sensor_broadcaster/wrench"])
        self.wrench.publish(m)
        self.count["/left/force_torque_sensor_broadcaster/wrench"] += 1
        if self.late is None and time.monotonic() - self.t0 > 0.5:
            self.late = self.node.create_publisher(String, "/late/chatter", 10)

    def _joints(self) -> None:
        if self.joints.get_subscription_count():
            self.joints.publish(JointState(name=["a"], position=[1.0]))
            self.count["/left/joint_states"] += 1
        if self.late is not None and self.late.get_subscription_count():
            self.late.publish(String(data="hi"))
            self.count["/late/chatter"] += 1

    def stop(self) -> None:
        for t in self.timers:
            t.cancel()




def test_records_every_topic_exactly(ros, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    pub_node = rclpy.create_node("publisher")
    pub = Publisher(pub_node)
    rec = RecorderNode(parameter_overrides=[Parameter("output", value=str(out)),
                                            Parameter("exclude", value=["/rosout", "/parameter_events"])])
    ex = make_executor()
    ex.add_node(pub_node)
    ex.add_node(rec)
    wrench = "/left/force_torque_sensor_broadcaster/wrench"
    t_end = time.monotonic() + 60  # a deadline, not a measurement: publish until the counts are reached
    while (pub.count["/late/chatter"] < 10 or pub.count[wrench] < 300) and time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)
    pub.stop()
    drain(ex, rec)
    rec.destroy_node()  # finalises on node shutdown
    pub_node.destroy_node()

    assert pub.count["/late/chatter"] >= 10 and pub.count[wrench] >= 300, pub.count
    assert is_finalised(out)
    with AnyReader([out]) as reader:
        got = {c.topic: c.msgcount for c in reader.connections}
        assert got == pub.count
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types["/dual_grasp/plan"] == "dual_grasp_msgs/msg/GraspPlan"
        last: dict[str, int] = {}
        for conn, t, raw in reader.messages():
            assert t >= last.get(conn.topic, 0)  # monotone log times per topic
            last[conn.topic] = t
            msg = reader.deserialize(raw, conn.msgtype)  # every schema parses and decodes
            if conn.topic == "/dual_grasp/plan":
                assert msg.motion == "3d1" and msg.t_e == 1.5
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        assert qos["/dual_grasp/plan"][0].durability.name == "TRANSIENT_LOCAL"

    with open(out, "rb") as fh:
        r = make_reader(fh)
        summary = r.get_summary()
        header = r.get_header()
        assert header.profile == "ros2"
        assert summary.statistics.message_count == sum(pub.count.values())
        assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
        for ch in summary.channels.values():
            schema = summary.schemas[ch.schema_id]
            assert ch.message_encoding == "cdr" and schema.encoding == "ros2msg"
            assert parse_qos_yaml(ch.metadata["offered_qos_profiles"])
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        wrench_schema = next(s for s in summary.schemas.values() if s.name == "geometry_msgs/msg/WrenchStamped")
        assert "\nMSG: std_msgs/Header\n" in wrench_schema.data.decode()
        meta = {m.name: m.metadata for m in r.iter_metadata()}
        bag = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
        assert bag["storage_identifier"] == "mcap" and bag["version"] == 9
        assert {t["topic_metadata"]["name"]: t["message_count"] for t in bag["topics_with_message_count"]} == pub.count
        # publish_time = the header stamp (set just before publishing) for stamped messages, received after it
        # (the latency is measured by benchmarks/timing_bench.py)
        for _, _ch, m in r.iter_messages(topics=[wrench]):
            stamp = deserialize_message(m.data, WrenchStamped).header.stamp
            assert m.publish_time == stamp.sec * 1_000_000_000 + stamp.nanosec
            assert m.log_time > m.publish_time


def test_bag_writer_round_trip_without_ros_graph(tmp_path: Path) -> None:
    """The pure writer: counts, QoS parse-back, and recover() of a truncated copy."""
    out = tmp_path / "w.mcap"
    w = BagWriter(out, chunk_size=2000, flush_period=1e9)
    w.add_topic("/p", "geometry_msgs/msg/PoseStamped")
    m = PoseStamped()
    for i in range(200):
        m.pose.position.x = float(i)
        w.write("/p", serialize_message(m), 1_000 + i)
    assert w.close() == {"/p": 200}
    data = out.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    assert not is_finalised(cut)
    fixed = tmp_path / "fixed.mcap"
    n = recover(cut, fixed)["/p"]
    assert 0 < n < 200
    with AnyReader([fixed]) as reader:
        xs = [reader.deserialize(raw, c.msgtype).pose.position.x for c, _, raw in reader.messages()]
    assert xs == [float(i) for i in range(n)]  # a prefix, nothing invented


def _spawn_recorder(out: Path) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("recorder_node")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "dual_grasp.nodes.recorder_node"]
    return subprocess.Popen([*cmd, "--ros-args", "-p", f"output:={out}", "-p", "discovery_period:=0.05"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _publish_until(node, pub, proc: subprocess.Popen, n: int) -> int:
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    sent = 0
    t_end = time.monotonic() + 20
    while sent < n and time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.002)
        if pub.get_subscription_count():
            m = WrenchStamped()
            m.wrench.force.x = float(sent)
            pub.publish(m)
            sent += 1
        assert proc.poll() is None
    return sent


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_finalises_file(ros, tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "sig.mcap"
    proc = _spawn_recorder(out)
    node = rclpy.create_node("sig_publisher")
    pub = node.create_publisher(WrenchStamped, "/w", 100)
    try:
        sent = _publish_until(node, pub, proc, 400)
        time.sleep(0.3)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
    assert proc.returncode == 0, err
    assert "/w: 400" in err
    assert sent == 400 and is_finalised(out)
    with AnyReader([out]) as reader:
        assert {c.topic: c.msgcount for c in reader.connections}["/w"] == 400


def test_sigkill_readable_to_last_chunk(ros, tmp_path: Path) -> None:
    """After SIGKILL, iter_complete_records/recover give every message of the closed chunks.

    The writer closes a chunk at least every 0.5 s, so messages older than that survive.
    """
    out = tmp_path / "kill.mcap"
    proc = _spawn_recorder(out)
    node = rclpy.create_node("kill_publisher")
    pub = node.create_publisher(WrenchStamped, "/w", 100)
    try:
        sent = _publish_until(node, pub, proc, 300)
        time.sleep(1.2)  # > flush_period: the 300 messages are in a closed chunk
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
    assert sent == 300 and not is_finalised(out)
    n = sum(1 for rec in iter_complete_records(out) if type(rec).__name__ == "Message")
    assert n >= 300  # /w plus whatever /rosout carried
    fixed = tmp_path / "fixed.mcap"
    counts = recover(out, fixed)
    assert counts["/w"] == 300
    with AnyReader([fixed]) as reader:
        xs = [reader.deserialize(raw, c.msgtype).wrench.force.x for c, _, raw in reader.messages() if c.topic == "/w"]
    assert xs == [float(i) for i in range(300)]


def test_bad_parameter_exits_2(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("recorder_node")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "dual_grasp.nodes.recorder_node"]
    r = subprocess.run([*cmd, "--ros-args", "-p", f"output:={tmp_path / 'x.mcap'}", "-p", "discovery_period:=0.0"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert "discovery_period" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert os.path.exists(tmp_path / "x.mcap") is False
