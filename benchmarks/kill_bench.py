"""A controller process killed while the box is held: ``dual-grasp demo --realtime --processes --fault kill:SIDE@T``.

The ``kill`` fault of the fault catalogue as the cell would see it: SIGKILL on one controller's process, whose arm
then keeps its last velocity command (the fake hardware's forward_velocity_controller does, as the real one does)
until the other controller finds it silent and stops it through its driver (``hand_back_control``). Per run, from
the recorded bag: the time from the kill until both arms' joint speeds stay below 0.02 rad/s (target 0.5 s; counted
from the time the demo printed for the kill, read on its wall clock, which the realtime stamps are, just before the
SIGKILL; until 2026-12-15 the demo killed and printed on the newest controller state it had taken, which lagged by
up to 0.7 s while the realtime nodes starved it), the largest true contact force of either palm (its norm: an upper
bound of the normal force; target fp_max + 10 N), the palm-to-box motion (target 5 mm), how long the record goes on
after the kill (target 1 s), the exit code (target non-zero) and the verdict's first reason. A run that stops fail-
safe before the kill time (a host stall, README "Lockstep and realtime speed") is reported as not reaching the kill.
Needs a quiet machine.

With ``--pause MS`` the fault is ``pause:SIDE@T+MSms`` instead (SIGSTOP, then SIGCONT MS later: a host that starves
that controller), and side ``both`` pauses both controllers together. A pause may end without any stop (both
controllers alive, the grasp goes on: exit 0 and held is then a pass); what must never happen is both controllers
stopping each other's arm: the ``stopped`` column counts the controllers that called the other's
``hand_back_control`` (from their logs; at most 1).

    python benchmarks/kill_bench.py [--motion 6d1] [--sides left right both] [--at 1.0 3.0] [--repeat 1]
        [--pause MS] [--out runs/kill_bench]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from dual_grasp.analysis.run import load_run  # noqa: E402
from dual_grasp.app.closed_loop import REST_SPEED, stop_time  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402

STOPPED = re.compile(r"controller silent: called \S+ to stop its arm")  # admittance_node, on hand_back_control
KILLED = re.compile(r"(?:killed \(SIGKILL\)|paused \(SIGSTOP\)) at t = ([\d.]+) s")


def run(motion: str, side: str, at: float, out: Path, pause: float | None = None) -> dict:
    """One demo run with the kill (or the pause of ``pause`` ms); its figures from the bag and metrics.json."""
    sides = ["left", "right"] if side == "both" else [side]
    faults = [f"kill:{sd}@{at:g}" if pause is None else f"pause:{sd}@{at:g}+{pause:g}ms" for sd in sides]
    cmd = [str(Path(sys.executable).parent / "dual-grasp"), "demo", "--realtime", "--processes", "--motion", motion,
           *[a for f in faults for a in ("--fault", f)], "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    row: dict = {"side": side, "at": at, "rc": proc.returncode,
                 "stopped": sum(bool(STOPPED.search(log.read_text(encoding="utf-8")))
                                for log in (out / "logs").glob("admittance_*.log"))}
    killed = KILLED.search(proc.stderr)
    metrics = out / "metrics.json"
    if not metrics.exists():
        row["note"] = (proc.stderr.strip().splitlines() or ["no metrics.json"])[-1]
        return row
    m = json.loads(metrics.read_text(encoding="utf-8"))  # the demo's analysis of the bag
    reasons = m["verdict"]["reasons"]
    row["reason"] = reasons[0] if reasons else ""
    if killed is None:
        row["note"] = "the run ended before the kill time"
        return row
    t_kill = float(killed[1])
    halts = [t for t, _, name, _ in m["transitions"] if name in ("STOPPING", "ABORTED")]
    if halts and min(halts) < t_kill - 0.01:
        row["note"] = f"a fail-safe stop at t = {min(halts):.3f} s came before the kill"
        return row
    data = load_run(out / "run.mcap")  # the joint speeds and contact forces, which metrics.json does not keep
    palms = m["palms"].values()
    row.update(t_kill=t_kill, rest=max(stop_time(t, qd, t_kill) for t, _, qd in data.joints.values()),
               force=max(float(np.linalg.norm(w[:, :3], axis=1).max()) for _, w in data.contact.values()),
               palm_box=max(p["slip_mm"] or 0.0 for p in palms) if palms else None,
               after=max(float(t[-1]) for t, _, _ in data.joints.values()) - t_kill)
    if pause is not None and proc.returncode == 0:  # held: nothing stopped, the arms moved on along the plan
        row["rest"] = math.nan
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motion", default="6d1")
    ap.add_argument("--sides", nargs="+", default=["left", "right"], choices=["left", "right", "both"])
    ap.add_argument("--at", nargs="+", type=float, default=[1.0, 3.0], help="s after s = 0")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--pause", type=float, default=None, metavar="MS",
                    help="pause the controller(s) for MS ms instead of killing (side 'both': both together)")
    ap.add_argument("--out", type=Path, default=Path("runs/kill_bench"))
    args = ap.parse_args()
    if "both" in args.sides and args.pause is None:
        ap.error("--sides both needs --pause MS (two controllers killed leave nobody to stop the arms)")
    fault = "kill" if args.pause is None else f"{args.pause:g} ms pause"
    fp_limit = load_scene().fp_max + 10.0
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Linux {platform.release()}, Python {platform.python_version()}; load average before "
          f"{os.getloadavg()[0]:.2f}")
    print(f"{args.motion}: both arms at rest (< {REST_SPEED} rad/s) within 0.5 s of the {fault}, |contact force| <= "
          f"{fp_limit:g} N, palm-to-box <= 5 mm, record >= 1 s after, exit != 0"
          + ("" if args.pause is None else " (or held, exit 0); at most one arm stopped through its driver"))
    print(f"{'side':<5} {'at s':>4} {'run':>3} {'rc':>3}  {'rest s':>6} {'force N':>7} {'palm mm':>7} {'after s':>7} "
          f"{'stopped':>7}  verdict / note")
    rows = []
    for side in args.sides:
        for at in args.at:
            for k in range(args.repeat):
                row = run(args.motion, side, at, args.out / f"{side}_{at:g}_{k}", args.pause)
                rows.append(row)
                if "rest" in row:
                    figures = (f"{row['rest']:6.3f} {row['force']:7.1f} "
                               f"{'-' if row['palm_box'] is None else format(row['palm_box'], '7.2f'):>7} "
                               f"{row['after']:7.2f}")
                else:
                    figures = f"{'-':>6} {'-':>7} {'-':>7} {'-':>7}"
                print(f"{side:<5} {at:4g} {k:3d} {row['rc']:3d}  {figures} {row['stopped']:7d}  "
                      f"{row.get('note') or row.get('reason', '')}"[:220], flush=True)
    shown = [r for r in rows if "rest" in r]
    ok = [r for r in shown if r["force"] <= fp_limit and (r["palm_box"] or 0.0) <= 5.0 and r["stopped"] <= 1
          and ((r["rest"] <= 0.5 and r["after"] >= 1.0 and r["rc"] != 0) or (args.pause is not None and r["rc"] == 0))]
    rests = [r["rest"] for r in shown if math.isfinite(r["rest"])]
    print(f"\n{fault} reached in {len(shown)} of {len(rows)} runs; {len(ok)} of them met every target"
          + (f"; at rest after {min(rests):.3f}-{max(rests):.3f} s" if rests else "")
          + (f"; force <= {max(r['force'] for r in shown):.1f} N" if shown else ""))


if __name__ == "__main__":
    main()
