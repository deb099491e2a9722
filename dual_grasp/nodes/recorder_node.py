"""``recorder_node``: record every topic of the graph into one rosbag2-compatible MCAP file.

Parameters (``--ros-args -p name:=value``):

- ``output`` (string, default ``runs/<YYYYmmdd-HHMMSS>/run.mcap``): file to write.
- ``topics`` (string array, default empty = all): topics to record.
- ``exclude`` (string array): topics never recorded.
- ``discovery_period`` (s, default 0.2): how often the graph is polled for new topics, in wall-clock
  (steady) time, so discovery goes on while ``/clock`` stands still or has not started.
- ``depth`` (default 1000): subscription queue depth (a 500 Hz burst of 2 s).

Topics are subscribed serialized (``raw=True``: no deserialization), with a QoS compatible with every
publisher (reliable only if all offer it, transient-local if all offer it, so a latched
``/dual_grasp/plan`` is recorded even when published before the recorder started). log_time is the
receive time in this node's clock (``/clock`` under ``use_sim_time``); publish_time is the message's
header stamp when its first field is a ``std_msgs/Header`` with a non-zero stamp, else the receive
time. The file is finalised on SIGINT/SIGTERM (after draining what is already queued) and in
:meth:`RecorderNode.destroy_node`; the per-topic counts are printed then. Writing lives in
:class:`dual_grasp.recording.bag.BagWriter`; this node only discovers, subscribes and timestamps.
"""

from __future__ import annotations

import importlib
import os
import struct
import sys
import threading
import time
from collections.abc import Callable, Sequence

from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden

from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.nodes._runner import run_node
from dual_grasp.recording.bag import BagWriter, QosProfile, qos_yaml
from dual_grasp.recording.schemas import starts_with_header

_HEADER_STAMP = struct.Struct("<iI")
_HEADER_STAMP_BE = struct.Struct(">iI")


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type`` (importlib on ``pkg.msg``); raises ConfigError."""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise ConfigError("type", f"{type_name!r} is not a message type 'pkg/msg/Type'")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise ConfigError("type", f"message type {type_name} is not installed (no module {parts[0]}.msg)") from None


def header_stamp_ns(data: bytes) -> int:
    """Stamp (ns) of a CDR message whose first field is a std_msgs/Header; 0 when unset or short."""
    if len(data) < 12:
        return 0
    st = _HEADER_STAMP if data[1] & 1 else _HEADER_STAMP_BE  # encapsulation id: CDR_LE = 0x0001
    sec, nsec = st.unpack_from(data, 4)
    return max(0, sec * 1_000_000_000 + nsec)


def _duration_ns(d: object) -> int | None:
    ns = int(getattr(d, "nanoseconds", 0))
    return None if ns <= 0 or ns >= 9223372036854775807 - 1 else ns


def offered_profile(q: QoSProfile) -> QosProfile:
    """rclpy QoSProfile of a publisher → the rosbag2 record of it."""
    def name(policy: object) -> str:
        return str(getattr(policy, "name", policy)).lower()

    return QosProfile(history=name(q.history), depth=int(q.depth), reliability=name(q.reliability),
                      durability=name(q.durability), deadline_ns=_duration_ns(q.deadline),
                      lifespan_ns=_duration_ns(q.lifespan), liveliness=name(q.liveliness),
                      liveliness_lease_ns=_duration_ns(q.liveliness_lease_duration),
                      avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions))


def subscription_qos(offers: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """A request compatible with every offer (rosbag2's ``adapt_request_to_offers``), keep-last ``depth``."""
    reliable = all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers)
    latched = bool(offers) and all(o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class RecorderNode(Node):
    """Discovers topics, subscribes serialized, hands bytes and times to a :class:`BagWriter`."""

    NODE_NAME = "recorder"

    def __init__(self, **kwargs: object) -> None:
        super().__init__(self.NODE_NAME, **kwargs)
        self.declare_parameter("output", "")
        self.declare_parameter("topics", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("exclude", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("discovery_period", 0.2)
        self.declare_parameter("depth", 1000)
        out = str(self.get_parameter("output").value or "")
        if not out:
            out = os.path.join("runs", time.strftime("%Y%m%d-%H%M%S"), "run.mcap")
        self._only = set(self._string_list("topics"))
        self._exclude = set(self._string_list("exclude"))
        period = float(self.get_parameter("discovery_period").value)
        if not period > 0:
            raise ConfigError("discovery_period", f"must be > 0 s, got {period}")
        self._depth = int(self.get_parameter("depth").value)
        if self._depth < 1:
            raise ConfigError("depth", f"must be >= 1, got {self._depth}")
        self.output = out
        self.writer = BagWriter(out)
        self._skipped: set[str] = set()
        self._subs: dict[str, object] = {}
        self._closed = False
        self._close_lock = threading.Lock()
        self.get_logger().info(f"recording to {out}")
        self.discover()
        self._timer = self.create_timer(period, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _string_list(self, name: str) -> list[str]:
        try:
            return list(self.get_parameter(name).value or [])
        except ParameterUninitializedException:
            return []

    def _wanted(self, name: str) -> bool:
        if name in self._subs or name in self._skipped or name in self._exclude:
            return False
        if self._only:
            return name in self._only
        return not topic_or_service_is_hidden(name)

    def discover(self) -> None:
        """Subscribe to every new topic that has a publisher; close a chunk that is due."""
        if self._closed:
            return
        for name, types in self.get_topic_names_and_types():
            if not self._wanted(name):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"not recording {name}: several types {types}")
                self._skipped.add(name)
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue  # only subscribers so far; look again next period
            try:
                cls = message_class(types[0])
                self.writer.add_topic(name, types[0], qos_yaml(offered_profile(p.qos_profile) for p in pubs),
                                      type_hash=str(pubs[0].topic_type_hash))
                stamped = starts_with_header(types[0])
            except DualGraspError as exc:
                self.get_logger().warning(f"not recording {name}: {exc}")
                self._skipped.add(name)
                continue
            qos = subscription_qos([p.qos_profile for p in pubs], self._depth)
            self._subs[name] = self.create_subscription(cls, name, self._callback(name, stamped), qos, raw=True)
            self.get_logger().debug(f"recording {name} [{types[0]}]")
        self.writer.maybe_flush()

    def _callback(self, topic: str, stamped: bool) -> Callable[[bytes], None]:
        # the rcl clock itself: Clock.now() wraps the same reading in a Time object (3 µs a message here)
        get_now, write = self.get_clock().handle.get_now, self.writer.write

        if stamped:
            def on_message(data: bytes) -> None:
                t = get_now().nanoseconds
                write(topic, data, t, header_stamp_ns(data) or t)
        else:
            def on_message(data: bytes) -> None:
                t = get_now().nanoseconds
                write(topic, data, t, t)
        return on_message

    def counts(self) -> dict[str, int]:
        """Messages recorded per topic so far."""
        return self.writer.counts()

    def close(self) -> dict[str, int]:
        """Finalise the MCAP file (idempotent); returns and logs the per-topic counts."""
        with self._close_lock:
            if not self._closed:
                self._closed = True
                counts = self.writer.close()
                total = sum(counts.values())
                lines = "".join(f"\n  {k}: {v}" for k, v in sorted(counts.items()))
                print(f"recorder: wrote {self.output}: {total} messages on {len(counts)} topics{lines}",
                      file=sys.stderr, flush=True)
        return self.writer.counts()

    def destroy_node(self) -> None:
        """Finalise the file, then destroy the node."""
        self.close()
        super().destroy_node()


def make_executor() -> Executor:
    """The EventsExecutor when rclpy has it (≈5× less CPU per message here), else single-threaded."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return SingleThreadedExecutor()
    return EventsExecutor()


def drain(executor: Executor, node: RecorderNode, quiet: float = 0.1, limit: float = 2.0) -> None:
    """Spin until no message arrived for ``quiet`` s (at most ``limit`` s): what is queued gets written."""
    t_end = time.monotonic() + limit
    last, t_last = sum(node.counts().values()), time.monotonic()
    while time.monotonic() < t_end and time.monotonic() - t_last < quiet:
        executor.spin_once(timeout_sec=0.02)
        n = sum(node.counts().values())
        if n != last:
            last, t_last = n, time.monotonic()


def main(args: Sequence[str] | None = None) -> int:
    """Console script: record until SIGINT/SIGTERM, then drain, finalise and print the counts."""
    return run_node(RecorderNode, args, executor=make_executor, on_stop=lambda node, ex: drain(ex, node))


if __name__ == "__main__":
    sys.exit(main())
