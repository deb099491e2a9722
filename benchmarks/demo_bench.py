"""Demo benchmark (issues 5 and 6): ``dual-grasp demo`` wall time, recording loss, lockstep and realtime speed.

Prints the machine, then
- ``dual-grasp demo --motion 6d1`` in lockstep, end to end (planning, execution, recording, analysis) as a
  subprocess: median of ``--runs`` wall times (target ≤ 60 s), real-time factor of the execution, and per
  topic the messages published vs recorded (target: no loss);
- the closed loop over ROS topics in lockstep without recorder (fake_hardware_node + two admittance_nodes,
  one EventsExecutor): sim seconds per wall second (target ≥ 2×) and per CPU second of this process (what
  it reaches on an otherwise idle core: the machine is shared);
- realtime mode: the fake hardware's 500 Hz wall-clock step period, mean and p99 |error| (target ≤ 0.6 ms).

    PYTHONPATH=. python benchmarks/demo_bench.py [--runs 3] [--motion 6d1]
"""

from __future__ import annotations

import argparse
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_bench import machine  # noqa: E402


def bench_demo(motion: str, runs: int) -> None:
    walls, rts, last = [], [], None
    for k in range(runs):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "dual_grasp.cli", "demo", "--motion", motion, "--out", d],
                                 capture_output=True, text=True, check=True).stdout
            walls.append(time.perf_counter() - t0)
            rts.append(float(re.search(r"speed\s+([\d.]+)x real time", out).group(1)))
            last = out
            print(f"  run {k + 1}: {walls[-1]:.1f} s wall, execution {rts[-1]:.2f}x real time", flush=True)
    print(f"demo {motion} lockstep end to end: median {statistics.median(walls):.1f} s wall (target <= 60 s), "
          f"execution median {statistics.median(rts):.2f}x real time (with the recorder in the loop)")
    print("summary of the last run:\n" + "\n".join("  " + ln for ln in last.splitlines() if not ln.startswith("  ")))


def bench_counts(motion: str) -> None:
    from dual_grasp.app.demo import DemoOptions, run_demo

    with tempfile.TemporaryDirectory() as d:
        res = run_demo(DemoOptions(out=Path(d), motion=motion))
    print(f"{'topic':<48}{'published':>10}{'recorded':>10}")
    for topic, n in sorted(res.published.items()):
        print(f"{topic:<48}{n:>10}{res.recorded.get(topic, 0):>10}")
    lost = sum(n - res.recorded.get(t, 0) for t, n in res.published.items())
    print(f"lost: {lost}")


def _nodes(mode: str, with_hardware: bool = True):
    import rclpy
    from builtin_interfaces.msg import Time
    from dual_grasp_msgs.msg import GraspPlan
    from rclpy.parameter import Parameter

    from dual_grasp.app.closed_loop import hold_plan
    from dual_grasp.model.scene import load_scene
    from dual_grasp.nodes.admittance_node import AdmittanceNode
    from dual_grasp.nodes.convert import plan_to_msg
    from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode
    from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC

    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=10.0)
    lock = mode == "lockstep"
    ctrls = [AdmittanceNode([Parameter("side", value=s), Parameter("trigger", value="joint_states"),
                             Parameter("watchdog", value=not lock), Parameter("state_decimation", value=5)],
                            name=f"admittance_{s}")
             for s in ("left", "right")]
    hw = FakeHardwareNode([Parameter("mode", value=mode)]) if with_hardware else None
    probe = rclpy.create_node("bench_probe")
    pub = probe.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
    t_end = time.monotonic() + 30.0
    while pub.get_subscription_count() < 3 and time.monotonic() < t_end:  # the hardware may be another process
        time.sleep(0.05)
    # s = 0 after the pre-squeeze: at 3.2 s sim time in lockstep; in realtime every node is on the system clock
    start = 3.2 if lock else time.time() + 6.0  # (1.4 MB to three readers: up to 2 s here)
    sec, nsec = divmod(round(start * 1e9), 1_000_000_000)
    pub.publish(plan_to_msg(plan, Time(sec=sec, nanosec=nsec)))
    return hw, [*ctrls, *([hw] if hw else []), probe]


def bench_lockstep(sim_seconds: float = 6.0) -> None:
    import rclpy
    from rclpy.experimental import EventsExecutor

    rclpy.init()
    try:
        hw, nodes = _nodes("lockstep")
        ex = EventsExecutor()
        for n in nodes:
            ex.add_node(n)
        while hw.sim is None or hw.sim.t < 0.1 or any(c.ctrl.ref is None for c in nodes[:2]):
            ex.spin_once(timeout_sec=0.05)
        t0, c0, s0 = time.perf_counter(), time.process_time(), hw.sim.t
        done = hw.pause_at(s0 + sim_seconds)  # as the demo runs it: the executor loops in C++
        while not done.done():
            ex.spin_until_future_complete(done, timeout_sec=1.0)
        wall, cpu, sim = time.perf_counter() - t0, time.process_time() - c0, hw.sim.t - s0
        print(f"lockstep over ROS topics (no recorder): {sim / wall:.2f}x real time wall, {sim / cpu:.2f}x per CPU "
              f"second ({sim:.1f} s sim: pre-squeeze + hold; target >= 2x); load average {os.getloadavg()[0]:.2f}")
        for n in nodes:
            n.destroy_node()
    finally:
        rclpy.try_shutdown()


def bench_realtime(seconds: float = 6.0, runs: int = 3) -> None:
    """fake_hardware_node (realtime) as its console script, both controllers in this process; the node
    reports its own step-loop period statistics on shutdown ("realtime loop: ..." in its log)."""
    import signal

    import rclpy
    from rclpy.experimental import EventsExecutor

    lines = []
    domain = int(os.environ["ROS_DOMAIN_ID"])
    for k in range(runs):
        # a domain per run: the graph may still list the last run's (killed) hardware as a plan reader
        os.environ["ROS_DOMAIN_ID"] = str((domain + k) % 200 + 1)
        with tempfile.TemporaryFile("w+") as log:
            hw_proc = subprocess.Popen([str(Path(sys.executable).parent / "fake_hardware_node"), "--ros-args",
                                        "-p", "mode:=realtime"], stdout=log, stderr=subprocess.STDOUT)
            rclpy.init()
            try:
                _, nodes = _nodes("realtime", with_hardware=False)
                ex = EventsExecutor()
                for n in nodes:
                    ex.add_node(n)
                t_end = time.monotonic() + 30.0  # start-up, plan transfer, scene build
                while any(n._q is None for n in nodes[:2]) and time.monotonic() < t_end:
                    ex.spin_once(timeout_sec=0.05)
                t_end = time.monotonic() + seconds
                while time.monotonic() < t_end:
                    ex.spin_once(timeout_sec=0.05)
                states = {f"{n.ctrl.state.name} ({n.ctrl.reason})" for n in nodes[:2]}
                hw_proc.send_signal(signal.SIGINT)
                hw_proc.wait(20)
                for n in nodes:
                    n.destroy_node()
            finally:
                rclpy.try_shutdown()
            log.seek(0)
            line = next((ln for ln in log.read().splitlines() if "realtime loop:" in ln), "no report")
            lines.append(line.split("realtime loop: ", 1)[-1] + f"; controllers {sorted(states)}")
    p99 = [float(re.search(r"p99 ([\d.]+) ms", ln).group(1)) for ln in lines if "p99" in ln]
    for ln in lines:
        print(f"  realtime run: {ln}")
    print(f"realtime 500 Hz (fake_hardware_node in its own process | both controllers in another): median p99 "
          f"period error {statistics.median(p99) if p99 else float('nan'):.3f} ms over {len(p99)} runs "
          f"(target <= 0.6 ms); load average {os.getloadavg()[0]:.2f}")


def bench_realtime_processes(motion: str, runs: int) -> None:
    """``dual-grasp demo --realtime --processes``: every node its console script, on the system clock, as
    with the robots; does the box stay put, how well the forces track, and the simulator's period."""
    rows = []
    for k in range(runs):
        with tempfile.TemporaryDirectory() as d:
            run = subprocess.run([sys.executable, "-m", "dual_grasp.cli", "demo", "--motion", motion, "--out", d,
                                  "--realtime", "--processes"], capture_output=True, text=True)
            if run.returncode not in (0, 3):  # 3: ran, the box was not held (the verdict says why)
                raise RuntimeError(f"demo --realtime --processes exited {run.returncode}: {run.stderr[-2000:]}")
            out = run.stdout
            log = (Path(d) / "logs" / "fake_hardware_node.log").read_text(encoding="utf-8")
            report = (Path(d) / "report.md").read_text(encoding="utf-8")
            why = re.findall(r"^\| ([-\d.]+) \| (\w+) \| ABORTED \| (.*) \|$", report, re.M)
        palms = re.findall(r"^\s+(left|right)\s+([-+\d.]+)\s+([-+\d.]+)\s+([\d.]+)\s+([\d.]+)", out, re.M)
        aborts = int(re.search(r"controller aborts: (\d+)", out).group(1))
        p99 = float(re.search(r"realtime loop: .*p99 ([\d.]+) ms", log).group(1))
        row = {"slip_mm": max(float(p[3]) for p in palms), "slip_deg": max(float(p[4]) for p in palms),
               "eps_med": max(abs(float(p[2])) for p in palms), "eps_max": max(abs(float(p[1])) for p in palms),
               "aborts": aborts, "p99": p99, "held": run.returncode == 0}
        rows.append(row)
        print(f"  run {k + 1}: box held {'yes' if row['held'] else 'NO'}, palm-to-box {row['slip_mm']:.2f} mm / "
              f"{row['slip_deg']:.2f} deg, |eps_med| "
              f"{row['eps_med']:.2f} %, |eps_max| {row['eps_max']:.1f} %, aborts {aborts}, simulator p99 {p99:.3f} ms"
              + "".join(f"; {side} aborted at t = {t} s: {reason}" for t, side, reason in why), flush=True)
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    print(f"demo {motion} --realtime --processes: median palm-to-box {med['slip_mm']:.2f} mm / {med['slip_deg']:.2f} "
          f"deg, |eps_med| {med['eps_med']:.2f} %, |eps_max| {med['eps_max']:.1f} %, "
          f"aborts {sum(r['aborts'] for r in rows)} in {runs} runs, box held in {sum(r['held'] for r in rows)} of "
          f"{runs}, simulator p99 period error {med['p99']:.3f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="demo runs for the median wall time")
    ap.add_argument("--motion", default="6d1", help="shipped motion")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    bench_lockstep()
    bench_realtime(runs=5)
    bench_realtime_processes(args.motion, args.runs)
    bench_counts(args.motion)
    bench_demo(args.motion, args.runs)


if __name__ == "__main__":
    main()
