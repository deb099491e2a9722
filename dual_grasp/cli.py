"""``dual-grasp``: the command-line entry point (plan | …).

Every user error ends as one line on stderr and exit code 2; the planner's progress goes
to stdout as it happens.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path as FsPath

from dual_grasp.errors import DualGraspError


def _add_plan_args(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--motion", help="a shipped path (config/paths/NAME.yaml), e.g. 6d1")
    src.add_argument("--path", type=FsPath, help="a path YAML file")
    p.add_argument("--scene", type=FsPath, help="scene YAML (default: the shipped config/scene.yaml)")
    p.add_argument("--fp-mode", choices=("constant", "variable"), default="variable", help="f_p mode")
    p.add_argument("--friction", choices=("paper", "limit_surface"), help="friction model (default: the scene's)")
    p.add_argument("--k1", type=float, help="weight of f_p in the cost (eq 29a; default: the scene's)")
    p.add_argument("--k2", type=float, help="weight of the jerk in the cost (eq 29a; default: the scene's)")
    p.add_argument("--intervals", type=int, help="shooting intervals N (default 60)")
    p.add_argument("--cold", action="store_true", help="start IPOPT from the plain guess, not the convex bound")


def _plan(args: argparse.Namespace) -> int:
    from dual_grasp.analysis.tables import TABLE_HEADER, summarize, table_row
    from dual_grasp.model.path import load_path, motion_path
    from dual_grasp.model.scene import load_scene
    from dual_grasp.planning import PlanOptions, plan_grasp

    t0 = time.perf_counter()
    scene = load_scene(args.scene)
    path = motion_path(args.motion) if args.motion else load_path(args.path)
    opts = PlanOptions(
        friction_model=args.friction, k1=args.k1, k2=args.k2, intervals=args.intervals, warm_start=not args.cold
    )
    plan = plan_grasp(scene, path, args.fp_mode, opts, progress=lambda msg: print(f"  {msg}", flush=True))
    out = FsPath(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    plan.write_json(out)
    print(f"wrote {out} ({len(plan.samples)} samples at {plan.dt * 1e3:.2f} ms) in {time.perf_counter() - t0:.1f} s")
    if args.plots:
        from dual_grasp.analysis.plan_plots import plot_plan

        for f in plot_plan(plan, args.plots):
            print(f"wrote {f}")
    print("\nTables 1 and 2 (m/s, m/s², rad/s, rad/s², s, N):")
    print(TABLE_HEADER)
    print(table_row(summarize(plan)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``dual-grasp`` argument parser."""
    parser = argparse.ArgumentParser(prog="dual-grasp", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan s(t) and f_p(t) (paper §3.3) and write plan.json")
    _add_plan_args(p)
    p.add_argument("--out", type=FsPath, required=True, help="plan.json to write")
    p.add_argument("--plots", type=FsPath, help="directory for PNG plots (Figs 8-12)")
    p.set_defaults(func=_plan)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (2 for any user error)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except DualGraspError as exc:
        print(f"dual-grasp {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"dual-grasp {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
