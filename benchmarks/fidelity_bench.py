"""The controllers on the ``ur10e`` fake-hardware profile next to ``ideal``: 4 motions x 2 f_p modes x 3 seeds.

The ROS-free closed loop (``dual_grasp.app.closed_loop``, the code ``dual-grasp simulate`` runs): the
admittance controllers of ``dual_grasp.control`` as they are, the MuJoCo arms and box, and on ``ur10e`` each
arm's driver model (``dual_grasp.sim.driver``: F/T noise, bias, drift, scale error, payload error, the
driver's zero_ftsensor before the pre-squeeze, the speedj command path with latency and lag). Prints per run
the true contact slip (pad against box), ε_med / ε_max against the true contact force and from the F/T
readings as the paper computes them, the worst friction ratio with the true μ, aborts, and the verdict
(held also needs the path to reach s = 1: a run stopped part-way, e.g. on detected slip, is not held).

Run: ``.venv/bin/python benchmarks/fidelity_bench.py [--seeds 3] [--motions 3d1 3d2 6d1 6d2]``
"""

from __future__ import annotations

import argparse
import os
import platform
import time

from dual_grasp.app.closed_loop import run_closed_loop
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import load_scene
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.sim.driver import fidelity_profile

SLIP_MM, SLIP_DEG = 2.0, 1.0  # true contact slip that counts as slipping


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--motions", nargs="+", default=["3d1", "3d2", "6d1", "6d2"])
    ap.add_argument("--hold", type=float, default=0.5)
    args = ap.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    scene = load_scene()
    print(f"{'motion':<6} {'f_p':<8} {'profile':<8} {'seed':>4}  {'slip mm':>7} {'deg':>5}  {'eps_med %':>9} "
          f"{'eps_max %':>9}  {'F/T med':>7} {'F/T max':>7}  {'fT/(mu fN)':>10}  abort  held  wall s")
    worst: dict[str, list[float]] = {"ideal": [], "ur10e": []}
    held: dict[str, list[bool]] = {"ideal": [], "ur10e": []}
    for motion in args.motions:
        for mode in ("constant", "variable"):
            plan = plan_grasp(scene, motion_path(motion), mode, PlanOptions())
            for name, seed in [("ideal", 0), *(("ur10e", s) for s in range(args.seeds))]:
                t0 = time.perf_counter()
                res = run_closed_loop(plan, scene, hold_time=args.hold, profile=fidelity_profile(name, seed))
                wall = time.perf_counter() - t0
                m = res.metrics
                eps = [(m[f"eps_med_{s}"], m[f"eps_max_{s}"], m[f"eps_ft_med_{s}"], m[f"eps_ft_max_{s}"])
                       for s in ("left", "right")]
                med, mx, ft_med, ft_max = (max((e[i] for e in eps), key=abs) for i in range(4))
                ok = (m["slip_mm"] <= SLIP_MM and m["slip_deg"] <= SLIP_DEG and not m["aborted"] and m["inside_cone"]
                      and m["completed"])
                held[name].append(bool(ok))
                worst[name].append(abs(med))
                print(f"{motion:<6} {mode:<8} {name:<8} {seed:>4}  {m['slip_mm']:7.3f} {m['slip_deg']:5.2f}  "
                      f"{med:+9.2f} {mx:+9.2f}  {ft_med:+7.2f} {ft_max:+7.2f}  {m['max_sliding_ratio']:10.3f}  "
                      f"{'yes' if m['aborted'] else 'no':>5}  {'yes' if ok else 'NO':>4}  {wall:6.1f}", flush=True)
    for name in ("ideal", "ur10e"):
        print(f"{name}: box held in {sum(held[name])} of {len(held[name])} runs (true slip <= {SLIP_MM:g} mm and "
              f"<= {SLIP_DEG:g} deg, no abort, the path completed, inside the true friction cone); worst |eps_med| "
              f"{max(worst[name]):.2f} % against the true contact force")


if __name__ == "__main__":
    main()
