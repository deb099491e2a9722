"""Clean stops under traffic: the by-hand graph (config/by_hand.yaml) SIGINTed mid-run, round after round.

Each round starts the five nodes as console scripts, asks for a plan with ``dual-grasp request``, waits
until both controllers execute it (500 Hz traffic on every topic), sends SIGINT (or SIGTERM, alternating)
to every node at once, and checks each exit: code 0, no traceback, no FATAL in its log. Before the
runner handled the signals itself, 3 of 8 such stops crashed (rclpy's handler shut the context down
under running callbacks). Prints the clean stops per node and the time each took to stop (median, max).

Run: ``.venv/bin/python benchmarks/shutdown_bench.py [--rounds 8]``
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

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from dual_grasp.resources import config_path  # noqa: E402

BIN = Path(sys.executable).parent
NODES = {"recorder": ["recorder_node"], "hw": ["fake_hardware_node"],
         "left": ["admittance_node", "-r", "__node:=admittance_left"],
         "right": ["admittance_node", "-r", "__node:=admittance_right"], "planner": ["planner_node"]}


def one_round(work: Path, sig: int, rng: random.Random) -> dict[str, tuple[bool, float, str]]:
    """Start, plan, stop mid-execution; per node (clean, seconds to stop, what went wrong)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(rng.randint(1, 200)))
    procs = {}
    for name, (script, *extra) in NODES.items():
        with open(work / f"{name}.log", "wb") as log:
            procs[name] = subprocess.Popen([str(BIN / script), "--ros-args", "--params-file",
                                            str(config_path("by_hand.yaml")), *extra, *(
                                                ["-p", "intervals:=12"] if name == "planner" else [])],
                                           stdout=log, stderr=subprocess.STDOUT, cwd=work, env=env)
    try:
        subprocess.run([str(BIN / "dual-grasp"), "request", "--motion", "6d1", "--timeout", "120"], env=env,
                       check=True, capture_output=True, timeout=180)
        end = time.monotonic() + 120
        while not all("EXECUTING" in (work / f"{s}.log").read_text() for s in ("left", "right")):
            if time.monotonic() > end:
                raise RuntimeError("the controllers never executed the plan")
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 1.0))  # somewhere in the motion
        t0 = time.monotonic()
        for p in procs.values():
            p.send_signal(sig)
        out = {}
        for name, p in procs.items():
            try:
                code = p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
                code = p.wait()
            text = (work / f"{name}.log").read_text(errors="replace")
            bad = [w for w in ("Traceback", "FATAL") if w in text]
            why = f"exit {code}" if code != 0 else ", ".join(bad)
            out[name] = (code == 0 and not bad, time.monotonic() - t0, why)
        return out
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=8)
    args = ap.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    rng = random.Random(1)
    results: dict[str, list[tuple[bool, float, str]]] = {n: [] for n in NODES}
    for k in range(args.rounds):
        sig = signal.SIGINT if k % 2 == 0 else signal.SIGTERM
        with tempfile.TemporaryDirectory() as d:
            for name, r in one_round(Path(d), sig, rng).items():
                results[name].append(r)
        print(f"round {k + 1}/{args.rounds} ({signal.Signals(sig).name}): " +
              ", ".join(f"{n} {'ok' if r[-1][0] else 'FAILED (' + r[-1][2] + ')'}" for n, r in results.items()),
              flush=True)
    print(f"\nclean stops under traffic, {args.rounds} rounds (SIGINT and SIGTERM alternating):")
    for name, rs in results.items():
        times = [t for _, t, _ in rs]
        clean = sum(ok for ok, _, _ in rs)
        print(f"  {name:<8} {clean}/{len(rs)} clean; stop time median {statistics.median(times):.2f} s, "
              f"max {max(times):.2f} s")


if __name__ == "__main__":
    main()
