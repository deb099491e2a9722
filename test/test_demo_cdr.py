"""The fast CDR codecs of the 500 Hz topics agree with rclpy's own (de)serialization."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, MultiArrayDimension  # noqa: E402

from dual_grasp.nodes import cdr  # noqa: E402

W = (1.0, -2.5, 3.0, 4e-3, 5.0, -6.0)


@pytest.mark.parametrize("frame", ["", "w", "world", "left_palm", "abcdefg"])
def test_wrench_stamped_both_ways(frame):
    m = WrenchStamped()
    m.header.stamp = Time(sec=3, nanosec=5)
    m.header.frame_id = frame
    f, t = m.wrench.force, m.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = W
    assert deserialize_message(cdr.WrenchStampedCodec(frame).encode(3, 5, W), WrenchStamped) == m
    assert cdr.decode_wrench_stamped(serialize_message(m)) == (3_000_000_005, W)


def test_joint_state_both_ways():
    names = [f"left_j{i}" for i in range(6)]
    js = JointState(name=names, position=[0.1 * i for i in range(6)], velocity=[-0.2 * i for i in range(6)])
    js.header.stamp = Time(sec=1, nanosec=2)
    assert deserialize_message(cdr.JointStateCodec(names).encode(1, 2, js.position, js.velocity), JointState) == js
    other = JointState(name=["a", "bb", "ccc"], position=[1.0, 2.0, 3.0], effort=[1.0])
    other.header.frame_id = "abc"
    other.header.stamp = Time(sec=9, nanosec=1)
    assert cdr.decode_joint_state(serialize_message(other)) == (9_000_000_001, ("a", "bb", "ccc"), (1.0, 2.0, 3.0))


def test_pose_clock_and_commands():
    p = PoseStamped()
    p.header.stamp = Time(sec=7, nanosec=9)
    p.header.frame_id = "world"
    p.pose.position.x, p.pose.orientation.x, p.pose.orientation.w = 1.0, 0.1, 0.5
    assert deserialize_message(cdr.PoseStampedCodec("world").encode(7, 9, (1, 0, 0), (0.1, 0, 0, 0.5)),
                               PoseStamped) == p
    assert deserialize_message(cdr.encode_clock(4, 8), Clock) == Clock(clock=Time(sec=4, nanosec=8))
    cmd = Float64MultiArray(data=list(W))
    assert deserialize_message(cdr.encode_float64_array(W), Float64MultiArray) == cmd
    assert deserialize_message(cdr.encode_float64_array([]), Float64MultiArray) == Float64MultiArray()
    cmd.layout.dim = [MultiArrayDimension(label="joints", size=6, stride=6)]
    assert cdr.decode_float64_array(serialize_message(cmd)) == W
    with pytest.raises(ValueError):
        cdr.decode_float64_array(b"\x00\x00")
