"""Timings the tests used to assert (issue "What a new user hit", item 10), measured here instead.

The tests check behaviour only; this prints the machine and, as medians over ``--runs``:
- the pacer (dual_grasp.sim.pacing) on the real clock: how late ``wait()`` returns after its deadline,
  sleeping and with the last 1.5 ms polled (median, p99, max; and how many returned early: must be 0);
- planner_node: how soon a request that comes while planning is answered "busy", against the solve;
- admittance_node (trigger joint_states, watchdog on): from the last joint reading to the ABORTED state;
- recorder_node: receive minus header stamp of a 500 Hz WrenchStamped stream (median, p99);
- ``dual-grasp demo --realtime`` in one process: wall time of the execution per sim second.
Plan ⇄ GraspPlan conversion speed is benchmarks/convert_bench.py.

    .venv/bin/python benchmarks/timing_bench.py [--runs 5] [--demo-runs 1]
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_bench import machine  # noqa: E402

from dual_grasp.sim.pacing import Pacer  # noqa: E402

MS = 1e-3


def _med(xs: list[float]) -> float:
    return statistics.median(xs)


def bench_pacer(runs: int, waits: int = 500) -> None:
    """Lateness of Pacer.wait() after each deadline on the monotonic clock, ms."""
    for spin in (0.0, 0.0015):
        med, p99, worst, early = [], [], [], 0
        for _ in range(runs):
            p = Pacer(0.002, spin=spin)
            p.wait()
            t0 = time.monotonic_ns()
            late = np.empty(waits)
            for k in range(waits):
                p.wait()
                late[k] = (time.monotonic_ns() - (t0 + (k + 1) * p.period_ns)) * 1e-6
            if p.stats.late:  # deadlines restarted: later ones are not t0 + k·period any more
                late = late[: int(np.argmax(late > 2.0)) or waits]
            early += int(np.sum(late < 0))
            med.append(float(np.median(late)))
            p99.append(float(np.percentile(late, 99)))
            worst.append(float(late.max()))
        print(f"pacer 2 ms, {'sleep only' if spin == 0 else 'last 1.5 ms polled'}: late by median "
              f"{_med(med):.3f} ms, p99 {_med(p99):.3f} ms, max {_med(worst):.2f} ms (medians of {runs} runs of "
              f"{waits} waits); returned early: {early}")


def _spin_until(executor, done: Callable[[], bool], timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.005)
    return done()


def bench_planner_busy(runs: int) -> None:
    """Seconds from sending two PlanGrasp requests (N = 12) to the busy answer and to the plan."""
    import rclpy
    from dual_grasp_msgs.srv import PlanGrasp
    from rclpy.executors import MultiThreadedExecutor

    from dual_grasp.nodes.interfaces import PLAN_SERVICE
    from dual_grasp.nodes.planner_node import PlannerNode

    rclpy.init()
    try:
        planner, client_node = PlannerNode(), rclpy.create_node("timing_bench_client")
        client = client_node.create_client(PlanGrasp, PLAN_SERVICE)
        ex = MultiThreadedExecutor(num_threads=3)
        ex.add_node(planner)
        ex.add_node(client_node)
        client.wait_for_service(timeout_sec=10.0)
        busy_s, plan_s = [], []
        for _ in range(runs):
            t0 = time.perf_counter()
            futures = [client.call_async(PlanGrasp.Request(motion="6d1", intervals=12, publish=False))
                       for _ in range(2)]
            done: dict[int, float] = {}
            end = time.monotonic() + 120
            while len(done) < 2 and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.005)
                for i, f in enumerate(futures):
                    if f.done():
                        done.setdefault(i, time.perf_counter() - t0)
            if len(done) < 2:
                print("planner busy: no answer within 120 s")
                return
            ok = [i for i, f in enumerate(futures) if f.result().success]
            if len(ok) != 1:
                print(f"planner busy: {len(ok)} of 2 planned, expected 1")
                return
            busy_s.append(done[1 - ok[0]])
            plan_s.append(done[ok[0]])
        print(f"planner_node busy answer after {_med(busy_s) * 1e3:.0f} ms, the plan (6d1, N = 12) after "
              f"{_med(plan_s):.2f} s (medians of {runs})")
        ex.shutdown()
        planner.destroy_node()
        client_node.destroy_node()
    finally:
        rclpy.try_shutdown()


def _watchdog_once(gains_file: Path, plan: object) -> float | None:
    """One run: ms from the last of 0.2 s of 500 Hz readings to the ABORTED state, None if it never came."""
    import rclpy
    from builtin_interfaces.msg import Time
    from dual_grasp_msgs.msg import AdmittanceState, GraspPlan
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from dual_grasp.control import State
    from dual_grasp.model.scene import SIDES
    from dual_grasp.nodes.admittance_node import AdmittanceNode
    from dual_grasp.nodes.convert import joint_names, plan_to_msg
    from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC

    def stamp(t: float) -> Time:
        return Time(sec=int(t), nanosec=int(round((t % 1.0) * 1e9)))

    q0 = [float(x) for x in plan.samples.q_left[0]]
    rclpy.init()
    try:
        ctrl = AdmittanceNode([Parameter("side", value="left"), Parameter("trigger", value="joint_states"),
                               Parameter("gains_file", value=str(gains_file))], name="admittance_left")
        probe = rclpy.create_node("timing_bench_probe")
        states: list[tuple[float, AdmittanceState]] = []
        probe.create_subscription(AdmittanceState, "/left/admittance/state",
                                  lambda m: states.append((time.perf_counter(), m)), 10)
        pub_plan = probe.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        pub_js = probe.create_publisher(JointState, "/left/joint_states", qos_profile_sensor_data)
        pub_w = {s: probe.create_publisher(WrenchStamped, f"/{s}/force_torque_sensor_broadcaster/wrench",
                                           qos_profile_sensor_data) for s in SIDES}
        ex = SingleThreadedExecutor()
        ex.add_node(ctrl)
        ex.add_node(probe)
        _spin_until(ex, lambda: pub_js.get_subscription_count() > 0, 10.0)
        pub_plan.publish(plan_to_msg(plan, stamp(10.0)))
        _spin_until(ex, lambda: False, 0.3)
        t, last = 9.5, 0.0  # the plan's pre-squeeze starts at 10 - 0.5 s: the first reading leaves it just enough
        for _ in range(100):  # the controller steps on these readings: it is in its pre-squeeze
            for s in SIDES:
                w = WrenchStamped()
                w.header.stamp = stamp(t)
                w.wrench.force.z = -30.0
                pub_w[s].publish(w)
            js = JointState(name=joint_names("left"), position=q0)
            js.header.stamp = stamp(t)
            pub_js.publish(js)
            last = time.perf_counter()
            _spin_until(ex, lambda: False, 0.002)
            t += 0.002
        aborted = _spin_until(ex, lambda: bool(states) and states[-1][1].state == State.ABORTED, 10.0)
        ctrl.destroy_node()
        probe.destroy_node()
    finally:
        rclpy.try_shutdown()
    return (next(w for w, m in states if m.state == State.ABORTED) - last) / MS if aborted else None


def bench_watchdog(runs: int) -> None:
    """ms from the last joint reading of a fed, joint_states-triggered controller to its ABORTED state."""
    import yaml

    from dual_grasp.app.closed_loop import hold_plan
    from dual_grasp.model.scene import load_scene
    from dual_grasp.resources import config_path

    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=2.0)
    gains = yaml.safe_load(config_path("admittance.yaml").read_text(encoding="utf-8"))
    gains.update(presqueeze_time=0.5, squeeze_ramp_time=0.3)
    with tempfile.TemporaryDirectory() as tmp:
        gains_file = Path(tmp) / "gains.yaml"
        gains_file.write_text(yaml.safe_dump(gains), encoding="utf-8")
        latency = [x for _ in range(runs) if (x := _watchdog_once(gains_file, plan)) is not None]
    if latency:
        print(f"admittance_node watchdog (limit 20 ms): ABORTED {_med(latency):.0f} ms after the last reading "
              f"(median of {len(latency)} of {runs} runs; min {min(latency):.0f}, max {max(latency):.0f} ms)")
    else:
        print("admittance_node watchdog: never aborted within 10 s")


def bench_recorder(runs: int, seconds: float = 1.5) -> None:
    """Receive time minus header stamp (ms) of 500 Hz WrenchStamped messages recorded in one process."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from mcap.reader import make_reader
    from rclpy.parameter import Parameter

    from dual_grasp.nodes.recorder_node import RecorderNode, drain, make_executor

    med, p99, counts = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            out = Path(tmp) / f"r{k}.mcap"
            rclpy.init()
            try:
                node = rclpy.create_node("timing_bench_publisher")
                pub = node.create_publisher(WrenchStamped, "/bench/wrench", 10)

                def tick(node=node, pub=pub) -> None:
                    if pub.get_subscription_count():
                        m = WrenchStamped()
                        m.header.stamp = node.get_clock().now().to_msg()
                        pub.publish(m)

                node.create_timer(0.002, tick)
                rec = RecorderNode(parameter_overrides=[Parameter("output", value=str(out)),
                                                        Parameter("exclude", value=["/rosout", "/parameter_events"])])
                ex = make_executor()
                ex.add_node(node)
                ex.add_node(rec)
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    ex.spin_once(timeout_sec=0.05)
                node.destroy_node()
                drain(ex, rec)
                rec.destroy_node()
            finally:
                rclpy.try_shutdown()
            with open(out, "rb") as fh:
                lat = np.array([(m.log_time - m.publish_time) * 1e-6
                                for _, _, m in make_reader(fh).iter_messages(topics=["/bench/wrench"])])
            if lat.size:
                med.append(float(np.median(lat)))
                p99.append(float(np.percentile(lat, 99)))
            counts.append(int(lat.size))
    if med:
        print(f"recorder_node: receive - stamp median {_med(med):.2f} ms, p99 {_med(p99):.2f} ms; "
              f"{_med(counts):.0f} messages in {seconds} s at 500 Hz (medians of {runs})")


def bench_realtime_demo(runs: int) -> None:
    """``dual-grasp demo --realtime`` in one process (3d1, N = 12): wall s per sim s of the execution."""
    from dual_grasp.app.demo import run_demo
    from dual_grasp.app.demo_types import DemoOptions

    ratio, lost = [], []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            res = run_demo(DemoOptions(out=Path(tmp), motion="3d1", intervals=12, hold=0.2, realtime=True))
        ratio.append(res.exec_wall / res.sim_time)
        lost.append(sum(v - res.recorded.get(k, 0) for k, v in res.published.items()))
    print(f"demo --realtime in one process: {_med(ratio):.3f} wall s per sim s (1.000 = paced exactly), "
          f"{_med(lost):.0f} messages lost (medians of {runs})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per figure (median)")
    ap.add_argument("--demo-runs", type=int, default=1, help="realtime demo runs (about 20 s each)")
    args = ap.parse_args()
    print(f"machine: {machine()}", flush=True)
    bench_pacer(args.runs)
    bench_planner_busy(args.runs)
    bench_watchdog(args.runs)
    bench_recorder(args.runs)
    bench_realtime_demo(args.demo_runs)


if __name__ == "__main__":
    main()
