"""The paper's Tables 1 and 2 (§5.2) from the planner: 4 motions × 2 f_p modes × 2 friction models.

Every problem is planned at the default settings (k1 = 10, k2 = 0.01, default intervals, free
switching times) unless told otherwise, and one line per plan is printed with the Table 1
maxima (|ṙ|, |r̈|, |ω|, |ω̇|) and the Table 2 figures (t_e, f_p(0), f_p,max, f_p,med), plus the
jerk-free lower bound t_lb and t_e/t_lb. After each friction model's block, the Table 2
comparisons the paper draws (variable vs constant f_p) are printed as differences, and the
static minimum f_p(0) of that model. Benchmark-style: it prints the machine and the figures
and asserts nothing.

    python benchmarks/paper_tables.py [--friction paper limit_surface] [--motions 3d1 ...]
                                      [--uniform] [--intervals N]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import casadi  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.analysis.tables import TABLE_HEADER, PlanSummary, labels, summarize, table_row  # noqa: E402
from dual_grasp.model.grasp import static_fp_min  # noqa: E402
from dual_grasp.model.path import motion_path  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.planning import PlanOptions, plan_grasp  # noqa: E402

MOTIONS = ("3d1", "3d2", "6d1", "6d2")
MODES = ("constant", "variable")
FRICTION = ("paper", "limit_surface")

# The paper's Table 1 and 2 (constant, variable) for reference.
PAPER = {
    "3d1": ((0.5, 3.6, 0.0, 0.0, 4.93, 26.9, 26.9, 26.9), (0.5, 3.9, 0.0, 0.0, 4.86, 22.0, 29.3, 25.0)),
    "3d2": ((0.7, 4.5, 0.0, 0.0, 5.47, 26.8, 26.8, 26.8), (0.7, 4.6, 0.0, 0.0, 5.44, 25.2, 29.3, 25.3)),
    "6d1": ((0.6, 4.5, 1.1, 7.4, 6.65, 25.8, 25.8, 25.8), (0.6, 4.5, 1.1, 7.3, 6.65, 20.7, 27.1, 23.4)),
    "6d2": ((0.6, 4.3, 1.1, 6.6, 6.76, 26.3, 26.3, 26.3), (0.6, 4.3, 1.1, 6.7, 6.71, 23.5, 27.7, 24.3)),
}


def machine() -> str:
    """One line naming the machine and the library versions."""
    return (
        f"{platform.node()} {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
        f"python {platform.python_version()}, casadi {casadi.__version__}, numpy {np.__version__}"
    )


def paper_row(motion: str, mode: str) -> str:
    rd, rdd, w, wd, t_e, f0, fmax, fmed = PAPER[motion][MODES.index(mode)]
    figures = f"{rd:8.2f}{rdd:9.2f}{w:8.2f}{wd:8.2f}{t_e:7.2f}{f0:8.1f}{fmax:8.1f}{fmed:8.1f}"
    return labels(motion, mode, "(paper)") + figures


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", nargs="+", choices=FRICTION, default=list(FRICTION))
    ap.add_argument("--motions", nargs="+", choices=MOTIONS, default=list(MOTIONS))
    ap.add_argument("--uniform", action="store_true", help="skip the free-switching-time refinement")
    ap.add_argument("--intervals", type=int, help="shooting intervals N (default: the planner's)")
    ap.add_argument("--with-paper", action="store_true", help="print the paper's rows under ours")
    args = ap.parse_args()

    scene = load_scene()
    print(machine())
    print(f"settings: k1 = {scene.k1:g}, k2 = {scene.k2:g}, intervals = {args.intervals or 'default'}, "
          f"refine = {not args.uniform}")
    for model in args.friction:
        print(f"\n== friction model '{model}': static minimum f_p(0) = {static_fp_min(scene, model):.1f} N "
              "(θ = 0, at rest)")
        print("Tables 1 and 2 (m/s, m/s², rad/s, rad/s², s, N); wall = planner time")
        print(TABLE_HEADER + f"{'wall':>7}")
        rows: dict[tuple[str, str], PlanSummary] = {}
        for motion in args.motions:
            for mode in MODES:
                t0 = time.perf_counter()
                opts = PlanOptions(friction_model=model, intervals=args.intervals, refine=not args.uniform)
                plan = plan_grasp(scene, motion_path(motion), mode, opts)
                rows[motion, mode] = sm = summarize(plan)
                print(table_row(sm) + f"{time.perf_counter() - t0:7.1f}", flush=True)
                if args.with_paper:
                    print(paper_row(motion, mode))
        print("variable vs constant f_p (Table 2 findings): Δt_e = t_e,var − t_e,const; "
              "Δf_p,max, Δf_p,med likewise")
        for motion in args.motions:
            c, v = rows[motion, "constant"], rows[motion, "variable"]
            print(f"  {motion}: Δt_e = {v.t_e - c.t_e:+.3f} s ({100 * (v.t_e - c.t_e) / c.t_e:+.1f} %), "
                  f"Δf_p,max = {v.fp_max - c.fp_max:+.1f} N, Δf_p,med = {v.fp_med - c.fp_med:+.1f} N, "
                  f"f_p(0) var = {v.fp_0:.1f} N")


if __name__ == "__main__":
    main()
