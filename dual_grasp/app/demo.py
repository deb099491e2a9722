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

With ``mass_change`` (``FACTOR@T``) the simulator scales the box's mass and inertia by FACTOR at T s after s = 0;
as soon as its clock passes T the demo asks ``/planner/plan_grasp`` for a re-plan from the running plan's state at
T + :data:`~dual_grasp.app.demo_types.REPLAN_REACTION` for the new mass (``replan_at``, ``scene_yaml``), the
controllers switch to it at its stamp, and ``DemoResult.replan`` says when it was solved and switched. A heavier
box needs a robust first plan (``robust``): a nominal plan's squeeze sits just above the friction need and f_p
cannot jump, so the re-plan would be refused; without it such a run is refused up front.

SIGINT/SIGTERM during a run: the controllers are stopped (zero velocity commanded and recorded),
the MCAP is finalised, and the run ends with :class:`DemoInterrupted`.
"""

from __future__ import annotations

import os
import random
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path as FsPath

import yaml

from dual_grasp.app.across_processes import run_processes
from dual_grasp.app.demo_types import (
    REPLAN_REACTION,
    START_MARGIN,
    STATE_DECIMATION,
    VIDEO_FPS,
    DemoOptions,
    DemoResult,
)
from dual_grasp.app.in_process import run_in_process
from dual_grasp.app.request import PlanRequest
from dual_grasp.control.gains import load_gains
from dual_grasp.errors import ConfigError
from dual_grasp.model.path import load_path, motion_path
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.sim.driver import fidelity_profile, wrench_frame
from dual_grasp.sim.faults import FaultSchedule
from dual_grasp.sim.simulator import MassChange

PROCESS_FAULTS = {
    "kill": "a controller process of its own to kill; a lockstep simulator would wait for it forever",
    "pause": "a controller process of its own to stop; a lockstep simulator would wait for it",
}
"""Faults that act on a controller's process, and why they need ``--realtime --processes``."""


def ros_environment() -> None:
    """DDS on loopback and a random domain unless the user chose them (before ``rclpy.init``)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))


def _plan_request(opts: DemoOptions, start_delay: float) -> PlanRequest:
    """Validate the inputs before any node starts; the PlanGrasp request of the run."""
    load_scene(opts.scene)  # raises ConfigError naming the bad key
    if opts.path is not None:
        load_path(opts.path)
    else:
        motion_path(opts.motion or "")
    return PlanRequest(motion="" if opts.path is not None else opts.motion or "", path=opts.path,
                       fp_mode=opts.fp_mode, start_delay=start_delay, intervals=int(opts.intervals),
                       robust=opts.robust)


def mass_change(opts: DemoOptions) -> MassChange | None:
    """The run's ``--mass-change``, checked (ConfigError naming the flag)."""
    change = MassChange.parse(opts.mass_change, "--mass-change")
    if change is None:
        return None
    if change.factor > 1.0 and not opts.robust:
        raise ConfigError("--mass-change", f"a box {change.factor - 1:.0%} heavier needs --robust: a nominal plan's "
                                           "squeeze cannot hold it, nor can a re-plan raise it at once")
    return change


def replan_request(opts: DemoOptions, change: MassChange, fp_mode: str) -> PlanRequest:
    """The PlanGrasp re-plan after ``change``: from the running plan's state REPLAN_REACTION s after it, for the
    scene with the box's mass (and an explicit inertia) scaled by the change's factor."""
    doc = yaml.safe_load(FsPath(load_scene(opts.scene).source).read_text(encoding="utf-8"))
    box = doc["box"]
    box["mass"] = float(box["mass"]) * change.factor
    if box.get("inertia") is not None:
        box["inertia"] = [[float(x) * change.factor for x in row] for row in box["inertia"]]
    reaction = REPLAN_REACTION["processes" if opts.processes else "realtime" if opts.realtime else "lockstep"]
    return PlanRequest(fp_mode=fp_mode, scene_yaml=yaml.safe_dump(doc, sort_keys=False),
                       replan_at=change.t + reaction)


def write_params(opts: DemoOptions, bag: FsPath, start_delay: float) -> FsPath:
    """The run's params.yaml for every node (``--ros-args --params-file``)."""
    scene = str(opts.scene.resolve()) if opts.scene else ""
    lockstep = not opts.realtime  # lockstep: sim time everywhere; realtime: the system clock, as on the robots
    params = {
        "planner_node": {"scene_file": scene, "fp_mode": opts.fp_mode, "intervals": int(opts.intervals),
                         "start_delay": start_delay, "use_sim_time": lockstep},
        # in one process the controllers and the recorder share the stepping thread: no RT priority or
        # polling there (they would starve it); in a process of its own the node's defaults apply
        # nothing streamed before the plan: the 500 Hz loops at SCHED_FIFO would starve the planner and the recorder
        "fake_hardware_node": {"mode": "realtime" if opts.realtime else "lockstep", "scene_file": scene,
                               "fidelity": opts.fidelity, "seed": int(opts.seed), "fault": ",".join(opts.faults),
                               "mass_change": opts.mass_change.strip(),
                               "stream_at_rest": False,
                               # no polling before the deadlines: at SCHED_FIFO it takes from the normal-priority
                               # work (recorder, kernel) that the kernel's fair server then runs in bursts of up to
                               # 50 ms above every realtime thread (realtime_bench, quiet VM: 2 of 8 runs held,
                               # worst lateness median 24.6 ms, against 0 of 8 and 36.1 ms polling 0.2 ms)
                               "spin_wait": 0.0,
                               **({} if opts.processes else {"realtime_priority": 0})},
        # the controllers step on the simulator's readings and stamps in both modes (no /clock needed). Their
        # silence watchdog is for separate processes: the lockstep simulator waits for them, and in one
        # process the demo pauses the simulator to close the recording
        # the wrench frame_id the fake hardware's profile declares (the controllers' frame check)
        **{f"admittance_{side}": {"side": side, "scene_file": scene, "trigger": "joint_states",
                                  "watchdog": opts.realtime and opts.processes, "state_decimation": STATE_DECIMATION,
                                  "wrench_frame": wrench_frame(opts.fidelity, side).removeprefix(f"{side}_")}
           for side in SIDES},
        "recorder": {"output": str(bag.resolve()), "use_sim_time": lockstep},
    }
    f = opts.out / "params.yaml"
    f.write_text(yaml.safe_dump({k: {"ros__parameters": v} for k, v in params.items()}, sort_keys=False),
                 encoding="utf-8")
    return f


@contextmanager
def _stop_on_signals() -> Iterator[threading.Event]:
    stop = threading.Event()
    old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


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
    start_delay = load_gains().presqueeze_time + START_MARGIN["realtime" if opts.realtime else "lockstep"]
    req = _plan_request(opts, start_delay)  # bad input ends here, before anything is written
    change = mass_change(opts)
    fidelity_profile(opts.fidelity, opts.seed)
    faults = FaultSchedule.from_specs(list(opts.faults))
    for kind, why in PROCESS_FAULTS.items():
        if any(f.kind == kind for f in faults.faults) and not (opts.processes and opts.realtime):
            raise ConfigError("--fault", f"{kind} needs --realtime --processes ({why})")
    ros_environment()
    opts.out.mkdir(parents=True, exist_ok=True)
    res = DemoResult(out=opts.out, plan_file=opts.out / "plan.json", bag=opts.out / "run.mcap",
                     fidelity=opts.fidelity, seed=opts.seed, faults=opts.faults)
    for stale in (res.bag, res.plan_file, opts.out / "run.mp4"):
        stale.unlink(missing_ok=True)
    params = write_params(opts, res.bag, start_delay)
    frames = None
    if opts.video:
        from dual_grasp.sim.render import QposFrames

        frames = QposFrames(VIDEO_FPS)
    replan = None if change is None else (change, replan_request(opts, change, opts.fp_mode))
    with _stop_on_signals() as stop:
        if opts.processes:
            plan = run_processes(opts, params, req, start_delay, res, stop, replan)
        else:
            plan = run_in_process(opts, params, req, start_delay, res, stop, frames, replan)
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


