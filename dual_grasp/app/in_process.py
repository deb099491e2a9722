"""``dual-grasp demo`` in one process: every node on one ``rclpy.experimental.EventsExecutor``.

The executor loops in C++ (``spin_until_future_complete``) until the fake hardware pauses itself at the end
time; progress and signals are handled on a 0.1 s steady timer. With a mass change, the re-plan is requested from
the simulator's step callback at the first step past its time, so the request goes out at a known sim time.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path as FsPath
from typing import TYPE_CHECKING

from dual_grasp import topics
from dual_grasp.app.demo_types import (
    DemoInterrupted,
    DemoOptions,
    DemoResult,
    accept_plan,
    replan_end,
    replan_line,
)
from dual_grasp.app.progress import Progress, phase
from dual_grasp.app.request import PlanRequest, request_msg
from dual_grasp.control.gains import load_gains
from dual_grasp.model.scene import SIDES

if TYPE_CHECKING:
    from dual_grasp.sim.render import QposFrames
    from dual_grasp.sim.simulator import MassChange


def run_in_process(opts: DemoOptions, params: FsPath, req: PlanRequest, start_delay: float,
                    res: DemoResult, stop: threading.Event, frames: QposFrames | None = None,
                    replan: tuple[MassChange, PlanRequest] | None = None) -> object:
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
        future = client.call_async(request_msg(req))
        while not future.done():
            if stop.is_set():
                raise DemoInterrupted("interrupted while planning; nothing executed")
            ex.spin_once(timeout_sec=0.1)
        res.plan_wall = time.perf_counter() - t0
        plan, t_start = accept_plan(future.result(), res)
        t_zero, t_end = t_start - start_delay, t_start + plan.t_e + opts.hold
        bar = Progress(t_zero, t_end)
        hooks = [] if frames is None else [lambda sim: frames.sample(sim.data)]
        asked: list = []  # the re-plan's (future, sim time of the request), once asked
        if replan is not None:
            change, replan_req = replan

            def ask(_sim: object) -> None:
                if not asked and hw.stamp - t_start >= change.t:
                    asked.append((client.call_async(request_msg(replan_req)), hw.stamp))
                    asked[0][0].add_done_callback(extend)

            def extend(answer: Future) -> None:
                """A re-plan that ends later than the running plan: the run (and its hold) ends after it."""
                end = replan_end(answer, opts.hold)
                if end > t_end and not finished.done():
                    hw.pause_at(end).add_done_callback(lambda _: finished.set_result(True))

            hooks.append(ask)
        if hooks:
            def on_step(sim: object) -> None:
                for hook in hooks:
                    hook(sim)

            hw.on_step = on_step
        # The executor loops in C++ until the simulator has paused itself at t_end (True) or a signal
        # came (False): no Python per message; progress and signals on a steady 0.1 s timer (its
        # timeout is not checked while events keep coming).
        finished = Future()
        hw.pause_at(t_end).add_done_callback(lambda _: finished.set_result(True))

        def tick() -> None:
            if hw.sim is not None:
                bar.update(hw.stamp, phase(hw.stamp, t_start, plan.t_e))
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
        if replan is not None:
            res.replan = replan_line(replan, asked, {c.side: c.ctrl.switched_at for c in ctrls}, t_start, res,
                                     {c.side: c.refused for c in ctrls})
        # the readings' topics (the /clock at t = 0 that the node sends on start-up predates the recorder)
        res.published = {topics.CLOCK_TOPIC: hw.published, topics.OBJECT_POSE_TOPIC: hw.published}
        for s in SIDES:
            res.published[topics.contact_wrench_topic(s)] = hw.published
            for topic in (topics.joint_states_topic(s), topics.wrench_topic(s)):
                res.published[topic] = hw.published + hw.resent
        for c in ctrls:
            res.published[topics.command_topic(c.side)] = c.commands_published
            res.published[topics.state_topic(c.side)] = c.states_published
        replanned = bool(asked) and asked[0][0].done() and asked[0][0].result().success
        res.published[topics.PLAN_TOPIC] = 1 + replanned  # the re-plan is published on the plan topic too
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

