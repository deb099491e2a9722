"""``dual-grasp``: the command-line entry point (plan | simulate | campaign | …).

Exit codes: 0 done (and, for ``simulate``, ``analyze`` and ``demo``, the box was held; for ``preflight``,
every row passed); 1 a ``preflight`` row failed (a line per row says what to fix); 2 a user error, as
one line on stderr; 3 the box was not held (the verdict line says why); 130 interrupted. The planner's
and preflight's progress goes to stdout as it happens.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import TYPE_CHECKING

from dual_grasp.errors import ConfigError, DualGraspError

if TYPE_CHECKING:
    from dual_grasp.analysis.verdict import Verdict


def _add_fidelity_args(p: argparse.ArgumentParser) -> None:
    # the profile names are sim.driver.PROFILES, checked there (importing it here would load MuJoCo for every
    # command)
    p.add_argument("--fidelity", default="ur10e",
                   help="fake hardware: ur10e, two UR10e under two UR drivers (default), or ideal (one clock, "
                        "perfect sensors, instant actuators)")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the fidelity profile's random draws (default 0)")
    p.add_argument("--fault", action="append", default=[], metavar="KIND:SIDE[@T][+DURATION]",
                   help="inject a fault (repeatable; docs/fidelity.md), e.g. stall:left@1.0+80ms")


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {v}")
    return v


def _add_plan_args(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--motion", help="a shipped path (config/paths/NAME.yaml), e.g. 6d1")
    src.add_argument("--path", type=FsPath, help="a path YAML file")
    src.add_argument("--from", dest="from_plan", type=FsPath, metavar="PLAN.json",
                     help="re-plan from the state of this running plan at --at (same path; give the new --scene)")
    p.add_argument("--at", type=float,
                   help="with --from: the time T (s) on the running plan to re-plan from (0 <= T < t_e)")
    p.add_argument("--scene", type=FsPath, help="scene YAML (default: the shipped config/scene.yaml)")
    p.add_argument("--fp-mode", choices=("constant", "variable"),
                   help="f_p mode (default: variable; with --from: the running plan's)")
    p.add_argument("--friction", choices=("paper", "limit_surface"), help="friction model (default: the scene's)")
    p.add_argument("--k1", type=float, help="weight of f_p in the cost (eq 29a; default: the scene's)")
    p.add_argument("--k2", type=float, help="weight of the jerk in the cost (eq 29a; default: the scene's)")
    p.add_argument("--intervals", type=int, help="shooting intervals N (default 40)")
    p.add_argument("--cold", action="store_true", help="start IPOPT from the plain guess, not the convex bound")
    p.add_argument("--uniform", action="store_true", help="keep the uniform time grid (skip freeing switching times)")
    p.add_argument("--max-iter", type=int, default=1000, help="IPOPT iteration limit (default 1000)")
    p.add_argument("--robust", action="store_true",
                   help="hold every box of the scene's uncertainty: section (mass, COM, mu ranges, squeeze error)")


def _plan(args: argparse.Namespace) -> int:
    from dual_grasp.analysis.tables import TABLE_HEADER, summarize, table_row
    from dual_grasp.model.path import Path, load_path, motion_path
    from dual_grasp.model.plan import Plan
    from dual_grasp.model.scene import load_scene
    from dual_grasp.planning import PlanOptions, plan_grasp
    from dual_grasp.planning.planner import start_at

    t0 = time.perf_counter()
    scene = load_scene(args.scene)
    start, mode, friction, k1, k2 = None, args.fp_mode or "variable", args.friction, args.k1, args.k2
    if args.from_plan is not None:
        if args.at is None:
            raise ConfigError("--at", "a re-plan (--from) needs the time T (s) on the running plan to start from")
        old = Plan.read_json(args.from_plan)
        start = start_at(old, args.at, "--at")
        path = Path.from_dict(old.path, f"{args.from_plan}: path")
        mode, friction = args.fp_mode or old.fp_mode, friction or old.params.friction_model
        k1, k2 = old.params.k1 if k1 is None else k1, old.params.k2 if k2 is None else k2
    elif args.at is not None:
        raise ConfigError("--at", "is the re-plan time of --from PLAN.json; give --from, or leave --at out")
    elif args.motion or args.path:
        path = motion_path(args.motion) if args.motion else load_path(args.path)
    else:
        raise ConfigError("--motion", "give a shipped --motion, a --path YAML, or --from PLAN.json --at T")
    opts = PlanOptions(
        friction_model=friction, k1=k1, k2=k2, intervals=args.intervals, warm_start=not args.cold,
        refine=not args.uniform, max_iter=args.max_iter, robust=args.robust,
    )
    plan = plan_grasp(scene, path, mode, opts, progress=lambda msg: print(f"  {msg}", flush=True), start=start)
    out = FsPath(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    plan.write_json(out)
    print(f"wrote {out} ({len(plan.samples)} samples at {plan.dt * 1e3:.2f} ms) in {time.perf_counter() - t0:.1f} s")
    if args.plots:
        from dual_grasp.analysis.plan_plots import plot_plan

        for f in plot_plan(plan, args.plots):
            print(f"wrote {f}")
    if plan.params.friction_model == "paper":
        print("note: the paper friction model checks sliding (eq 12c) and torsion (eq 15) apart; the coupled limit of "
              "a flat palm (limit surface) is not checked, and such a plan can slip in the simulator "
              "(dual-grasp simulate; docs/planner.md)")
    print("\nTables 1 and 2 (m/s, m/s², rad/s, rad/s², s, N):")
    print(TABLE_HEADER)
    print(table_row(summarize(plan)))
    return 0


def _analyze(args: argparse.Namespace) -> int:
    from dual_grasp.analysis.report import write_report
    from dual_grasp.analysis.run import compute_metrics, load_run
    from dual_grasp.analysis.run_plots import plot_run
    from dual_grasp.analysis.verdict import judge
    from dual_grasp.model.palms import TOOL_MASS
    from dual_grasp.model.plan import Plan

    tool_mass = TOOL_MASS if args.tool_mass is None else args.tool_mass
    if not (math.isfinite(tool_mass) and tool_mass >= 0):
        raise ConfigError("--tool-mass", f"must be a mass >= 0 kg (what hangs below each F/T sensor), got {tool_mass}")
    data = load_run(args.bag, Plan.read_json(args.plan) if args.plan else None)
    data.tool_mass = tool_mass
    metrics = compute_metrics(data)
    plots = plot_run(data, args.out)
    report = write_report(metrics, str(args.bag), plots, args.out)
    print(f"wrote {report}" + "".join(f"\n  {p.name}" for p in plots))
    for side, q in metrics.palms.items():
        slip = f", slip {q.slip_mm:.2f} mm / {q.slip_deg:.2f} deg" if q.slip_mm is not None else ""
        print(f"  {side}: eps_max {q.eps_max:+.1f} %, eps_med {q.eps_med:+.1f} %, "
              f"friction ratio max {q.friction_max:.3f}{slip}")
    verdict = judge(metrics)
    print(verdict)
    return _verdict_code(verdict)


def _verdict_code(verdict: Verdict) -> int:
    """0 when the box was held, EXIT_NOT_HELD otherwise (the verdict line is already printed)."""
    from dual_grasp.analysis.verdict import EXIT_NOT_HELD

    return 0 if verdict.held else EXIT_NOT_HELD


def _simulate(args: argparse.Namespace) -> int:
    from dual_grasp.app.simulate import simulate

    if not args.hold >= 0:
        raise ConfigError("--hold", f"must be >= 0 s, got {args.hold}")
    out = simulate(args.plan, args.scene, args.hold, args.out, args.fidelity, args.seed, args.fault)
    print(f"wrote {out.report}, metrics.json, summary.txt" + "".join(f"\n  {p.name}" for p in out.plots))
    print(out.summary)
    return _verdict_code(out.verdict)


def _request(args: argparse.Namespace) -> int:
    from dual_grasp.app.request import PlanRequest, request_plan

    req = PlanRequest(motion=args.motion or "", path=args.path, fp_mode=args.fp_mode or "",
                      friction_model=args.friction or "", start_delay=args.start_delay, intervals=args.intervals,
                      publish=not args.no_publish)
    print(request_plan(req, timeout=args.timeout, out=args.out))
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from dual_grasp.nodes.replay import replay

    counts = replay(args.bag, rate=args.rate, topics=args.topics, clock=args.clock)
    print(f"replayed {sum(counts.values())} messages" + "".join(f"\n  {k}: {v}" for k, v in sorted(counts.items())))
    return 0


def _recover(args: argparse.Namespace) -> int:
    from dual_grasp.recording.bag import recover

    counts = recover(args.bag, args.out)
    print(f"wrote {args.out}: {sum(counts.values())} messages recovered" +
          "".join(f"\n  {k}: {v}" for k, v in sorted(counts.items())))
    return 0


def _preflight(args: argparse.Namespace) -> int:
    from dual_grasp.app.preflight import EXIT_FAILED, PreflightOptions, preflight

    opts = PreflightOptions(timeout=args.timeout, window=args.window, min_rate=args.min_rate,
                            max_stamp_age=args.max_stamp_age, frame_id=args.frame_id, controllers=args.controllers)
    _, tables, fixes = preflight(opts, progress=lambda msg: print(msg, flush=True))
    print(tables)
    if not fixes:
        print("preflight: PASS, both arms are ready")
        return 0
    print(f"preflight: FAIL, {len(fixes)} row{'s' if len(fixes) > 1 else ''} to fix:")
    print("\n".join(fixes))
    return EXIT_FAILED


def _demo(args: argparse.Namespace) -> int:
    from dual_grasp.analysis.verdict import judge
    from dual_grasp.app.demo import run_demo
    from dual_grasp.app.demo_types import DemoInterrupted, DemoOptions
    from dual_grasp.app.summary import summary_table

    opts = DemoOptions(out=args.out, motion=None if args.path else args.motion, path=args.path, scene=args.scene,
                       fp_mode=args.fp_mode, realtime=args.realtime, processes=args.processes, hold=args.hold,
                       intervals=args.intervals, video=args.video, fidelity=args.fidelity, seed=args.seed,
                       faults=tuple(args.fault), robust=args.robust, mass_change=args.mass_change)
    try:
        res = run_demo(opts)
    except DemoInterrupted as exc:
        print(f"dual-grasp demo: {exc}", file=sys.stderr)
        return 130
    print(f"wrote {res.plan_file}, {res.bag}, {res.report}" + "".join(f"\n  {p.name}" for p in res.plots))
    if (v := res.video) is not None:
        print(f"  {v.file.name}: {v.frames} frames {v.width}×{v.height} at {v.fps:g} fps, {v.size_bytes / 1e3:.0f} kB, "
              f"{v.render_s_per_frame * 1e3:.0f} ms per frame to render, {v.total_s:.1f} s in all")
    print(summary_table(res))
    return _verdict_code(judge(res.metrics))


def _campaign(args: argparse.Namespace) -> int:
    from dual_grasp.app.campaign import CampaignSpec, Cluster, run_campaign

    spec = CampaignSpec(plan=args.plan, compare=args.compare, scene=args.scene, samples=args.samples, seed=args.seed,
                        vary=tuple(args.vary), hold=args.hold)
    run = run_campaign(spec, args.out, Cluster(args.workers, args.scheduler, args.timeout))
    print(f"wrote {run.out / 'samples.parquet'} ({len(run.rows)} rows: {run.ran} run now, {run.resumed} done before), "
          f"{run.report}" + "".join(f"\n  {p.name}" for p in run.plots))
    print("\n".join(run.summary))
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
    p = sub.add_parser("simulate", help="execute plan.json in the MuJoCo closed loop without ROS and analyse it")
    p.add_argument("--plan", type=FsPath, required=True, help="plan.json to execute")
    p.add_argument("--scene", type=FsPath, help="scene YAML the plan was made for (default: the shipped one)")
    p.add_argument("--hold", type=float, default=1.0, help="s of hold after s = 1 (default 1)")
    p.add_argument("--out", type=FsPath, required=True, help="directory for report.md, metrics.json, summary.txt, PNGs")
    _add_fidelity_args(p)
    p.set_defaults(func=_simulate)
    p = sub.add_parser("analyze", help="report.md and plots of a recorded run (paper §5.3, Tables 1-3, Figs 12, 14-19)")
    p.add_argument("bag", type=FsPath, help="run.mcap written by recorder_node")
    p.add_argument("--plan", type=FsPath, help="plan.json (default: the recorded /dual_grasp/plan)")
    p.add_argument("--out", type=FsPath, required=True, help="directory for report.md, metrics.json and PNGs")
    p.add_argument("--tool-mass", type=float,
                   help="kg below each F/T sensor, whose inertia is added back to the readings (default: the shipped "
                        "palm and pad, as the controllers' tool_mass)")
    p.set_defaults(func=_analyze)
    p = sub.add_parser("replay", help="republish a recorded run with its types, timing and QoS")
    p.add_argument("bag", type=FsPath, help="run.mcap")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    p.add_argument("--topics", nargs="+", help="only these topics (default: all)")
    p.add_argument("--clock", action="store_true", help="also publish /clock from the recorded log time")
    p.set_defaults(func=_replay)
    p = sub.add_parser("demo", help="plan, execute in the simulator with every node, record and analyse one grasp")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--motion", default="6d1", help="a shipped path (config/paths/NAME.yaml); default 6d1")
    src.add_argument("--path", type=FsPath, help="a path YAML file")
    p.add_argument("--scene", type=FsPath, help="scene YAML (default: the shipped config/scene.yaml)")
    p.add_argument("--fp-mode", choices=("constant", "variable"), default="variable", help="f_p mode")
    p.add_argument("--intervals", type=int, default=0, help="shooting intervals N (default: the planner's)")
    p.add_argument("--hold", type=float, default=0.5, help="s of hold after s = 1 (default 0.5)")
    p.add_argument("--out", type=FsPath, default=FsPath("runs/demo"), help="run directory (default runs/demo)")
    p.add_argument("--realtime", action="store_true", help="wall-clock paced simulator (default: lockstep)")
    p.add_argument("--processes", action="store_true", help="each node as its own process over DDS")
    p.add_argument("--video", action="store_true", help="also render the run offscreen to run.mp4 (one process only)")
    p.add_argument("--robust", action="store_true", help="plan for every box of the scene's uncertainty: section")
    p.add_argument("--mass-change", default="", metavar="FACTOR@T",
                   help="the simulated box's mass x FACTOR at T s after s = 0, then a re-plan through the planner "
                        "service that the controllers switch to on the fly (a heavier box needs --robust)")
    _add_fidelity_args(p)
    p.set_defaults(func=_demo)
    p = sub.add_parser("request", help="ask a running planner_node for a plan (/planner/plan_grasp), like "
                                        "ros2 service call")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--motion", help="a shipped path (config/paths/NAME.yaml), e.g. 6d1")
    src.add_argument("--path", type=FsPath, help="a path YAML file, sent inline")
    p.add_argument("--fp-mode", choices=("constant", "variable"), help="f_p mode (default: the node's)")
    p.add_argument("--friction", choices=("paper", "limit_surface"), help="friction model (default: the node's)")
    p.add_argument("--start-delay", type=float, help="s from now to the execution start (default: the node's; "
                                                     "at least the controllers' 3 s pre-squeeze)")
    p.add_argument("--intervals", type=int, default=0, help="shooting intervals N (default: the node's)")
    p.add_argument("--no-publish", action="store_true", help="only answer; do not publish on /dual_grasp/plan")
    p.add_argument("--out", type=FsPath, help="also write the plan as plan.json here")
    p.add_argument("--timeout", type=float, default=300.0, help="s to wait for the planner and its answer")
    p.set_defaults(func=_request)
    p = sub.add_parser("campaign", help="run a plan in the closed loop on many boxes and fake hardware drawn at "
                                         "random, on Dask; rows to samples.parquet, report.md with the slip rate")
    p.add_argument("--plan", type=FsPath, required=True, help="plan.json to run")
    p.add_argument("--compare", type=FsPath, help="a second plan.json run on the same samples (e.g. the nominal plan)")
    p.add_argument("--scene", type=FsPath, help="scene YAML the plans were made for, which the controllers use "
                                                "(default: the shipped one)")
    p.add_argument("--samples", type=int, required=True, help="samples per plan")
    p.add_argument("--seed", type=_seed, default=0, help="campaign seed: sample i draws from (seed, i) (default 0)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=LO:HI",
                   help="draw KEY uniformly in [LO, HI] per sample (repeatable): mass, e_x, e_y, mu, fp_scale, seed "
                        "(integers), fidelity=ur10e,ideal, or a driver parameter (docs/campaign.md); KEY=VALUE fixes "
                        "it")
    p.add_argument("--hold", type=float, default=1.0, help="s of hold after s = 1 (default 1)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this running dask scheduler's workers "
                                                                   "instead of a local cluster")
    p.add_argument("--timeout", type=float, default=10.0, help="s to reach --scheduler and see a worker (default 10)")
    p.add_argument("--out", type=FsPath, required=True, help="campaign directory (re-run to resume)")
    p.set_defaults(func=_campaign)
    p = sub.add_parser("preflight", help="check both arms' drivers on the live ROS graph before a grasp (topics at "
                                          "rate, joint names, wrench frame, F/T at rest, program, services)")
    p.add_argument("--timeout", type=float, default=5.0, help="s to wait for the drivers and their answers (default 5)")
    p.add_argument("--window", type=float, default=1.0, help="s of measurement after zeroing (default 1)")
    p.add_argument("--min-rate", type=float, default=490.0, help="Hz, least joint-state and wrench rate (default 490)")
    p.add_argument("--max-stamp-age", type=float, default=0.05,
                   help="s, largest age of the newest stamp and of the median latency (default 0.05)")
    p.add_argument("--frame-id", default="{side}_tool0_controller",
                   help="expected wrench frame_id, {side} = left|right (default {side}_tool0_controller, UR driver "
                        ">= 3.8.0; the fake hardware's ideal profile: {side}_palm)")
    p.add_argument("--controllers", action="store_true",
                   help="the admittance controllers must be running too (default: their rows are information)")
    p.set_defaults(func=_preflight)
    p = sub.add_parser("recover", help="finalise the MCAP of a killed recorder (up to its last complete chunk)")
    p.add_argument("bag", type=FsPath, help="truncated run.mcap")
    p.add_argument("--out", type=FsPath, required=True, help="finalised copy to write")
    p.set_defaults(func=_recover)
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
