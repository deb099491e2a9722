"""The grasp like the cell runs it: ``dual-grasp demo --realtime --processes`` on the ``ur10e`` profile.

Every node as its own console script over DDS, on the system clock, the simulator paced at 500 Hz and the
controllers stepping on its joint states with their 20 ms silence limits. For each motion × f_p mode × seed it runs
the demo and prints the exit code, the verdict (box held, true slip of the pads against the box, palm-to-box motion,
worst true friction ratio, ε_med / ε_max against the true contact force, and ε_med / ε_max from the F/T sensors'
readings as the paper computes them, low-passed at the controllers' ``ft_cutoff`` and with the tools' inertia added
back as in ``fidelity_bench``), the simulator loop's steps/s, p99 and worst
period error and steps late by more than a period, the share of the simulator's steps whose /clock the recorder
wrote (a starved recorder falls behind and loses the rest), and the first controller fault; then how many runs held.
The figures depend on the host's scheduling (see README, "Lockstep and realtime speed"), so run it on a quiet
machine; the load average before the runs is printed.

    python benchmarks/realtime_bench.py [--motions 3d1 3d2 6d1 6d2] [--modes variable constant] [--seeds 0]
        [--out runs/realtime_bench] [--reuse]

``--reuse`` analyses the runs already in ``--out`` again instead of running them (rc is then the verdict's: 0 held,
3 not).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from dual_grasp.analysis.run import compute_metrics, load_run  # noqa: E402
from dual_grasp.control.filter import LowPass  # noqa: E402
from dual_grasp.control.gains import load_gains  # noqa: E402

LOOP = re.compile(r"realtime loop: (\d+) steps, ([\d.]+) steps/s, .*p99 ([\d.]+) ms, max ([\d.]+) ms, (\d+) late")
CLOCK = re.compile(r"^  /clock: (\d+)$", re.M)


def sensor_eps(bag: Path) -> tuple[float, float] | None:
    """(|ε_med|, |ε_max|) %, worst of both palms, from the recorded F/T readings (the simulator's contact wrench
    left out) low-passed at ``ft_cutoff`` on their own stamps, as the controllers filter them; None without them."""
    data = load_run(bag)
    data.contact = {}
    cutoff = load_gains().ft_cutoff
    for side, (t, w) in data.ft.items():
        f = LowPass(cutoff)
        data.ft[side] = (t, np.array([f.update(wk, dt) for wk, dt in zip(w, np.diff(t, prepend=t[0]), strict=True)]))
    palms = list(compute_metrics(data).palms.values())
    return (max(abs(q.eps_med) for q in palms), max(abs(q.eps_max) for q in palms)) if palms else None


def run(motion: str, mode: str, seed: int, out: Path, reuse: bool = False) -> dict:
    """One demo run (or, with ``reuse``, the one already in ``out``); its figures from metrics.json, the bag and the
    simulator's log."""
    cmd = [str(Path(sys.executable).parent / "dual-grasp"), "demo", "--realtime", "--processes", "--motion", motion,
           "--fp-mode", mode, "--seed", str(seed), "--out", str(out)]
    t0 = time.perf_counter()
    proc = None if reuse else subprocess.run(cmd, capture_output=True, text=True, check=False)
    rc = None if proc is None else proc.returncode
    row: dict = {"motion": motion, "mode": mode, "seed": seed, "rc": rc, "wall": time.perf_counter() - t0}
    log = out / "logs" / "fake_hardware_node.log"
    m = LOOP.search(log.read_text(encoding="utf-8")) if log.exists() else None
    if m:
        row.update(rate=float(m[2]), p99=float(m[3]), worst=float(m[4]), late=int(m[5]))
        rec = out / "logs" / "recorder_node.log"
        clock = CLOCK.search(rec.read_text(encoding="utf-8")) if rec.exists() else None
        if clock:  # the simulator publishes /clock once per step: the share of the 500 Hz streams recorded
            row["recorded"] = 100.0 * int(clock[1]) / int(m[1])
    metrics = out / "metrics.json"
    if metrics.exists():
        d = json.loads(metrics.read_text(encoding="utf-8"))
        palms = list(d["palms"].values())  # none when the record holds no palm force in the grasp window
        row["held"] = d["verdict"]["held"]
        if rc is None:
            row["rc"] = 0 if row["held"] else 3
        eps = sensor_eps(out / "run.mcap") if palms else None
        if eps:
            row.update(ft_med=eps[0], ft_max=eps[1])
        if true := [p for p in palms if p["true_slip_mm"] is not None]:  # from the recorded pad poses
            row.update(true_mm=max(p["true_slip_mm"] for p in true), true_deg=max(p["true_slip_deg"] for p in true))
        if palms:
            row.update(slip_mm=max(p["slip_mm"] or 0.0 for p in palms),
                       slip_deg=max(p["slip_deg"] or 0.0 for p in palms), cone=max(p["friction_max"] for p in palms),
                       eps_med=max(abs(p["eps_med"]) for p in palms), eps_max=max(abs(p["eps_max"]) for p in palms))
        faults = [why for _, _, state, why in d["transitions"] if state in ("ABORTED", "STOPPING")]
        row["fault"] = faults[0] if faults else ("" if row["held"] else d["verdict"]["reasons"][0])
    else:
        row.update(held=False, rc=2 if rc is None else rc,
                   fault=((proc.stderr if proc else "").strip().splitlines() or ["no metrics.json"])[-1])
    return row


def cell(row: dict, key: str, fmt: str) -> str:
    return format(row[key], fmt) if key in row else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", nargs="+", default=["3d1", "3d2", "6d1", "6d2"])
    ap.add_argument("--modes", nargs="+", default=["variable", "constant"], choices=["variable", "constant"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--out", type=Path, default=Path("runs/realtime_bench"))
    ap.add_argument("--reuse", action="store_true", help="analyse the runs already in --out instead of running them")
    args = ap.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Linux {platform.release()}, Python {platform.python_version()}; load average before "
          f"{os.getloadavg()[0]:.2f}")
    print(f"{'motion':<6} {'f_p':<8} {'seed':>4} {'rc':>3} {'held':>4}  {'slip':>5} {'deg':>5}  {'palm':>5} {'deg':>5} "
          f"{'cone':>5} "
          f"{'eps_med':>7} {'eps_max':>7} {'ft_med':>6} {'ft_max':>6}  {'steps/s':>7} {'p99 ms':>6} {'max ms':>6} "
          f"{'late':>4} {'rec %':>5}  fault")
    rows = []
    for motion in args.motions:
        for mode in args.modes:
            for seed in args.seeds:
                row = run(motion, mode, seed, args.out / f"{motion}_{mode}_{seed}", args.reuse)
                rows.append(row)
                print(f"{motion:<6} {mode:<8} {seed:>4} {row['rc']:>3} {'yes' if row['held'] else 'NO':>4}  "
                      f"{cell(row, 'true_mm', '5.2f')} {cell(row, 'true_deg', '5.2f')}  "
                      f"{cell(row, 'slip_mm', '5.2f')} {cell(row, 'slip_deg', '5.2f')} {cell(row, 'cone', '5.3f')} "
                      f"{cell(row, 'eps_med', '7.2f')} {cell(row, 'eps_max', '7.2f')} {cell(row, 'ft_med', '6.2f')} "
                      f"{cell(row, 'ft_max', '6.2f')}  {cell(row, 'rate', '7.1f')} "
                      f"{cell(row, 'p99', '6.2f')} {cell(row, 'worst', '6.2f')} {cell(row, 'late', '4d')} "
                      f"{cell(row, 'recorded', '5.0f')}  "
                      f"{row['fault'][:90]}", flush=True)
    held = sum(r["held"] for r in rows)
    worst = [r["worst"] for r in rows if "worst" in r]
    print(f"\nheld {held} of {len(rows)}; simulator worst period error median {statistics.median(worst):.1f} ms, "
          f"max {max(worst):.1f} ms" if worst else f"\nheld {held} of {len(rows)}")


if __name__ == "__main__":
    main()
