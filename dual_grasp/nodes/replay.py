"""Replay a recorded run (``dual-grasp replay RUN.mcap``): the pip environment has no ``ros2 bag play``.

Messages are republished serialized (no deserialization) with their recorded types, in log-time
order with the recorded relative timing divided by ``rate``, on publishers with the recorded QoS
(reliability, durability and depth of the first ``offered_qos_profiles`` entry, so a latched
``/dual_grasp/plan`` is latched again). ``clock=True`` also publishes ``/clock`` from the log times
(the recorded ``/clock`` is then not replayed) so nodes with ``use_sim_time`` follow the replay.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import rclpy
import rclpy.node
from mcap.exceptions import McapError
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from dual_grasp.errors import ConfigError
from dual_grasp.nodes.interfaces import CLOCK_TOPIC
from dual_grasp.nodes.recorder_node import message_class
from dual_grasp.recording.bag import is_finalised, parse_qos_yaml

_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"transient_local": DurabilityPolicy.TRANSIENT_LOCAL, "volatile": DurabilityPolicy.VOLATILE}


def publisher_qos(offered_yaml: str) -> QoSProfile:
    """The QoS to offer on replay: the first recorded offer (reliable, volatile, depth 10 when none)."""
    offers = parse_qos_yaml(offered_yaml)
    if not offers:
        return QoSProfile(depth=10)
    o = offers[0]
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, o.depth),
                      reliability=_RELIABILITY.get(o.reliability, ReliabilityPolicy.RELIABLE),
                      durability=_DURABILITY.get(o.durability, DurabilityPolicy.VOLATILE))


def _wait_for_matching(node: rclpy.node.Node, pubs: Iterable[Publisher], delay: float, limit: float = 5.0) -> None:
    time.sleep(delay)
    end = time.monotonic() + limit
    while time.monotonic() < end and any(p.get_subscription_count() < node.count_subscribers(p.topic_name)
                                         for p in pubs):
        time.sleep(0.02)


def replay(bag: str | os.PathLike[str], rate: float = 1.0, topics: Sequence[str] | None = None,
           clock: bool = False, delay: float = 0.5) -> dict[str, int]:
    """Republish a bag; returns the messages published per topic.

    Parameters
    ----------
    bag : a finalised MCAP file (run ``dual-grasp recover`` on the file of a killed recorder).
    rate : playback speed factor (> 0).
    topics : only these topics (None = all).
    clock : also publish ``/clock`` (rosgraph_msgs/Clock) from the log times.
    delay : s given to discovery after the publishers are created; then, up to 5 s more, until every
        subscriber the graph shows for a topic is matched to its publisher (on a loaded machine discovery
        and matching can take longer than a fixed wait, and a first latched message would be missed).
    """
    if not rate > 0:
        raise ConfigError("--rate", f"must be > 0, got {rate}")
    path = Path(bag)
    if not path.is_file():
        raise ConfigError("bag", f"{os.fspath(bag)!r} does not exist")
    if not is_finalised(path):
        raise ConfigError("bag", f"{os.fspath(bag)!r} was not finalised; run 'dual-grasp recover' on it first")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    owns = not rclpy.ok()
    if owns:
        rclpy.init()
    node = rclpy.create_node("replay")
    counts: dict[str, int] = {}
    try:
        with open(path, "rb") as fh:
            try:
                reader = make_reader(fh)
                summary = reader.get_summary()
            except McapError as exc:
                raise ConfigError("bag", f"{os.fspath(bag)!r} is not a readable MCAP file ({exc})") from None
            channels = {cid: ch for cid, ch in summary.channels.items()
                        if (topics is None or ch.topic in topics) and not (clock and ch.topic == CLOCK_TOPIC)}
            if topics is not None and (missing := set(topics) - {c.topic for c in channels.values()}):
                raise ConfigError("--topics", f"not in the bag: {', '.join(sorted(missing))}")
            pubs = {}
            for cid, ch in channels.items():
                cls = message_class(summary.schemas[ch.schema_id].name)
                qos = publisher_qos(ch.metadata.get("offered_qos_profiles", ""))
                pubs[cid] = node.create_publisher(cls, ch.topic, qos)
                counts[ch.topic] = 0
            clock_cls = message_class("rosgraph_msgs/msg/Clock") if clock else None
            clock_pub = node.create_publisher(clock_cls, CLOCK_TOPIC, 10) if clock_cls else None
            _wait_for_matching(node, pubs.values(), delay)
            wall0 = t_log0 = None
            last_clock = -1
            for _, channel, msg in reader.iter_messages(topics=[c.topic for c in channels.values()],
                                                          log_time_order=True):
                if wall0 is None:
                    wall0, t_log0 = time.monotonic(), msg.log_time
                wait = wall0 + (msg.log_time - t_log0) * 1e-9 / rate - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                if clock_pub is not None and msg.log_time != last_clock:
                    c = clock_cls()
                    c.clock.sec, c.clock.nanosec = divmod(msg.log_time, 1_000_000_000)
                    clock_pub.publish(c)
                    last_clock = msg.log_time
                pubs[channel.id].publish(msg.data)
                counts[channel.topic] += 1
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=2.0))
    finally:
        node.destroy_node()
        if owns:
            rclpy.try_shutdown()
    return counts
