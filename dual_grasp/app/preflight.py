"""``dual-grasp preflight``: are both arms' drivers ready for a grasp? Checked on the live ROS graph.

Against two UR drivers (or ``fake_hardware_node`` in realtime) it waits up to ``timeout`` s for each
arm's topics and services, calls each arm's ``zero_ftsensor``, then listens for ``window`` s and judges
what arrived, one row per check and arm (docs/preflight.md has every row, its limit and what a failure
means). :func:`measure` is the ROS side (a node, subscriptions, service calls; no judgement);
:func:`evaluate` judges one arm's :class:`ArmMeasurement` and is pure, so every row can be tested
without ROS; :func:`report` prints the tables and the lines saying what to fix.

Rates are measured two ways, both must reach ``min_rate``: messages received per second of the window
(arrival, as a controller gets them) and messages per second of their stamps (the publisher's cycle).
Stamp age is the system time at the end of the window minus the newest stamp, and the median of
arrival minus stamp (a stamp on another clock). The streams are subscribed best effort with a 0.2 s
queue, so a preflight process that is descheduled for a moment loses nothing.

The controllers are not needed: preflight is run once the drivers are up and before the controllers
start (it zeroes the sensors, which the controllers do again before their pre-squeeze). Their rows are
information then; with ``controllers`` they must be running (each publishing its AdmittanceState).
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dual_grasp import topics
from dual_grasp.errors import ConfigError
from dual_grasp.model.scene import SIDES
from dual_grasp.nodes.convert import joint_names, seconds

PASS, FAIL, INFO = "PASS", "FAIL", "INFO"
EXIT_FAILED = 1  # a row failed (0: every row passed; 2: bad options)
REST_FORCE = 3.0  # N, |mean force| after zeroing: residual + drift + scale error, well inside the 5.5 N accuracy
REST_TORQUE = 0.3  # N m, |mean torque| after zeroing (accuracy 0.5 N m)
REST_NOISE = 2.5  # N, per-axis standard deviation of the force at rest (the UR10e's precision 5.0 N, as 2σ)
SPEED_SCALING = 0.999  # the plan's timing assumes the speed slider at 100 %
SETTLE = 0.2  # s between the zero_ftsensor answers and the window
QUEUE = 100  # messages per stream subscription: 0.2 s at 500 Hz
SERVICES = tuple(topics.DRIVER_SERVICES)
BRING_UP = "README, 'Bring-up on two real UR10e'"


@dataclass(frozen=True)
class PreflightOptions:
    """What preflight waits for and the limits it judges by.

    Attributes
    ----------
    timeout : s to wait for the drivers' topics and services, and for the zero_ftsensor answers.
    window : s of listening after zeroing.
    min_rate : Hz, least rate of joint states and wrenches (received and stamped).
    max_stamp_age : s, largest age of the newest stamp at the end of the window and of the median latency.
    frame_id : expected wrench ``frame_id``; ``{side}`` is replaced by the arm's side.
    controllers : the admittance controllers must be running too.
    """

    timeout: float = 5.0
    window: float = 1.0
    min_rate: float = 490.0
    max_stamp_age: float = 0.05
    frame_id: str = "{side}_tool0_controller"
    controllers: bool = False

    def __post_init__(self) -> None:
        for name, value, low in (("--timeout", self.timeout, 0.0), ("--window", self.window, 0.1),
                                 ("--min-rate", self.min_rate, 0.0), ("--max-stamp-age", self.max_stamp_age, 0.0)):
            if not (np.isfinite(value) and value > low):
                raise ConfigError(name, f"must be a number > {low:g}, got {value:g}")
        if not self.frame_id.strip():
            raise ConfigError("--frame-id", "must name a frame, e.g. '{side}_tool0_controller'")


@dataclass(frozen=True)
class Stream:
    """What arrived on one topic during the window.

    Attributes
    ----------
    publishers : publishers of the topic in the graph at the end of the window.
    arrival : (n,) s, system time at which each message was received.
    stamp : (n,) s, each message's header stamp.
    """

    publishers: int
    arrival: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stamp: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class ArmMeasurement:
    """One arm's driver as preflight saw it.

    Attributes
    ----------
    side : "left" | "right".
    window : (start, end) s, system time of the listening window.
    joint_states, wrench : the two 500 Hz streams.
    joint_names : names of the newest joint state (() if none).
    wrenches : (n, 6) [f (N), t (N m)] readings of the window.
    frame_ids : the wrench frame_ids seen (the first wrench and every 50th, from discovery on), in order.
    zero : the zero_ftsensor answer: None = not called (no service), else (success, message).
    program_running : the latched robot_program_running (None = no message).
    speed_scaling : the newest speed scaling (None = no message).
    services : driver service short name -> reachable.
    controller : the arm's AdmittanceState stream.
    """

    side: str
    window: tuple[float, float]
    joint_states: Stream
    wrench: Stream
    joint_names: tuple[str, ...] = ()
    wrenches: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    frame_ids: tuple[str, ...] = ()
    zero: tuple[bool, str] | None = None
    program_running: bool | None = None
    speed_scaling: float | None = None
    services: dict[str, bool] = field(default_factory=dict)
    controller: Stream = field(default_factory=lambda: Stream(0))


@dataclass
class _Heard:
    """What one arm's subscriptions have received so far (filled by :func:`measure`'s callbacks)."""

    seen: set[str] = field(default_factory=set)  # streams with at least one message: joint_states, wrench, controller
    joint_states: list[tuple[float, float]] = field(default_factory=list)  # (arrival, stamp) s, in the window
    wrench: list[tuple[float, float]] = field(default_factory=list)
    wrenches: list[tuple[float, ...]] = field(default_factory=list)
    state: list[tuple[float, float]] = field(default_factory=list)
    names: tuple[str, ...] = ()
    frames: list[str] = field(default_factory=list)
    wrench_count: int = 0
    running: bool | None = None
    scaling: float | None = None

    def absent(self, clients: dict[str, object]) -> list[str]:
        """What of the arm's driver has not appeared (progress line)."""
        out = [k for k in ("joint_states", "wrench", "controller") if k not in self.seen]
        out += [k for k, v in (("robot_program_running", self.running), ("speed_scaling", self.scaling)) if v is None]
        return out + [n for n, c in clients.items() if not c.service_is_ready()]


@dataclass(frozen=True)
class Row:
    """One judged check: its name, the measured value, the limit, PASS | FAIL | INFO, and what to do on FAIL."""

    side: str
    name: str
    value: str
    limit: str
    status: str
    fix: str = ""


def _driver(side: str) -> str:
    return f"start the {side} arm's UR driver (namespace {side}, tf_prefix {side}_; {BRING_UP})"


def _stream_rows(side: str, label: str, topic: str, s: Stream, window: tuple[float, float],
                 opts: PreflightOptions, source: str) -> list[Row]:
    """Rate and stamp-age rows of one 500 Hz stream."""
    n = s.arrival.size
    span = float(s.stamp[-1] - s.stamp[0]) if n >= 2 else 0.0
    received = n / (window[1] - window[0])
    stamped = (n - 1) / span if span > 0 else 0.0
    limit = f">= {opts.min_rate:g} Hz"
    if n == 0:
        why = (f"nobody publishes {topic}: {_driver(side)}" if s.publishers == 0 else
               f"{topic} has a publisher but sent nothing in {window[1] - window[0]:g} s: activate the driver's "
               f"{source} and check the robot is connected")
        return [Row(side, f"{label} rate", "no messages", limit, FAIL, why),
                Row(side, f"{label} stamp age", "no messages", f"<= {opts.max_stamp_age * 1e3:g} ms", FAIL, why)]
    rate_ok = min(received, stamped) >= opts.min_rate
    rows = [Row(side, f"{label} rate", f"{received:.1f} Hz received, {stamped:.1f} Hz stamped", limit,
                PASS if rate_ok else FAIL,
                "" if rate_ok else f"{topic} below {opts.min_rate:g} Hz: the driver must run its controller manager "
                f"at 500 Hz (ur10e update_rate) on a PC that keeps up (realtime kernel), and this one must not be "
                f"overloaded")]
    age = window[1] - float(s.stamp[-1])
    latency = float(np.median(s.arrival - s.stamp))
    worst = max(abs(age), abs(latency))
    age_ok = worst <= opts.max_stamp_age
    if age_ok:
        fix = ""
    elif abs(latency) <= opts.max_stamp_age:
        fix = f"{topic} stalled: its newest message is {age:.3f} s old; restart the driver's {source}"
    else:
        fix = (f"{topic} is stamped {latency:+.3f} s off this PC's clock: run the driver and every node on one clock "
               "(use_sim_time false everywhere; chrony/NTP when the driver runs on another PC; a fake_hardware_node "
               "stamps behind by the lateness of its late steps: restart it where it keeps up)")
    rows.append(Row(side, f"{label} stamp age", f"{age * 1e3:.1f} ms (median latency {latency * 1e3:.1f} ms)",
                    f"<= {opts.max_stamp_age * 1e3:g} ms", PASS if age_ok else FAIL, fix))
    return rows


def evaluate(m: ArmMeasurement, opts: PreflightOptions) -> list[Row]:
    """Every row of one arm, judged (pure: the measurement in, rows out)."""
    side = m.side
    rows = _stream_rows(side, "joint_states", topics.joint_states_topic(side), m.joint_states, m.window, opts,
                        "joint_state_broadcaster")
    expected = joint_names(side)
    missing = [n for n in expected if n not in m.joint_names]
    rows.append(Row(side, "joint names", f"{len(expected) - len(missing)} of {len(expected)}"
                    + (f" (missing {', '.join(missing)})" if missing and m.joint_names else ""),
                    f"{expected[0]} ... {expected[-1]}", FAIL if missing else PASS,
                    (f"joint names {', '.join(missing)} missing: launch the driver with tf_prefix:={side}_"
                     if m.joint_names else f"no joint state: {_driver(side)}") if missing else ""))
    rows += _stream_rows(side, "wrench", topics.wrench_topic(side), m.wrench, m.window, opts,
                         "force_torque_sensor_broadcaster")
    frame = opts.frame_id.replace("{side}", side)
    got = ", ".join(m.frame_ids) or "no messages"
    frame_ok = m.frame_ids == (frame,)
    rows.append(Row(side, "wrench frame_id", got, frame, PASS if frame_ok else FAIL, "" if frame_ok else (
        f"no wrench: {_driver(side)}" if not m.frame_ids else
        f"frame_id {got}, expected {frame}: a UR driver before 3.8.0 says '{side}_tool0' (upgrade it, "
        "docs/ur_driver.md); a set-up that names the TCP frame otherwise passes --frame-id")))
    rows.append(_rest_row(m))
    running = m.program_running
    rows.append(Row(side, "program running", {None: "no message", True: "true", False: "false"}[running], "true",
                    PASS if running else FAIL, "" if running else (
                        f"nothing on {topics.program_running_topic(side)}: {_driver(side)}" if running is None else
                        "the External Control program is not running: press play on the pendant (or call "
                        f"{topics.driver_service(side, 'play')}) with the robot in remote control")))
    scaling = m.speed_scaling
    scaling_ok = scaling is not None and scaling >= SPEED_SCALING
    rows.append(Row(side, "speed scaling", "no message" if scaling is None else f"{scaling * 100:.1f} %", "100 %",
                    PASS if scaling_ok else FAIL, "" if scaling_ok else (
                        f"nothing on {topics.speed_scaling_topic(side)}: activate the driver's "
                        "speed_scaling_state_broadcaster" if scaling is None else
                        "set the pendant's speed slider to 100 %: the plan's timing assumes it")))
    absent = [n for n in SERVICES if not m.services.get(n)]
    rows.append(Row(side, "services", f"{len(SERVICES) - len(absent)} of {len(SERVICES)}"
                    + (f" (no {', '.join(absent)})" if absent else ""), ", ".join(SERVICES),
                    FAIL if absent else PASS, "" if not absent else (
                        f"unreachable: {', '.join(topics.driver_service(side, n) for n in absent)}; "
                        + (_driver(side) if len(absent) == len(SERVICES) else
                           "start the driver with its io_and_status_controller and dashboard client"))))
    c = m.controller
    seen = f"running ({c.arrival.size} states)" if c.arrival.size else "not running"
    if opts.controllers:
        ok = c.arrival.size > 0
        rows.append(Row(side, "controller", seen, "running", PASS if ok else FAIL, "" if ok else (
            f"no {topics.state_topic(side)}: start admittance_node for the {side} arm ({BRING_UP})")))
    else:
        rows.append(Row(side, "controller", seen, "checked with --controllers", INFO))
    return rows


def _rest_row(m: ArmMeasurement) -> Row:
    """The F/T reading at rest after zeroing: mean within the limits of a zeroed UR10e sensor, spread plausible."""
    side = m.side
    limit = f"|f| <= {REST_FORCE:g} N, |t| <= {REST_TORQUE:g} N m, sd <= {REST_NOISE:g} N"
    name = "F/T at rest"
    if m.zero is None:
        zeroed, fix = "not zeroed (no zero_ftsensor)", f"no {topics.driver_service(side, 'zero_ftsensor')}: " \
            "start the driver's io_and_status_controller"
    elif not m.zero[0]:
        zeroed, fix = "zero_ftsensor failed", f"zero_ftsensor failed ({m.zero[1]}): the robot must be in remote " \
            "control with the External Control program running"
    else:
        zeroed, fix = "after zero_ftsensor", ""
    if not m.wrenches.shape[0]:
        return Row(side, name, f"no readings, {zeroed}", limit, FAIL, fix or f"no wrench: {_driver(side)}")
    mean = m.wrenches.mean(axis=0)
    f, t = float(np.linalg.norm(mean[:3])), float(np.linalg.norm(mean[3:]))
    sd = float(m.wrenches[:, :3].std(axis=0).max())
    value = f"|f| {f:.2f} N, |t| {t:.3f} N m, sd {sd:.2f} N, {zeroed}"
    if not fix and (f > REST_FORCE or t > REST_TORQUE):
        fix = ("the reading at rest is off zero after zeroing: nothing may touch the palm, and the payload (palm + "
               f"pad mass and centre of mass) must be set on the pendant ({BRING_UP})")
    elif not fix and sd > REST_NOISE:
        fix = f"the reading spreads {sd:.1f} N at rest (a UR10e: about 1 N): check the tool flange and its cable"
    return Row(side, name, value, limit, FAIL if fix else PASS, fix)


def report(rows: Sequence[Row]) -> tuple[str, list[str]]:
    """The tables (one per arm) and one line per failing row saying what to fix."""
    width = [max(len(r.name) for r in rows), max(len(r.value) for r in rows), max(len(r.limit) for r in rows)]
    lines = []
    for side in dict.fromkeys(r.side for r in rows):
        lines.append(f"{side} arm")
        lines.append(f"  {'row':<{width[0]}}  {'value':<{width[1]}}  {'limit':<{width[2]}}  result")
        lines += [f"  {r.name:<{width[0]}}  {r.value:<{width[1]}}  {r.limit:<{width[2]}}  {r.status}"
                  for r in rows if r.side == side]
    return "\n".join(lines), [f"{r.side}: {r.name}: {r.fix}" for r in rows if r.status == FAIL]


def measure(opts: PreflightOptions, progress: Callable[[str], None] = print) -> list[ArmMeasurement]:
    """Wait for both arms' drivers (up to ``opts.timeout``), zero their F/T sensors, listen ``opts.window`` s.

    A driver that does not appear is measured all the same (its rows then say so); nothing here judges.
    """
    import rclpy
    from dual_grasp_msgs.msg import AdmittanceState
    from geometry_msgs.msg import WrenchStamped
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool, Float64
    from std_srvs.srv import Trigger

    from dual_grasp.nodes import cdr
    from dual_grasp.nodes.interfaces import LATCHED_QOS

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("dual_grasp_preflight")
        ex = EventsExecutor()
        ex.add_node(node)
        streams = QoSProfile(depth=QUEUE, reliability=ReliabilityPolicy.BEST_EFFORT)
        listening = [False]
        heard = {s: _Heard() for s in SIDES}

        def on_js(side: str, data: bytes) -> None:
            h = heard[side]
            h.seen.add("joint_states")
            try:
                t_ns, names, _ = cdr.decode_joint_state(data)
            except (ValueError, IndexError, struct.error, UnicodeDecodeError):
                return
            h.names = names
            if listening[0]:
                h.joint_states.append((time.time(), t_ns * 1e-9))

        def on_wrench(side: str, data: bytes) -> None:
            h = heard[side]
            h.seen.add("wrench")
            try:
                t_ns, w = cdr.decode_wrench_stamped(data)
            except (ValueError, struct.error):
                return
            h.wrench_count += 1
            if h.wrench_count % 50 == 1:  # the frame_id of the first wrench and of every 50th after it (10 Hz)
                frame = deserialize_message(data, WrenchStamped).header.frame_id
                if frame not in h.frames:
                    h.frames.append(frame)
            if listening[0]:
                h.wrench.append((time.time(), t_ns * 1e-9))
                h.wrenches.append(w)

        def on_running(side: str, msg: Bool) -> None:
            heard[side].running = bool(msg.data)

        def on_scaling(side: str, msg: Float64) -> None:
            heard[side].scaling = float(msg.data)

        def on_state(side: str, msg: AdmittanceState) -> None:
            heard[side].seen.add("controller")
            if listening[0]:
                heard[side].state.append((time.time(), seconds(msg.header.stamp)))

        clients: dict[str, dict[str, object]] = {}
        for s in SIDES:
            node.create_subscription(JointState, topics.joint_states_topic(s), lambda d, s=s: on_js(s, d), streams,
                                     raw=True)
            node.create_subscription(WrenchStamped, topics.wrench_topic(s), lambda d, s=s: on_wrench(s, d), streams,
                                     raw=True)
            node.create_subscription(Bool, topics.program_running_topic(s), lambda m, s=s: on_running(s, m),
                                     LATCHED_QOS)
            node.create_subscription(Float64, topics.speed_scaling_topic(s), lambda m, s=s: on_scaling(s, m), 10)
            node.create_subscription(AdmittanceState, topics.state_topic(s), lambda m, s=s: on_state(s, m), 10)
            clients[s] = {n: node.create_client(Trigger, topics.driver_service(s, n)) for n in SERVICES}

        def ready(s: str) -> bool:
            h = heard[s]
            streams = {"joint_states", "wrench", "controller"} if opts.controllers else {"joint_states", "wrench"}
            return (h.seen >= streams and h.running is not None and h.scaling is not None
                    and all(c.service_is_ready() for c in clients[s].values()))

        def spin_until(done: Callable[[], bool], deadline: float) -> None:
            while not done() and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.02)

        progress(f"waiting up to {opts.timeout:g} s for the drivers of both arms ...")
        deadline = time.monotonic() + opts.timeout
        spin_until(lambda: all(ready(s) for s in SIDES), deadline)
        for s in SIDES:
            progress(f"  {s}: " + ("found" if ready(s) else "incomplete: " + ", ".join(heard[s].absent(clients[s]))))
        zero: dict[str, tuple[bool, str] | None] = {}
        calls = {s: clients[s]["zero_ftsensor"].call_async(Trigger.Request()) for s in SIDES
                 if clients[s]["zero_ftsensor"].service_is_ready()}
        if calls:
            progress(f"zeroing the F/T sensors ({', '.join(calls)}: zero_ftsensor) ...")
            spin_until(lambda: all(f.done() for f in calls.values()), max(deadline, time.monotonic() + 1.0))
        for s in SIDES:
            f = calls.get(s)
            zero[s] = None if f is None else (
                (bool(f.result().success), f.result().message) if f.done() and f.result() is not None
                else (False, "no answer"))
        spin_until(lambda: False, time.monotonic() + SETTLE)
        progress(f"measuring for {opts.window:g} s ...")
        listening[0] = True
        t0 = time.time()
        spin_until(lambda: False, time.monotonic() + opts.window)
        t1 = time.time()
        listening[0] = False
        out = []
        for s in SIDES:
            h = heard[s]
            js, w, st = (np.array(x).reshape(-1, 2) for x in (h.joint_states, h.wrench, h.state))
            out.append(ArmMeasurement(
                side=s, window=(t0, t1),
                joint_states=Stream(node.count_publishers(topics.joint_states_topic(s)), js[:, 0], js[:, 1]),
                wrench=Stream(node.count_publishers(topics.wrench_topic(s)), w[:, 0], w[:, 1]),
                joint_names=h.names, wrenches=np.array(h.wrenches).reshape(-1, 6),
                frame_ids=tuple(h.frames), zero=zero[s], program_running=h.running,
                speed_scaling=h.scaling, services={n: c.service_is_ready() for n, c in clients[s].items()},
                controller=Stream(node.count_publishers(topics.state_topic(s)), st[:, 0], st[:, 1])))
        return out
    finally:
        rclpy.try_shutdown()


def preflight(opts: PreflightOptions, progress: Callable[[str], None] = print) -> tuple[list[Row], str, list[str]]:
    """Measure the live graph and judge it: (rows, tables, fix lines); every row passed when there are no fix lines."""
    rows = [r for m in measure(opts, progress) for r in evaluate(m, opts)]
    tables, fixes = report(rows)
    return rows, tables, fixes
