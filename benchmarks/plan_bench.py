"""Planner benchmark: the 4 motions × 2 f_p modes at default settings.

Prints per problem: IPOPT iterations, build and solve wall time (median of --repeat runs),
t_e, f_p statistics, t_e/t_lb, the worst fine-grid constraint ratio, the cold-start solve
time and its ratio to the warm start, and the plain formulation (paper's: q in the state,
RK4, node-only constraints, cold start) at twice our resolution with its objective ratio.

    python benchmarks/plan_bench.py [--repeat 3] [--no-plain] [--convergence]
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

from dual_grasp.analysis.tables import summarize  # noqa: E402
from dual_grasp.model.path import motion_path  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.planning.bound import cold_start, convex_bound, warm_start  # noqa: E402
from dual_grasp.planning.ocp import ReducedOcp  # noqa: E402
from dual_grasp.planning.plain import PlainOcp  # noqa: E402
from dual_grasp.planning.planner import (  # noqa: E402
    DEFAULT_INTERVALS,
    REFINE_PASSES,
    WARM_SLOWDOWN,
    PlanOptions,
    prepare,
    sample_plan,
    solve_ocp,
    verified_plan,
)

MOTIONS = ("3d1", "3d2", "6d1", "6d2")
MODES = ("constant", "variable")


def machine() -> str:
    """One line naming the machine and the library versions."""
    return (
        f"{platform.node()} {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
        f"python {platform.python_version()}, casadi {casadi.__version__}, numpy {np.__version__}"
    )


def quiet(_msg: str) -> None:
    """Progress sink: the benchmark prints its own table."""


def bench(motion: str, mode: str, repeat: int, plain: bool, friction: str | None) -> dict[str, object]:
    scene = load_scene()
    path = motion_path(motion)
    opts = PlanOptions(friction_model=friction)
    prob = prepare(scene, path, mode, opts)
    builds, bounds, solves, colds = [], [], [], []
    for _ in range(repeat):
        bound = convex_bound(prob.coeffs, prob.constraints)
        bounds.append(bound.wall_time_s)
        guess = warm_start(bound, prob.coeffs, prob.constraints, prob.setup, WARM_SLOWDOWN)
        ocp = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=guess.x[:, 0])
        builds.append(ocp.build_time_s)
        uniform = ocp.solve(guess)
        candidates = solve_ocp(ocp, guess, REFINE_PASSES, quiet)
        solves.append(candidates[-1].wall_time_s)
    cold = None
    cold_guess = cold_start(prob.setup, prob.constraints.squeeze)
    cold_ocp = ReducedOcp(prob.coeffs, prob.constraints, prob.setup, s_nodes=cold_guess.x[:, 0])
    for _ in range(repeat):
        cold = solve_ocp(cold_ocp, cold_guess, REFINE_PASSES, quiet)[-1]
        colds.append(cold.wall_time_s)
    plan = verified_plan(prob, candidates, bound.t_lb, opts, builds[-1], quiet)
    row: dict[str, object] = {
        "motion": motion, "mode": mode, "status": plan.solver.status, "iter": plan.solver.iterations,
        "build": statistics.median(builds), "bound": statistics.median(bounds), "solve": statistics.median(solves),
        "cold": statistics.median(colds), "cold_iter": cold.iterations if cold else 0,
        "cold_obj": cold.objective if cold else float("nan"), "obj": plan.objective, "uniform_obj": uniform.objective,
        "worst": max(plan.extras["recheck"].values()), "summary": summarize(plan), "rows": ocp.joints.mean(),
    }  # fmt: skip
    if plain:
        setup2 = dataclasses.replace(prob.setup, intervals=2 * prob.setup.intervals)
        t0 = time.perf_counter()
        p_ocp = PlainOcp(scene, path, prob.coeffs, prob.constraints, setup2)
        p_res = p_ocp.solve()
        p_plan = sample_plan(prob, p_res, setup2, bound.t_lb, opts.max_dt, 0.0)
        row.update(plain_worst=max(p_plan.extras["recheck"].values()))
        row.update(plain_obj=p_res.objective, plain_time=time.perf_counter() - t0, plain_status=p_res.status,
                   plain_iter=p_res.iterations, plain_build=p_ocp.build_time_s)  # fmt: skip
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-plain", action="store_true", help="skip the plain formulation at 2N (slow)")
    ap.add_argument("--friction", choices=("paper", "limit_surface"))
    ap.add_argument("--motions", nargs="*", default=list(MOTIONS))
    ap.add_argument("--convergence", action="store_true", help="objective and t_e against N for 6d1")
    args = ap.parse_args()
    print(machine())
    print(f"default intervals N = {DEFAULT_INTERVALS}; median of {args.repeat} runs; times in s; 'solve' = uniform"
          " grid + free-switching-time refinement; 'c/w' = cold/warm solve time; 'unif.' = objective before"
          " refinement; 'worst' = worst constraint ratio on the 4 ms grid; 'jrows' = share of the joint-speed"
          " rows the screening keeps\n")
    head = (f"{'motion':<7}{'mode':<9}{'iter':>5}{'build':>7}{'bound':>7}{'solve':>7}{'cold':>7}{'c/w':>6}"
            f"{'t_e':>7}{'fp0':>6}{'fpmax':>6}{'fpmed':>6}{'te/tlb':>7}{'worst':>7}{'obj':>9}{'unif.':>9}"
            f"{'jrows':>6}")  # fmt: skip
    if not args.no_plain:
        head += f"{'plain2N':>9}{'obj/pl':>8}{'pl s':>7}{'pl it':>6}{'pl worst':>9}"
    print(head)
    for motion in args.motions:
        for mode in MODES:
            r = bench(motion, mode, args.repeat, not args.no_plain, args.friction)
            sm = r["summary"]
            line = (f"{motion:<7}{mode:<9}{r['iter']:>5}{r['build']:7.2f}{r['bound']:7.2f}{r['solve']:7.2f}"
                    f"{r['cold']:7.2f}{r['cold'] / r['solve']:6.2f}{sm.t_e:7.3f}{sm.fp_0:6.1f}{sm.fp_max:6.1f}"
                    f"{sm.fp_med:6.1f}{sm.t_ratio:7.3f}{r['worst']:7.3f}{r['obj']:9.2f}"
                    f"{r['uniform_obj']:9.2f}{r['rows']:6.2f}")  # fmt: skip
            if "plain_obj" in r:
                ratio = r["obj"] / r["plain_obj"]
                line += f"{r['plain_obj']:9.2f}{ratio:8.4f}{r['plain_time']:7.1f}{r['plain_iter']:>6}"
                line += f"{r['plain_worst']:9.4f}"
            print(line + ("" if r["status"] == "Solve_Succeeded" else f"  [{r['status']}]"), flush=True)
    if args.convergence:
        from dual_grasp.planning import plan_grasp

        print("\nresolution study (6d1, variable): N, t_e, objective, worst ratio, solve s")
        for n in (20, 30, 40, 60, 90):
            plan = plan_grasp(load_scene(), motion_path("6d1"), "variable", PlanOptions(intervals=n))
            print(f"{n:>4}{plan.t_e:9.4f}{plan.objective:11.3f}{max(plan.extras['recheck'].values()):8.4f}"
                  f"{plan.solver.wall_time_s:7.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
