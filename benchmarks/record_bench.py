"""Recording at 500 Hz on every fake-hardware topic: published vs recorded counts, drops, size, CPU.

A publisher node (EventsExecutor, 2 ms timer) publishes the 12 topics of the fake hardware and
the two controllers each tick — 2 JointState, 2 F/T WrenchStamped, 2 contact WrenchStamped,
PoseStamped, Clock, 2 Float64MultiArray commands, 2 AdmittanceState — for ``--seconds``; the
``recorder_node`` console script records in another process. Each run waits until the recorder
has subscribed to every topic, publishes, waits 0.5 s, sends SIGINT and reads the finalised
file's statistics. Prints per-topic counts of the last run and the median over ``--runs``.

    .venv/bin/python benchmarks/record_bench.py [--seconds 5] [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 200)))

import rclpy  # noqa: E402
from dual_grasp_msgs.msg import AdmittanceState  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

TOPICS = {"/clock": Clock, "/sim/object_pose": PoseStamped}
for _side in ("left", "right"):
    TOPICS |= {f"/{_side}/joint_states": JointState, f"/{_side}/force_torque_sensor_broadcaster/wrench": WrenchStamped,
               f"/sim/{_side}/contact_wrench": WrenchStamped, f"/{_side}/forward_velocity_controller/commands":
               Float64MultiArray, f"/{_side}/admittance/state": AdmittanceState}


def _sample(cls: type, side: str) -> object:
    if cls is JointState:
        return JointState(name=[f"{side}_j{i}" for i in range(6)], position=[0.1] * 6, velocity=[0.0] * 6)
    if cls is Float64MultiArray:
        return Float64MultiArray(data=[0.0] * 6)
    if cls is AdmittanceState:
        return AdmittanceState(side=side, state_name="EXECUTING")
    return cls()


def one_run(seconds: float, workdir: Path) -> dict:
    out = workdir / f"bench_{time.monotonic_ns()}.mcap"
    exe = Path(sys.executable).with_name("recorder_node")
    cmd = [str(exe), "--ros-args", "-p", f"output:={out}", "-p", "exclude:=[/rosout,/parameter_events]"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    node = rclpy.create_node("bench_publisher")
    pubs = {name: node.create_publisher(cls, name, 100) for name, cls in TOPICS.items()}
    msgs = {name: _sample(cls, name.split("/")[1] if name.count("/") > 1 else "") for name, cls in TOPICS.items()}
    sent = dict.fromkeys(TOPICS, 0)
    ex = EventsExecutor()
    ex.add_node(node)
    t_wait = time.monotonic() + 30
    while not all(p.get_subscription_count() for p in pubs.values()):
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > t_wait or proc.poll() is not None:
            raise RuntimeError("recorder did not subscribe to every topic")
    state = {"ticks": 0}

    def tick() -> None:
        now = node.get_clock().now().to_msg()
        for name, pub in pubs.items():
            m = msgs[name]
            if hasattr(m, "header"):
                m.header.stamp = now
            elif isinstance(m, Clock):
                m.clock = now
            pub.publish(m)
            sent[name] += 1
        state["ticks"] += 1

    timer = node.create_timer(0.002, tick)
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.01)
    timer.cancel()
    elapsed = time.monotonic() - t0
    t_end = time.monotonic() + 0.5
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.01)
    proc.send_signal(signal.SIGINT)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    node.destroy_node()
    with open(out, "rb") as fh:
        summ = make_reader(fh).get_summary()
    by_id = {cid: ch.topic for cid, ch in summ.channels.items()}
    rec = {by_id[cid]: n for cid, n in summ.statistics.channel_message_counts.items()}
    size = out.stat().st_size
    out.unlink()
    return {"sent": sent, "recorded": {k: rec.get(k, 0) for k in TOPICS}, "rate": state["ticks"] / elapsed,
            "size": size, "cpu": usage.ru_utime + usage.ru_stime, "elapsed": elapsed, "rc": proc.returncode}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    rclpy.init()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.runs):
            runs.append(one_run(args.seconds, Path(tmp)))
    rclpy.shutdown()
    last = runs[-1]
    print(f"machine: {platform.node()} {platform.machine()} {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}")
    print(f"{'topic':<48}{'published':>10}{'recorded':>10}{'dropped':>9}   (last run)")
    for k in TOPICS:
        print(f"{k:<48}{last['sent'][k]:>10}{last['recorded'][k]:>10}{last['sent'][k] - last['recorded'][k]:>9}")
    med = statistics.median
    drops = [sum(r["sent"].values()) - sum(r["recorded"].values()) for r in runs]
    total = [sum(r["sent"].values()) for r in runs]
    print(f"\nmedian of {len(runs)} runs of {args.seconds:.0f} s: publish rate {med(r['rate'] for r in runs):.0f} Hz "
          f"x {len(TOPICS)} topics = {med(t / r['elapsed'] for t, r in zip(total, runs, strict=True)):.0f} msg/s; "
          f"dropped {med(drops):.0f} (max {max(drops)}); file {med(r['size'] for r in runs) / 1e6:.2f} MB; "
          f"recorder CPU {med(r['cpu'] for r in runs):.2f} s incl. start-up "
          f"({med(r['cpu'] / (r['elapsed'] + 0.5) for r in runs) * 100:.0f} % of one core); "
          f"exit codes {[r['rc'] for r in runs]}")
    return 0 if max(drops) == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
