"""``dual-grasp demo``: plan, execute and record one grasp with every node, then analyse it.

Nodes: ``planner_node`` (plans through its ``/planner/plan_grasp`` service and publishes the plan,
stamped with the execution start), ``fake_hardware_node`` (MuJoCo), two ``admittance_node``
(named ``admittance_left`` and ``admittance_right``) and ``recorder_node``. By default they share this process and one
``rclpy.experimental.EventsExecutor``; with ``processes=True`` each runs as its console script
and they talk over DDS (localhost). All take their parameters from one generated
``params.yaml`` (``--ros-args --params-file``), written into the run directory. MCAP log times are
receive times in the nodes' clock: sim time in lockstep (the recorder's clock follows ``/clock``; its
topic discovery runs on a steady wall-clock timer, so it goes on while the sim clock stands still),
the system time in realtime.

Run: pre-squeeze (``presqueeze_time`` of the gains, support under the box), execution of the plan,
``hold`` s of hold; the recording is then finalised and the grasp released. Afterwards
``plan.json``, ``run.mcap``, ``report.md``, ``metrics.json`` and the plots are in the run
directory (the analysis is that of ``dual-grasp analyze``). With ``video`` (in one process only) the
simulator's qpos is kept every 1/``VIDEO_FPS`` s of sim time and, after the run, rendered offscreen to
``run.mp4`` (:mod:`dual_grasp.sim.render`; the control loop only pays for the copies).

The controllers step on each hardware reading (``trigger: joint_states``), on the simulator's stamps.
Lockstep: every node on sim time. Realtime: every node on the system clock, as with the UR driver
(``use_sim_time: false``); the fake hardware steps from its own thread on 2 ms wall-clock deadlines and
stamps its readings with its sim time counted from the system time at which it built the scene; the
controllers' silence watchdog is on; no node follows a 500 Hz ``/clock`` (a Python callback each: 10-25 %
of a core per node, 100 % in a MultiThreadedExecutor, measured here). In one process the executor
runs in C++ (``spin_until_future_complete``) until the fake hardware pauses itself at the end time;
progress and signals are handled on a 0.1 s steady timer. AdmittanceState is published every
``state_decimation``-th step and on every state change (5 here: 100 Hz, the transitions exact).

SIGINT/SIGTERM during a run: the controllers are stopped (zero velocity commanded and recorded),
the MCAP is finalised, and the run ends with :class:`DemoInterrupted`.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import yaml

from dual_grasp.control.gains import load_gains
from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.model.path import load_path, motion_path
from dual_grasp.model.scene import SIDES, load_scene

if TYPE_CHECKING:
    from dual_grasp.model.plan import Plan
    from dual_grasp.sim.render import QposFrames, VideoInfo

STATE_DECIMATION = 5
# s between the plan's stamping and the start of the pre-squeeze: sim time stands still until the
# simulator is built in lockstep; in realtime the wall clock does not (plan transfer, 0.3 s to decode it
# and to build the MuJoCo scene)
START_MARGIN = {"lockstep": 0.2, "realtime": 1.0}
VIDEO_FPS = 25.0  # frames per s of sim time (played back at real speed)


class DemoInterrupted(DualGraspError):
    """The run was stopped by SIGINT/SIGTERM; the recording is finalised."""


@dataclass(frozen=True)
class DemoOptions:
    """What ``dual-grasp demo`` runs (see the module doc)."""

    out: FsPath
    motion: str | None = "6d1"
    path: FsPath | None = None
    scene: FsPath | None = None
    fp_mode: str = "variable"
    realtime: bool = False
    processes: bool = False
    hold: float = 0.5  # s after s = 1
    intervals: int = 0  # 0 = planner default
    video: bool = False  # also render run.mp4 (in one process only)


@dataclass
class DemoResult:
    """Files and figures of one run (times in s)."""

    out: FsPath
    plan_file: FsPath
    bag: FsPath
    report: FsPath | None = None
    plots: list[FsPath] = field(default_factory=list)
    metrics: object | None = None  # dual_grasp.analysis.run.RunMetrics
    t_e: float = 0.0
    sim_time: float = 0.0  # executed sim time (pre-squeeze, execution, hold)
    exec_wall: float = 0.0  # wall time of that
    plan_wall: float = 0.0
    total_wall: float = 0.0
    published: dict[str, int] = field(default_factory=dict)  # in-process only
    recorded: dict[str, int] = field(default_factory=dict)
    video: VideoInfo | None = None

    @property
    def realtime_factor(self) -> float:
        """Sim seconds per wall second of the execution."""
        return self.sim_time / self.exec_wall if self.exec_wall > 0 else float("nan")


def ros_environment() -> None:
    """DDS on loopback and a random domain unless the user chose them (before ``rclpy.init``)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))


def _request_fields(opts: DemoOptions) -> dict[str, object]:
    """Validate the inputs before any node starts; PlanGrasp request fields."""
    load_scene(opts.scene)  # raises ConfigError naming the bad key
    if opts.path is not None:
        load_path(opts.path)
        return {"motion": "", "path_yaml": opts.path.read_text(encoding="utf-8")}
    motion_path(opts.motion or "")
    return {"motion": opts.motion or "", "path_yaml": ""}


def write_params(opts: DemoOptions, bag: FsPath, start_delay: float) -> FsPath:
    """The run's params.yaml for every node (``--ros-args --params-file``)."""
    scene = str(opts.scene.resolve()) if opts.scene else ""
    lockstep = not opts.realtime  # lockstep: sim time everywhere; realtime: the system clock, as on the robots
    params = {
        "planner_node": {"scene_file": scene, "fp_mode": opts.fp_mode, "intervals": int(opts.intervals),
                         "start_delay": start_delay, "use_sim_time": lockstep},
        # in one process the controllers and the recorder share the stepping thread: no RT priority or
        # polling there (they would starve it); in a process of its own the node's defaults apply
        "fake_hardware_node": {"mode": "realtime" if opts.realtime else "lockstep", "scene_file": scene,
                               **({} if opts.processes else {"realtime_priority": 0, "spin_wait": 0.0})},
        # the controllers step on the simulator's readings and stamps in both modes (no /clock needed). Their
        # silence watchdog is for separate processes: the lockstep simulator waits for them, and in one
        # process the demo pauses the simulator to close the recording
        **{f"admittance_{side}": {"side": side, "scene_file": scene, "trigger": "joint_states",
                                  "watchdog": opts.realtime and opts.processes, "state_decimation": STATE_DECIMATION}
           for side in SIDES},
        "recorder": {"output": str(bag.resolve()), "use_sim_time": lockstep},
    }
    f = opts.out / "params.yaml"
    f.write_text(yaml.safe_dump({k: {"ros__parameters": v} for k, v in params.items()}, sort_keys=False),
                 encoding="utf-8")
    return f


class Progress:
    """A plain-text progress bar on stderr, driven by the run's clock from ``t_zero`` to ``t_end`` (s)."""

    def __init__(self, t_zero: float, t_end: float, width: int = 30) -> None:
        self.t_zero = t_zero
        self.t_end = t_end - t_zero
        self.width = width
        self.tty = sys.stderr.isatty()
        self._shown = -1
        self._t0 = time.perf_counter()

    def update(self, clock: float, phase: str) -> None:
        """Redraw for the clock reading ``clock`` (s); without a terminal, one line per 10 %."""
        t = clock - self.t_zero
        frac = min(max(t / self.t_end, 0.0), 1.0)
        step = int(frac * (100 if self.tty else 10))
        if step == self._shown:
            return
        self._shown = step
        n = int(frac * self.width)
        wall = time.perf_counter() - self._t0
        line = (f"[{'#' * n}{'.' * (self.width - n)}] {frac * 100:3.0f}%  t = {t:5.2f} / {self.t_end:.2f} s  "
                f"{phase:<10} {t / wall if wall > 0 else 0:4.2f}x RT")
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.tty and self._shown >= 0:
            print(file=sys.stderr)


@contextmanager
def _stop_on_signals() -> Iterator[threading.Event]:
    stop = threading.Event()
    old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _accept_plan(resp: Any, res: DemoResult) -> tuple[Plan, float]:
    """The planner's PlanGrasp answer as a Plan, written to plan.json, and its execution start (s)."""
    from dual_grasp.nodes.convert import msg_to_plan

    if not resp.success:
        raise DualGraspError(f"planner: {resp.message}")
    plan = msg_to_plan(resp.plan)
    plan.write_json(res.plan_file)
    res.t_e = plan.t_e
    return plan, resp.plan.header.stamp.sec + 1e-9 * resp.plan.header.stamp.nanosec


def _phase(t: float, t_start: float, t_e: float) -> str:
    return "presqueeze" if t < t_start else "executing" if t < t_start + t_e else "holding"


# ----------------------------------------------------------------------------- in one process
def _run_in_process(opts: DemoOptions, params: FsPath, req: dict[str, object], start_delay: float,
                    res: DemoResult, stop: threading.Event, frames: QposFrames | None = None) -> object:
    import rclpy
    from dual_grasp_msgs.srv import PlanGrasp
    from rclpy.clock import Clock, ClockType
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.task import Future

    from dual_grasp.nodes.admittance_node import AdmittanceNode
    from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode
    from dual_grasp.nodes.interfaces import PLAN_SERVICE
    from dual_grasp.nodes.planner_node import PlannerNode
    from dual_grasp.nodes.recorder_node import RecorderNode, drain

    rclpy.init(args=["--ros-args", "--params-file", str(params)], signal_handler_options=SignalHandlerOptions.NO)
    nodes: list = []
    try:
        planner = PlannerNode()
        hw = FakeHardwareNode()
        ctrls = [AdmittanceNode(name=f"admittance_{s}") for s in SIDES]
        rec = RecorderNode()
        client_node = rclpy.create_node("demo")
        nodes = [planner, hw, *ctrls, rec, client_node]
        ex = EventsExecutor()
        for n in nodes:
            ex.add_node(n)
        client = client_node.create_client(PlanGrasp, PLAN_SERVICE)
        t0 = time.perf_counter()
        future = client.call_async(PlanGrasp.Request(fp_mode=opts.fp_mode, publish=True, start_delay=start_delay,
                                                     intervals=int(opts.intervals), **req))
        while not future.done():
            if stop.is_set():
                raise DemoInterrupted("interrupted while planning; nothing executed")
            ex.spin_once(timeout_sec=0.1)
        res.plan_wall = time.perf_counter() - t0
        plan, t_start = _accept_plan(future.result(), res)
        t_zero, t_end = t_start - start_delay, t_start + plan.t_e + opts.hold
        bar = Progress(t_zero, t_end)
        if frames is not None:
            hw.on_step = lambda sim: frames.sample(sim.data)
        # The executor loops in C++ until the simulator has paused itself at t_end (True) or a signal
        # came (False): no Python per message; progress and signals on a steady 0.1 s timer (its
        # timeout is not checked while events keep coming).
        finished = Future()
        hw.pause_at(t_end).add_done_callback(lambda _: finished.set_result(True))

        def tick() -> None:
            if hw.sim is not None:
                bar.update(hw.stamp, _phase(hw.stamp, t_start, plan.t_e))
            if stop.is_set() and not finished.done():
                finished.set_result(False)

        ticker = client_node.create_timer(0.1, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        t0, clock0 = time.perf_counter(), hw.sim_clock()
        if opts.realtime:
            hw.spin(ex, until=finished.done)  # the paced steps take the executor's thread
        else:
            ex.spin_until_future_complete(finished)
        client_node.destroy_timer(ticker)
        interrupted = not finished.result()
        bar.done()
        res.exec_wall = time.perf_counter() - t0
        res.sim_time = hw.stamp - clock0 if hw.sim is not None else 0.0
        if interrupted:  # zero velocity from both controllers, recorded, before the file is closed
            for c in ctrls:
                c.ctrl.abort("interrupted by the user")
            n0 = hw.steps
            hw.spin(ex, until=lambda: hw.steps >= n0 + 5)
        hw.paused = True
        drain(ex, rec)
        res.recorded = rec.close()
        # the readings' topics (the /clock at t = 0 that the node sends on start-up predates the recorder)
        res.published = {"/clock": hw.published, "/sim/object_pose": hw.published}
        for s in SIDES:
            res.published[f"/sim/{s}/contact_wrench"] = hw.published
            for topic in (f"/{s}/joint_states", f"/{s}/force_torque_sensor_broadcaster/wrench"):
                res.published[topic] = hw.published + hw.resent
        for c in ctrls:
            res.published[f"/{c.side}/forward_velocity_controller/commands"] = c.commands_published
            res.published[f"/{c.side}/admittance/state"] = c.states_published
        res.published["/dual_grasp/plan"] = 1
        if interrupted:
            raise DemoInterrupted(f"interrupted at t = {res.sim_time:.2f} s; robots stopped, {res.bag} finalised")
        # release the grasp (not recorded: the box is let go)
        t_rel = hw.stamp
        for c in ctrls:
            c.ctrl.release(t_rel)
        hw.resume()
        release_time = load_gains().release_time
        hw.spin(ex, until=lambda: hw.stamp >= t_rel + release_time + 0.05 or stop.is_set())
        return plan
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()


# ----------------------------------------------------------------------------- as processes
def _script(name: str) -> str:
    exe = FsPath(sys.executable).parent / name
    return str(exe) if exe.exists() else name


# realtime: the simulator and the controllers at SCHED_FIFO, every thread of theirs (DDS's receive threads
# included, so they are set before the process starts them). Measured: with only the stepping threads
# raised, the controllers' DDS threads starved and readings came 22-24 ms late (watchdog aborts in
# all 4 runs); with whole processes raised, in 1 of 8 (docs/sim.md, "Across processes")
RT_PRIORITY = {"fake_hardware_node": 50, "admittance_left": 40, "admittance_right": 40}


class _Processes:
    """The node console scripts as child processes (own sessions: the demo orders their shutdown);
    those in ``priorities`` start at that SCHED_FIFO priority."""

    def __init__(self, params: FsPath, logdir: FsPath, priorities: dict[str, int] | None = None) -> None:
        logdir.mkdir(parents=True, exist_ok=True)
        priorities = priorities or {}
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs = []
        for name, extra in (("recorder_node", []), ("fake_hardware_node", []),
                            ("admittance_left", ["-r", "__node:=admittance_left"]),
                            ("admittance_right", ["-r", "__node:=admittance_right"]),
                            ("planner_node", [])):
            script = "admittance_node" if name.startswith("admittance") else name
            log = open(logdir / f"{name}.log", "w", encoding="utf-8")  # noqa: SIM115 - closed in stop()
            self._logs.append(log)
            prio = priorities.get(name)
            fifo = None if prio is None else lambda p=prio: os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(p))
            self.procs[name] = subprocess.Popen([_script(script), "--ros-args", "--params-file", str(params), *extra],
                                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                                preexec_fn=fifo)  # noqa: PLW1509 - before any thread of ours

    def check(self) -> None:
        """Raise if a node exited early."""
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise DualGraspError(f"{name} exited with code {p.returncode} (see its log in the run directory)")

    def stop(self, names: list[str], timeout: float = 20.0) -> None:
        """SIGINT to ``names`` and wait for them (SIGKILL after ``timeout``)."""
        for n in names:
            if self.procs[n].poll() is None:
                self.procs[n].send_signal(signal.SIGINT)
        for n in names:
            try:
                self.procs[n].wait(timeout)
            except subprocess.TimeoutExpired:
                self.procs[n].kill()
                self.procs[n].wait()

    def close(self) -> None:
        self.stop(list(self.procs))
        for log in self._logs:
            log.close()


def _run_processes(opts: DemoOptions, params: FsPath, req: dict[str, object], start_delay: float,
                   res: DemoResult, stop: threading.Event) -> object:
    import rclpy
    from dual_grasp_msgs.msg import AdmittanceState
    from dual_grasp_msgs.srv import PlanGrasp
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64MultiArray

    from dual_grasp.nodes._runner import sched_fifo
    from dual_grasp.nodes.interfaces import PLAN_SERVICE

    priorities = {}
    if opts.realtime:
        with sched_fifo(max(RT_PRIORITY.values())) as refused:  # tried on this thread, then put back
            pass
        if refused is None:
            priorities = RT_PRIORITY
        else:
            print("warning: SCHED_FIFO is not permitted here; the simulator and the controllers run at normal "
                  "priority and may see 20 ms gaps on a loaded machine (grant rtprio in /etc/security/limits.conf)",
                  file=sys.stderr)
    procs = _Processes(params, opts.out / "logs", priorities)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("demo")
    try:
        # the run's clock from the controllers' states (100 Hz), not /clock (500 Python callbacks a second)
        clock = [0.0]

        def on_state(m: AdmittanceState) -> None:
            clock[0] = max(clock[0], m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)

        for s in SIDES:
            node.create_subscription(AdmittanceState, f"/{s}/admittance/state", on_state, 10)
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        client = node.create_client(PlanGrasp, PLAN_SERVICE)

        def wait(cond: Callable[[], bool], what: str, timeout: float) -> None:
            t_end = time.monotonic() + timeout
            while not cond():
                procs.check()
                if stop.is_set():
                    raise DemoInterrupted(f"interrupted while waiting for {what}")
                if time.monotonic() > t_end:
                    raise DualGraspError(f"timed out after {timeout:.0f} s waiting for {what}")
                ex.spin_once(timeout_sec=0.05)

        recorded = ["/sim/object_pose", "/clock"] + [f"/{s}/{t}" for s in SIDES for t in
                                                     ("joint_states", "forward_velocity_controller/commands",
                                                      "admittance/state")]
        wait(lambda: client.service_is_ready() and all(node.count_subscribers(t) >= 1 for t in recorded),
             "the nodes and the recorder to connect", 60.0)
        t0 = time.perf_counter()
        future = client.call_async(PlanGrasp.Request(fp_mode=opts.fp_mode, publish=True, start_delay=start_delay,
                                                     intervals=int(opts.intervals), **req))
        wait(future.done, "the planner", 600.0)
        res.plan_wall = time.perf_counter() - t0
        plan, t_start = _accept_plan(future.result(), res)
        t_zero, t_end = t_start - start_delay, t_start + plan.t_e + opts.hold
        bar = Progress(t_zero, t_end)
        # sim time from now, as the wall time: the stamps are system time in realtime, and lockstep sim
        # time stands at the planner's stamping until the plan arrives
        t0, clock0 = time.perf_counter(), time.time() if opts.realtime else t_zero
        interrupted = False
        try:
            def progressed() -> bool:
                bar.update(clock[0], _phase(clock[0], t_start, plan.t_e))
                return clock[0] >= t_end

            wait(progressed, "the execution", 60.0 + 20.0 * t_end)
        except DemoInterrupted:
            interrupted = True
        bar.done()
        res.exec_wall = time.perf_counter() - t0
        res.sim_time = clock[0] - clock0
        if interrupted:  # controllers off, then zero velocity to both arms, recorded
            procs.stop(["admittance_left", "admittance_right"])
            pubs = [node.create_publisher(Float64MultiArray, f"/{s}/forward_velocity_controller/commands", 10)
                    for s in SIDES]
            for _ in range(5):
                for p in pubs:
                    p.publish(Float64MultiArray(data=[0.0] * 6))
                ex.spin_once(timeout_sec=0.01)
        procs.stop(["recorder_node"])
        if interrupted:
            raise DemoInterrupted(f"interrupted at t = {res.sim_time:.2f} s; robots stopped, {res.bag} finalised")
        return plan
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        procs.close()


# ----------------------------------------------------------------------------- entry point
def run_demo(opts: DemoOptions) -> DemoResult:
    """Plan, execute, record and analyse one grasp (see the module doc).

    Raises
    ------
    DualGraspError
        Bad input (before any node starts), a planner failure or a node that exited.
    DemoInterrupted
        SIGINT/SIGTERM during the run (the MCAP is finalised first).
    """
    from dual_grasp.analysis.report import write_report
    from dual_grasp.analysis.run import compute_metrics, load_run
    from dual_grasp.analysis.run_plots import plot_run

    t_wall = time.perf_counter()
    if opts.path is not None and not opts.path.is_file():
        raise ConfigError("--path", f"{opts.path} is not a file")
    if opts.scene is not None and not opts.scene.is_file():
        raise ConfigError("--scene", f"{opts.scene} is not a file")
    if opts.hold < 0:
        raise ConfigError("--hold", f"must be >= 0 s, got {opts.hold}")
    if opts.video and opts.processes:
        raise ConfigError("--video", "is supported in one process only; drop --processes")
    req = _request_fields(opts)
    ros_environment()
    opts.out.mkdir(parents=True, exist_ok=True)
    res = DemoResult(out=opts.out, plan_file=opts.out / "plan.json", bag=opts.out / "run.mcap")
    for stale in (res.bag, res.plan_file, opts.out / "run.mp4"):
        stale.unlink(missing_ok=True)
    start_delay = load_gains().presqueeze_time + START_MARGIN["realtime" if opts.realtime else "lockstep"]
    params = write_params(opts, res.bag, start_delay)
    frames = None
    if opts.video:
        from dual_grasp.sim.render import QposFrames

        frames = QposFrames(VIDEO_FPS)
    with _stop_on_signals() as stop:
        if opts.processes:
            plan = _run_processes(opts, params, req, start_delay, res, stop)
        else:
            plan = _run_in_process(opts, params, req, start_delay, res, stop, frames)
    if opts.processes:
        from dual_grasp.recording.bag import read_bag

        res.recorded = {k: len(v) for k, v in read_bag(res.bag).messages.items()}
    data = load_run(res.bag, plan)
    res.metrics = compute_metrics(data)
    res.plots = plot_run(data, opts.out)
    res.report = write_report(res.metrics, str(res.bag), res.plots, opts.out)
    if frames is not None and frames.qpos:
        from dual_grasp.sim.render import render_video

        res.video = render_video(frames.model, frames.qpos, VIDEO_FPS, opts.out / "run.mp4")
    res.total_wall = time.perf_counter() - t_wall
    return res


def summary_table(res: DemoResult) -> str:
    """The run's rows of Tables 1-3, slip, friction cone and speed as fixed-width text."""
    m = res.metrics
    p = m.planned
    fmt = lambda x, f=".3f": "-" if x is None else format(x, f)  # noqa: E731
    lines = [
        f"run {res.out}: {m.motion}, {m.fp_mode} f_p, {p.friction_model} friction model",
        f"Table 1   |rd|max {m.rd_max:.2f} m/s (plan {p.rd_max:.2f})   |rdd|max {m.rdd_max:.2f} m/s² "
        f"(plan {p.rdd_max:.2f})   |w|max {m.omega_max:.2f} rad/s (plan {p.omega_max:.2f})   "
        f"|wd|max {m.omegad_max:.2f} rad/s² (plan {p.omegad_max:.2f})",
        f"Table 2   t_e {m.t_e:.3f} s (achieved {fmt(m.t_e_achieved)} s)   f_p(0) {p.fp_0:.1f} N   "
        f"f_p,max {p.fp_max:.1f} N   f_p,med {p.fp_med:.1f} N (measured {fmt(m.fp_meas_med, '.1f')} N)",
        "Table 3   palm   eps_max %  eps_med %  slip mm  slip deg  max fT/(mu fN)  outside cone",
    ]
    for side, q in m.palms.items():
        lines.append(f"          {side:<6} {q.eps_max:+9.2f} {q.eps_med:+10.2f} {fmt(q.slip_mm):>8} "
                     f"{fmt(q.slip_deg):>9} {q.friction_max:15.3f} {q.outside_cone:6d} / {q.samples}")
    inside = all(q.outside_cone == 0 for q in m.palms.values()) and len(m.palms) == 2
    lines += [
        f"friction cone: {'inside at every sample' if inside else 'VIOLATED'}; controller aborts: {m.aborts}",
        f"speed     {res.realtime_factor:.2f}x real time ({res.sim_time:.2f} s sim in {res.exec_wall:.2f} s wall); "
        f"planning {res.plan_wall:.1f} s; total {res.total_wall:.1f} s",
    ]
    if res.published:
        lost = {k: v - res.recorded.get(k, 0) for k, v in res.published.items() if v != res.recorded.get(k, 0)}
        lines.append("recording: " + ("no message lost" if not lost else f"LOST {lost}") +
                     f" ({sum(res.recorded.values())} messages)")
    return "\n".join(lines)
