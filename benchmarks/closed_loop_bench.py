"""Closed-loop benchmark: controller step time, simulator speed, acceptance table.

Prints the machine, the admittance-controller step median/p99 (targets ≤ 0.2 / 0.5 ms), simulator
steps per second, and for the four paper motions × two f_p modes (plans from the planner with the
default limit-surface model) the true slip (contact-vs-box) and palm-vs-box motion, ε_med/ε_max
(eqs 36-38) from the simulator's contact forces and ε_max from the F/T sensors, the friction-cone
check with the true μ and the coupled friction ratio, plus the control cases (f_p held at 8 N;
a plan made with the paper model).

    PYTHONPATH=. python benchmarks/closed_loop_bench.py [--motions 6d1,3d1] [--intervals 60]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dual_grasp.app.closed_loop import hold_plan, run_closed_loop, with_constant_fp
from dual_grasp.control.admittance import AdmittanceController
from dual_grasp.control.gains import load_gains
from dual_grasp.model.kinematics import UR10E_DH, Arm
from dual_grasp.model.path import available_motions, motion_path
from dual_grasp.model.scene import load_scene
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.sim.simulator import Simulator

PAPER_MOTIONS = ("3d1", "3d2", "6d1", "6d2")


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{platform.system()} {platform.release()}, Python {platform.python_version()}, {cpu}, {os.cpu_count()} cpus"


def bench_controller(scene, gains, plan, n: int = 5000) -> tuple[float, float]:
    """Median and p99 (ms) of AdmittanceController.step in EXECUTING with realistic inputs."""
    c = AdmittanceController("left", scene, Arm.from_setup(scene.left), gains, plan, 0.0)
    q = plan.samples.q_left[0]
    w = np.array([0.3, 9.8, -30.0, 0.01, 0.02, 0.3])
    times = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        c.step(1e-4 + k * 1e-6, q, w, w, 0.002)
        times[k] = time.perf_counter() - t0
    return float(np.median(times) * 1e3), float(np.percentile(times, 99) * 1e3)


def bench_sim(scene, plan, n: int = 2000) -> float:
    """Physics steps per second of the simulator holding the squeezed box (zero commands)."""
    box = np.eye(4)
    box[:3, 3] = plan.samples.r[0]
    sim = Simulator(scene, UR10E_DH, box, plan.samples.q_left[0], plan.samples.q_right[0])
    z = np.zeros(6)
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step(z, z)
    return n / (time.perf_counter() - t0)


def row(label: str, m: dict[str, float], wall: float, sim_s: float) -> str:
    ok = (m["slip_mm"] <= 2 and m["slip_deg"] <= 1 and abs(m["eps_med_left"]) <= 3 and abs(m["eps_med_right"]) <= 3
          and abs(m["eps_max_left"]) <= 10 and abs(m["eps_max_right"]) <= 10 and m["inside_cone"] == 1)
    return (f"{label:<26} {m['slip_mm']:8.3f} {m['slip_deg']:8.3f} {m['palm_mm']:7.2f} {m['palm_deg']:7.2f} "
            f"{m['eps_med_left']:+7.2f} {m['eps_med_right']:+7.2f} "
            f"{m['eps_max_left']:+7.2f} {m['eps_max_right']:+7.2f} "
            f"{m['eps_ft_max_left']:+7.2f} {m['eps_ft_max_right']:+7.2f} "
            f"{'yes' if m['inside_cone'] == 1 else 'NO':>5} {m['max_coupled_ratio']:7.3f} {sim_s / wall:6.2f}x "
            f"{'PASS' if ok else 'fail'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default=",".join(PAPER_MOTIONS), help="comma-separated shipped motions")
    ap.add_argument("--intervals", type=int, default=None, help="planner shooting intervals (default: planner's)")
    ap.add_argument("--hold", type=float, default=1.0, help="hold time after s = 1, s")
    args = ap.parse_args()
    scene = load_scene()
    gains = load_gains()
    print(f"machine: {machine()}")
    static = hold_plan(scene, np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)
    med, p99 = bench_controller(scene, gains, static)
    print(f"controller step: median {med:.3f} ms, p99 {p99:.3f} ms (targets 0.2 / 0.5 ms)")
    print(f"simulator: {bench_sim(scene, static):.0f} steps/s of 2 ms (no control)")
    motions = [m for m in args.motions.split(",") if m]
    missing = [m for m in motions if m not in available_motions()]
    if missing:
        print(f"not shipped (skipped): {', '.join(missing)}; available: {', '.join(available_motions()) or 'none'}")
    motions = [m for m in motions if m not in missing]
    head = (f"{'case':<26} {'slip mm':>8} {'slip deg':>8} {'palm mm':>7} {'palm dg':>7} {'εmed L':>7} {'εmed R':>7} "
            f"{'εmax L':>7} {'εmax R':>7} {'FTεmxL':>7} {'FTεmxR':>7} {'cone':>5} {'coupled':>7} {'speed':>7}")
    print(head)
    opts = PlanOptions(intervals=args.intervals)
    for motion in motions:
        path = motion_path(motion)
        for mode in ("constant", "variable"):
            plan = plan_grasp(scene, path, mode, opts)
            t0 = time.perf_counter()
            res = run_closed_loop(plan, scene, gains, hold_time=args.hold)
            print(row(f"{motion} {mode}", res.metrics, time.perf_counter() - t0, float(res.t[-1])), flush=True)
            if mode == "constant":
                t0 = time.perf_counter()
                res = run_closed_loop(with_constant_fp(plan, 8.0), scene, gains, hold_time=0.0)
                print(row(f"{motion} f_p = 8 N (must slip)", res.metrics, time.perf_counter() - t0,
                          float(res.t[-1])), flush=True)
        plan = plan_grasp(scene, path, "variable", PlanOptions(intervals=args.intervals, friction_model="paper"))
        t0 = time.perf_counter()
        res = run_closed_loop(plan, scene, gains, hold_time=args.hold)
        print(row(f"{motion} paper model (slips)", res.metrics, time.perf_counter() - t0, float(res.t[-1])),
              flush=True)


if __name__ == "__main__":
    main()
