"""The cost of robustness: robust vs nominal plans on the 4 motions × 2 f_p modes, and the largest box.

Per problem: t_e, f_p max and time mean, planner wall time (median of --repeat runs), IPOPT
iterations, the boxes imposed, and the worst friction ratio over the whole uncertainty set (its 32
corners, the interior search and the seeded sample) of both plans: ≤ 1 holds every box, the nominal
plan's figure says how far the set's boxes would slip; for robust plans also the worst ratio of the
members that are not corners (interior). Then, for --motion (default 6d1), the
largest upper end of the mass range that is still feasible with f_p ≤ fp_max, by bisection:
exactly from the quasi-static limit (the set's worst box moving infinitely slowly), and by the
planner itself, with the planner's one-line error just above it. With --fine N, the robust plans
of --motion are also judged on N members drawn with another seed than the re-check's.

    python benchmarks/robust_bench.py [--repeat 3] [--motion 6d1] [--no-table] [--no-limit] [--fine 5000]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import casadi  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.errors import DualGraspError  # noqa: E402
from dual_grasp.model.path import motion_path  # noqa: E402
from dual_grasp.model.plan import Plan  # noqa: E402
from dual_grasp.model.scene import Scene, load_scene  # noqa: E402
from dual_grasp.planning import robust  # noqa: E402
from dual_grasp.planning.planner import PlanOptions, plan_grasp, prepare  # noqa: E402

MOTIONS = ("3d1", "3d2", "6d1", "6d2")
MODES = ("constant", "variable")


def machine() -> str:
    """One line naming the machine and the library versions."""
    return (f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, "
            f"python {platform.python_version()}, casadi {casadi.__version__}, numpy {np.__version__}")  # fmt: skip


def timed(scene: Scene, motion: str, mode: str, opts: PlanOptions, repeat: int) -> tuple[Plan, float]:
    """The plan and the median wall time of ``repeat`` plan_grasp calls."""
    walls, plan = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        plan = plan_grasp(scene, motion_path(motion), mode, opts)
        walls.append(time.perf_counter() - t0)
    return plan, statistics.median(walls)


def set_ratio(scene: Scene, motion: str, mode: str, plan: Plan) -> float:
    """Worst friction ratio of ``plan`` over every re-checked member of the scene's set."""
    friction = prepare(scene, motion_path(motion), mode, PlanOptions(robust=True)).constraints.friction
    return float(robust.worst_members(friction, plan.samples)[0].max())


def table(scene: Scene, repeat: int) -> None:
    head = (f"{'motion':<6} {'mode':<8} {'plan':<7} {'t_e s':>6} {'Δt_e %':>7} {'fp max':>7} {'fp mean':>7} "
            f"{'Δfp mean':>8} {'wall s':>7} {'iter':>5} {'boxes':>5} {'set worst':>9} {'interior':>8}")  # fmt: skip
    print(head)
    for motion in MOTIONS:
        for mode in MODES:
            rows = {}
            for name, opts in (("nominal", PlanOptions()), ("robust", PlanOptions(robust=True))):
                plan, wall = timed(scene, motion, mode, opts, repeat)
                boxes = len(plan.extras["robust_check"]["imposed"]) if plan.robust else 1
                rows[name] = (plan, wall, boxes, set_ratio(scene, motion, mode, plan))
            nom = rows["nominal"][0]
            for name, (plan, wall, boxes, worst) in rows.items():
                f_p = plan.samples.f_p
                dt = 100 * (plan.t_e / nom.t_e - 1)
                dfp = f_p.mean() - nom.samples.f_p.mean()
                inner = f"{plan.extras['robust_check']['worst_interior_ratio']:8.4f}" if plan.robust else f"{'':8}"
                print(f"{motion:<6} {mode:<8} {name:<7} {plan.t_e:6.3f} {dt:+7.2f} {f_p.max():7.1f} {f_p.mean():7.1f} "
                      f"{dfp:+8.1f} {wall:7.2f} {plan.solver.iterations:5d} {boxes:5d} {worst:9.4f} {inner}",
                      flush=True)  # fmt: skip


def feasible_static(scene: Scene, motion: str, m_hi: float) -> bool:
    """The quasi-static check alone (exact: a path can be run as slowly as needed)."""
    u = dataclasses.replace(scene.uncertainty, mass=(scene.uncertainty.mass[0], m_hi))
    try:
        prepare(scene.with_overrides(uncertainty=u), motion_path(motion), "variable", PlanOptions(robust=True))
    except DualGraspError:
        return False
    return True


def feasible_plan(scene: Scene, motion: str, m_hi: float) -> tuple[bool, str]:
    """Whether the planner makes a robust plan (variable f_p) with the mass range's top at m_hi, and its answer."""
    u = dataclasses.replace(scene.uncertainty, mass=(scene.uncertainty.mass[0], m_hi))
    try:
        plan = plan_grasp(scene.with_overrides(uncertainty=u), motion_path(motion), "variable",
                          PlanOptions(robust=True))
    except DualGraspError as exc:
        return False, str(exc)
    return True, f"t_e = {plan.t_e:.3f} s, f_p max {plan.samples.f_p.max():.1f} N"


def bisect(ok, lo: float, hi: float, tol: float) -> float:
    """Largest x in [lo, hi] with ok(x), for ok monotone (true at lo, false at hi)."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def largest_box(scene: Scene, motion: str) -> None:
    u = scene.uncertainty
    t0 = time.perf_counter()
    m_static = bisect(lambda m: feasible_static(scene, motion, m), u.mass[0], 2 * u.mass[1], 1e-3)
    print(f"{motion}: largest mass range top, quasi-static limit: {m_static:.3f} kg "
          f"({time.perf_counter() - t0:.1f} s to bisect to 1 g)")
    t0 = time.perf_counter()
    m_plan = bisect(lambda m: feasible_plan(scene, motion, m)[0], u.mass[1], m_static + 0.01, 0.01)
    print(f"{motion}: largest mass range top the planner solves: {m_plan:.3f} kg "
          f"({feasible_plan(scene, motion, m_plan)[1]}; {time.perf_counter() - t0:.1f} s to bisect to 10 g)")
    print(f"{motion}: at {m_static + 0.01:.3f} kg: {feasible_plan(scene, motion, m_static + 0.01)[1]}")


def fine_sample(scene: Scene, motion: str, n: int) -> None:
    """Worst friction ratio of both robust plans of ``motion`` over n members of another seed, and the time."""
    members = scene.uncertainty.sample(n, seed=1)
    for mode in MODES:
        plan = plan_grasp(scene, motion_path(motion), mode, PlanOptions(robust=True))
        friction = prepare(scene, motion_path(motion), mode, PlanOptions(robust=True)).constraints.friction
        t0 = time.perf_counter()
        ratio = friction.member_ratios(plan.samples, members).max(axis=(0, 2))
        print(f"{motion} {mode}: {n} members (seed 1) on {len(plan.samples)} samples: worst ratio {ratio.max():.4f}, "
              f"{int((ratio > 1.0).sum())} above 1, {int((ratio > 1.01).sum())} above the 1 % re-check tolerance "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per plan; the wall time is their median")
    ap.add_argument("--motion", default="6d1", help="motion of the largest-box bisection")
    ap.add_argument("--no-table", action="store_true", help="skip the robust-vs-nominal table")
    ap.add_argument("--no-limit", action="store_true", help="skip the largest-box bisection")
    ap.add_argument("--fine", type=int, default=0, help="judge the robust plans of --motion on this many members")
    args = ap.parse_args()
    scene = load_scene()
    print(machine())
    print(f"set: {scene.uncertainty.to_dict()} (config/scene.yaml), friction {scene.friction_model}, "
          f"fp_max {scene.fp_max:g} N; planner defaults (N = 40, free switching times)")
    if not args.no_table:
        table(scene, args.repeat)
    if not args.no_limit:
        largest_box(scene, args.motion)
    if args.fine:
        fine_sample(scene, args.motion, args.fine)


if __name__ == "__main__":
    main()
