"""``dual-grasp replay``: a recorded bag republished into subscribers with the same counts, types, QoS and order."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from dual_grasp.recording.bag import BagWriter, QosProfile, qos_yaml

rclpy = pytest.importorskip("rclpy")
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import String  # noqa: E402

N = 200


def _bag(file: Path) -> None:
    w = BagWriter(file)
    w.add_topic("/latched", "std_msgs/msg/String", qos_yaml([QosProfile(depth=1, durability="transient_local")]))
    w.add_topic("/w", "geometry_msgs/msg/WrenchStamped", qos_yaml([QosProfile(depth=10)]))
    w.write("/latched", serialize_message(String(data="plan")), 1_000_000_000)
    m = WrenchStamped()
    for i in range(N):
        m.wrench.force.x = float(i)
        w.write("/w", serialize_message(m), 1_000_000_000 + (i + 1) * 2_000_000)
    w.close()


def test_replay_counts_types_qos_and_clock(tmp_path: Path) -> None:
    bag = tmp_path / "run.mcap"
    _bag(bag)
    rclpy.init()
    node = rclpy.create_node("replay_sink")
    got: dict[str, list] = {"/latched": [], "/w": [], "/clock": []}
    # a transient-local subscriber only matches a transient-local offer: the recorded QoS is replayed
    node.create_subscription(String, "/latched", got["/latched"].append,
                             QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    node.create_subscription(WrenchStamped, "/w", got["/w"].append, 1000)
    node.create_subscription(Clock, "/clock", got["/clock"].append, 1000)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    proc = subprocess.Popen([sys.executable, "-m", "dual_grasp.cli", "replay", str(bag), "--rate", "4", "--clock"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t_end = time.monotonic() + 30
        while proc.poll() is None and time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.01)
        for _ in range(50):
            ex.spin_once(timeout_sec=0.01)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.try_shutdown()
    assert proc.returncode == 0, err
    assert "/w: 200" in out
    assert [m.data for m in got["/latched"]] == ["plan"]
    assert [m.wrench.force.x for m in got["/w"]] == [float(i) for i in range(N)]
    stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in got["/clock"]]
    assert len(stamps) == N + 1 and stamps == sorted(stamps) and stamps[0] == 1_000_000_000


def test_replay_bad_input_exit_2(tmp_path: Path) -> None:
    bag = tmp_path / "run.mcap"
    _bag(bag)
    for args, field in ((["--rate", "0"], "--rate"), (["--topics", "/nope"], "/nope")):
        r = subprocess.run([sys.executable, "-m", "dual_grasp.cli", "replay", str(bag), *args],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and field in r.stderr and len(r.stderr.strip().splitlines()) == 1
