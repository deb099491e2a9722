"""``dual-grasp demo --processes``: each node as its console script, talking over DDS on localhost.

With a mass change the re-plan is requested once the controllers' states pass its time; their reasons tell
when they switched (a refusal is only in their logs, ``logs/admittance_<side>.log``).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import TYPE_CHECKING

from dual_grasp.app.demo_types import (
    DemoInterrupted,
    DemoOptions,
    DemoResult,
    accept_plan,
    replan_end,
    replan_line,
)
from dual_grasp.app.processes import RT_PRIORITY, NodeProcesses
from dual_grasp.app.progress import Progress, phase
from dual_grasp.app.request import PlanRequest, request_msg
from dual_grasp.errors import DualGraspError
from dual_grasp.model.scene import SIDES
from dual_grasp.sim.faults import Fault, FaultSchedule
from dual_grasp.topics import CLOCK_TOPIC, OBJECT_POSE_TOPIC, command_topic, joint_states_topic, state_topic

if TYPE_CHECKING:
    from dual_grasp.sim.simulator import MassChange


SILENT_RUN = 10.0  # s of wall time without a controller state that end a run (the states come at 100 Hz)


def pause(procs: NodeProcesses, faults: list[Fault], t: float) -> threading.Timer:
    """``pause`` faults of one duration: SIGSTOP their arms' controllers now (plan time ``t``, s) and SIGCONT them
    together ``duration`` later, from a timer thread; prints both, with the pause as it was (the timer may fire
    late on a loaded host). Two of them are two controllers stalled together. Returns the timer, for the run's
    end to cancel (it must not continue controllers that the end froze)."""
    names = [f"admittance_{f.side}" for f in faults]
    specs = ", ".join(f.spec for f in faults)
    procs.pause(names)
    t0 = time.monotonic()
    print(f"fault {specs}: {', '.join(names)} paused (SIGSTOP) at t = {t:.3f} s", file=sys.stderr)

    def resume() -> None:
        procs.resume(names)
        print(f"fault {specs}: {', '.join(names)} continued (SIGCONT) after {1e3 * (time.monotonic() - t0):.1f} ms",
              file=sys.stderr)

    timer = threading.Timer(faults[0].duration, resume)
    timer.daemon = True
    timer.start()
    return timer


def run_processes(opts: DemoOptions, params: FsPath, req: PlanRequest, start_delay: float,
                   res: DemoResult, stop: threading.Event,
                   replan: tuple[MassChange, PlanRequest] | None = None) -> object:
    import rclpy
    from dual_grasp_msgs.msg import AdmittanceState
    from dual_grasp_msgs.srv import PlanGrasp
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Float64MultiArray

    from dual_grasp.control.supervisor import SWITCHED
    from dual_grasp.nodes._runner import sched_fifo
    from dual_grasp.nodes.convert import seconds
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
    procs = NodeProcesses(params, opts.out / "logs", priorities)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("demo")
    try:
        # the run's clock from the controllers' states (100 Hz), not /clock (500 Python callbacks a second)
        clock = [0.0]
        switched: dict[str, list[float]] = {s: [] for s in SIDES}  # s, the stamps each controller switched at

        def on_state(m: AdmittanceState) -> None:
            clock[0] = max(clock[0], seconds(m.header.stamp))
            if m.reason.startswith(SWITCHED):
                stamp = float(m.reason[len(SWITCHED):].split(" ", 1)[0])
                if stamp not in switched[m.side]:
                    switched[m.side].append(stamp)

        for s in SIDES:
            node.create_subscription(AdmittanceState, state_topic(s), on_state, 10)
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

        recorded = [OBJECT_POSE_TOPIC, CLOCK_TOPIC] + [f(s) for s in SIDES
                                                       for f in (joint_states_topic, command_topic, state_topic)]
        wait(lambda: client.service_is_ready() and all(node.count_subscribers(t) >= 1 for t in recorded),
             "the nodes and the recorder to connect", 60.0)
        t0 = time.perf_counter()
        future = client.call_async(request_msg(req))
        wait(future.done, "the planner", 600.0)
        res.plan_wall = time.perf_counter() - t0
        plan, t_start = accept_plan(future.result(), res)
        t_zero, t_end = t_start - start_delay, t_start + plan.t_e + opts.hold
        bar = Progress(t_zero, t_end)
        # sim time from now, as the wall time: the stamps are system time in realtime, and lockstep sim
        # time stands at the planner's stamping until the plan arrives
        t0, clock0 = time.perf_counter(), time.time() if opts.realtime else t_zero
        interrupted = False
        faults = FaultSchedule.from_specs(list(opts.faults)).faults
        kills = [(f.t, f.side) for f in faults if f.kind == "kill"]
        pauses = [f for f in faults if f.kind == "pause"]
        timers: list[threading.Timer] = []  # the pauses' SIGCONTs
        try:
            asked: list = []  # the re-plan's (future, sim time of the request), once asked

            def progressed() -> bool:
                bar.update(clock[0], phase(clock[0], t_start, plan.t_e))
                if replan is not None and not asked and clock[0] - t_start >= replan[0].t:
                    asked.append((client.call_async(request_msg(replan[1])), clock[0]))
                # kill and pause (realtime only) on the wall clock, which the stamps are: the newest controller
                # state this normal-priority process has taken may be 0.7 s old while the realtime nodes starve it
                t_now = time.time() - t_start
                for t_kill, side in [k for k in kills if t_now >= k[0]]:
                    kills.remove((t_kill, side))
                    t_now = time.time() - t_start
                    procs.kill(f"admittance_{side}")
                    print(f"fault kill:{side}@{t_kill:g}: admittance_{side} killed (SIGKILL) at t = "
                          f"{t_now:.3f} s", file=sys.stderr)
                due = [f for f in pauses if t_now >= f.t]
                for d in dict.fromkeys(f.duration for f in due):
                    timers.append(pause(procs, [f for f in due if f.duration == d], time.time() - t_start))
                pauses[:] = [f for f in pauses if f not in due]
                now = time.monotonic()
                if clock[0] > seen[0]:
                    seen[:] = [clock[0], now]
                elif now - seen[1] > SILENT_RUN:  # alive but silent (a hung simulator): do not wait for ever
                    raise DualGraspError(f"no controller state for {SILENT_RUN:g} s at t = {clock[0] - t_start:.3f} "
                                         f"s (the simulator or a controller hangs: see {opts.out / 'logs'})")
                # a re-plan that ends later than the running plan: the run (and its hold) ends after it
                return clock[0] >= max([t_end] + [replan_end(f, opts.hold) for f, _ in asked if f.done()])

            seen = [clock[0], time.monotonic()]  # the newest controller state's stamp, and when it came
            wait(progressed, "the execution", 60.0 + 20.0 * (t_end - t_zero))
        except DemoInterrupted:
            interrupted = True
        bar.done()
        for timer in timers:  # a pause still running ends with the run: its SIGCONT would undo the freeze below
            timer.cancel()
        res.exec_wall = time.perf_counter() - t0
        res.sim_time = clock[0] - clock0
        if interrupted:  # controllers off, then zero velocity to both arms, recorded
            procs.stop(["admittance_left", "admittance_right"])
            pubs = [node.create_publisher(Float64MultiArray, command_topic(s), 10)
                    for s in SIDES]
            for _ in range(5):
                for p in pubs:
                    p.publish(Float64MultiArray(data=[0.0] * 6))
                ex.spin_once(timeout_sec=0.01)
        if opts.realtime:
            # the realtime nodes leave the recorder the kernel's reserve for normal-priority work, and it falls
            # seconds behind (README, "Lockstep and realtime speed"): with the controllers frozen and the simulator
            # stopped (its loop statistics taken before any pause) it writes what its subscriptions still hold
            procs.pause([n for n in procs.procs if n not in ("recorder_node", "fake_hardware_node")])
            procs.stop(["fake_hardware_node"])
        procs.stop(["recorder_node"])
        if replan is not None:
            res.replan = replan_line(replan, asked, switched, t_start, res)
        if interrupted:
            raise DemoInterrupted(f"interrupted at t = {res.sim_time:.2f} s; robots stopped, {res.bag} finalised")
        return plan
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        procs.close()
