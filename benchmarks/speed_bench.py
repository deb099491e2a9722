"""Planning speed: fresh plans and re-plans on the shipped motions and on seeded random 6D paths.

For every path × f_p mode it prints the median (of --repeat) wall time of ``plan_grasp`` and of
each of its phases (coefficient table, bound + warm start, OCP build, IPOPT, sampling + fine-grid
re-check; ``plan.extras["timing"]``), the IPOPT iterations per stage, the objective, the worst
re-check ratio and, next to it, the plain formulation (:mod:`dual_grasp.planning.plain`: q in the
state, RK4, node-only constraints, cold start) at N = 60 on the same path. Then re-plans: from
T = 0.1, 0.25, 0.4 × t_e of each variable- and constant-mode plan with the box mass × 0.8 and
× 1.2, the wall time, the IPOPT time and iterations, and the state jump at T (≤ 1e-9). Ends with
the medians and worst cases against the targets, over all plans and for each f_p mode alone. 'cpu'
is the process CPU time of the same calls: on a shared, overloaded machine it is close to what the
wall time would be on an idle one.

    python benchmarks/speed_bench.py [--random 10] [--seed 17] [--repeat 3] [--no-plain]
        [--friction paper|limit_surface] [--json out.json]

Random paths: degree-4 B-splines from the shipped start pose (r = (0.6, 0, 0.4) m, θ = 0) through
7 control points drawn uniformly in the shipped paths' workspace box (x 0.52-0.70, y -0.20-0.22,
z 0.36-0.75 m; about x -0.15-0.20, about y -0.85-0.50, about z -0.05-0.03 rad) back to the start
pose, kept when 0.85 m <= length <= 1.6 m and both arms track their home IK branch on 1001 points
with manipulability >= 0.05 and joint steps <= 0.05 rad (test/test_model_paths.py's criteria).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import casadi  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.errors import DualGraspError, ReachabilityError  # noqa: E402
from dual_grasp.model.kinematics import Arm, track_ik  # noqa: E402
from dual_grasp.model.palms import palm_motion  # noqa: E402
from dual_grasp.model.path import Path, motion_path  # noqa: E402
from dual_grasp.model.plan import Plan  # noqa: E402
from dual_grasp.model.scene import Scene, load_scene  # noqa: E402
from dual_grasp.planning.plain import PlainOcp  # noqa: E402
from dual_grasp.planning.planner import PlanOptions, plan_grasp, prepare, sample_plan, start_at  # noqa: E402

MOTIONS = ("3d1", "3d2", "6d1", "6d2")
MODES = ("constant", "variable")
PLAIN_INTERVALS = 60
REPLAN_AT = (0.1, 0.25, 0.4)  # × t_e: the first half of the motion
MASS_FACTORS = (0.8, 1.2)
START = (np.array([0.6, 0.0, 0.4]), np.zeros(3))
BOX = (np.array([0.52, -0.20, 0.36]), np.array([0.70, 0.22, 0.75]))
ANGLES = (np.array([-0.15, -0.85, -0.05]), np.array([0.20, 0.50, 0.03]))
PHASES = ("coefficients_s", "bound_s", "build_s", "ipopt_s", "sampling_s", "total_s")
TARGETS = {"fresh median": 0.5, "fresh worst": 1.0, "re-plan median": 0.15}


def machine() -> str:
    """One line naming the machine, its load and the library versions."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, load {load:.2f}, "
            f"python {platform.python_version()}, casadi {casadi.__version__}, numpy {np.__version__}")  # fmt: skip


def reachable(scene: Scene, path: Path) -> bool:
    """Both arms track their home IK branch on 1001 points (manipulability ≥ 0.05, steps ≤ 0.05 rad)."""
    s = np.linspace(0.0, 1.0, 1001)
    unit = path.motion(s, np.zeros_like(s), np.zeros_like(s))
    for side in ("left", "right"):
        arm = Arm.from_setup(scene.robot(side))
        try:
            track_ik(arm, palm_motion(scene, side, unit).T, scene.robot(side).home_q, s, side,
                     min_manipulability=0.05, max_step=0.05)  # fmt: skip
        except ReachabilityError:
            return False
    return True


def random_paths(scene: Scene, count: int, seed: int) -> list[Path]:
    """``count`` seeded random reachable 6D paths (see the module docstring)."""
    rng = np.random.default_rng(seed)
    out: list[Path] = []
    while len(out) < count:
        inner = 7
        pos = np.vstack([START[0], rng.uniform(*BOX, size=(inner, 3)), START[0]])
        ang = np.vstack([START[1], rng.uniform(*ANGLES, size=(inner, 3)), START[1]])
        path = Path(pos, ang, degree=4, name=f"rnd{len(out) + 1:02d}")
        if 0.85 <= path.length() <= 1.6 and reachable(scene, path):
            out.append(path)
    return out


def median_of(runs: list[Plan], key: str) -> float:
    return statistics.median(p.extras["timing"][key] for p in runs)


def timed(repeat: int, call: Callable[[], Plan]) -> tuple[list[Plan], float]:
    """``repeat`` results of ``call`` and the median process CPU time of one call (s)."""
    runs, cpu = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        runs.append(call())
        cpu.append(time.process_time() - c0)
    return runs, statistics.median(cpu)


def fresh(scene: Scene, path: Path, mode: str, repeat: int, opts: PlanOptions) -> dict[str, Any]:
    """Median phase times of ``repeat`` fresh plans, with the last plan's figures."""
    runs, cpu = timed(repeat, lambda: plan_grasp(scene, path, mode, opts))
    plan = runs[-1]
    row: dict[str, Any] = {key: median_of(runs, key) for key in PHASES}
    row["cpu_s"] = cpu
    row.update(path=path.name, mode=mode, objective=plan.objective, t_e=plan.t_e,
               worst=max(plan.extras["recheck"].values()),
               joint=max(v for k, v in plan.extras["recheck"].items() if "joint" in k),
               stages=[(st["stage"], st["iterations"]) for st in plan.extras["timing"]["stages"]],
               iterations=plan.solver.iterations, plan=plan)  # fmt: skip
    return row


def plain(scene: Scene, path: Path, mode: str, opts: PlanOptions) -> dict[str, Any]:
    """The plain formulation at N = PLAIN_INTERVALS: wall time (build + solve), objective, worst ratio."""
    prob = prepare(scene, path, mode, opts)
    setup = dataclasses.replace(prob.setup, intervals=PLAIN_INTERVALS)
    t0, c0 = time.perf_counter(), time.process_time()
    ocp = PlainOcp(scene, path, prob.coeffs, prob.constraints, setup)
    res = ocp.solve()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    worst = max(sample_plan(prob, res, setup, None, opts.max_dt, 0.0).extras["recheck"].values())
    return {"plain_s": wall, "plain_cpu_s": cpu, "plain_obj": res.objective, "plain_iter": res.iterations,
            "plain_worst": worst, "plain_status": res.status}  # fmt: skip


def replans(scene: Scene, plan: Plan, repeat: int, opts: PlanOptions) -> list[dict[str, Any]]:
    """Re-plans of ``plan`` from T in REPLAN_AT × t_e with the mass × MASS_FACTORS."""
    rows = []
    path = Path.from_dict(plan.path)
    for frac in REPLAN_AT:
        start = start_at(plan, frac * plan.t_e)
        for factor in MASS_FACTORS:
            changed = dataclasses.replace(scene, mass=factor * scene.mass)
            row: dict[str, Any] = {"path": plan.motion, "mode": plan.fp_mode, "at": start.t, "mass": factor}
            try:
                runs, cpu = timed(repeat, lambda c=changed, st=start: plan_grasp(c, path, plan.fp_mode, opts, start=st))
            except DualGraspError as exc:
                row["refused"] = str(exc)
                rows.append(row)
                continue
            new = runs[-1].samples
            got = np.array([[new.s[0], new.f_p[0]], [new.sd[0], new.fpd[0]], [new.sdd[0], new.fpdd[0]]])
            row.update({key: median_of(runs, key) for key in PHASES}, cpu_s=cpu, iterations=runs[-1].solver.iterations,
                       jump=float(np.max(np.abs(got - start.x))), worst=max(runs[-1].extras["recheck"].values()),
                       objective=runs[-1].objective)  # fmt: skip
            rows.append(row)
    return rows


def spread(values: list[float]) -> str:
    return f"median {statistics.median(values):.3f} s, worst {max(values):.3f} s (n = {len(values)})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=10, help="number of random 6D paths (default 10)")
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--repeat", type=int, default=3, help="runs per problem; times are medians")
    ap.add_argument("--no-plain", action="store_true", help="skip the plain formulation at N = 60 (slow)")
    ap.add_argument("--no-replan", action="store_true", help="skip the re-plans")
    ap.add_argument("--friction", choices=("paper", "limit_surface"))
    ap.add_argument("--motions", nargs="*", default=list(MOTIONS))
    ap.add_argument("--json", help="also write every row here")
    args = ap.parse_args()
    scene = load_scene()
    opts = PlanOptions(friction_model=args.friction)
    print(machine())
    paths = [motion_path(m) for m in args.motions] + random_paths(scene, args.random, args.seed)
    print(f"{len(paths)} paths ({args.random} random, seed {args.seed}); median of {args.repeat} runs; times in s; "
          "'coef' = constraint-coefficient table, 'bound' = convex bound + warm start, 'ipopt' = all IPOPT stages, "
          "'sample' = sampling + fine-grid re-check, 'total' = plan_grasp wall time; 'its' = IPOPT iterations per "
          "stage; 'jrat' = worst joint-speed ratio (1.0: the joint limit binds)\n")
    head = (f"{'path':<7}{'mode':<9}{'coef':>6}{'bound':>6}{'build':>6}{'ipopt':>6}{'sample':>7}{'total':>7}{'cpu':>6}"
            f"  {'its':<12}{'obj':>9}{'worst':>7}{'jrat':>6}")  # fmt: skip
    if not args.no_plain:
        head += f"{'plain60 s':>10}{'pl cpu':>7}{'pl obj':>9}{'obj/pl':>8}{'pl worst':>9}"
    print(head)
    rows: list[dict[str, Any]] = []
    reps: list[dict[str, Any]] = []
    show: Callable[[float], str] = lambda v: f"{v:6.2f}"  # noqa: E731
    for path in paths:
        for mode in MODES:
            try:
                r = fresh(scene, path, mode, args.repeat, opts)
            except DualGraspError as exc:
                print(f"{path.name:<7}{mode:<9}failed: {exc}", flush=True)
                rows.append({"path": path.name, "mode": mode, "failed": str(exc)})
                continue
            its = "+".join(str(n) for _, n in r["stages"])
            line = (f"{r['path']:<7}{mode:<9}{show(r['coefficients_s'])}{show(r['bound_s'])}{show(r['build_s'])}"
                    f"{show(r['ipopt_s'])}{r['sampling_s']:7.2f}{r['total_s']:7.2f}{show(r['cpu_s'])}  {its:<12}"
                    f"{r['objective']:9.2f}"
                    f"{r['worst']:7.3f}{r['joint']:6.2f}")  # fmt: skip
            if not args.no_plain:
                r.update(plain(scene, path, mode, opts))
                line += (f"{r['plain_s']:10.1f}{r['plain_cpu_s']:7.1f}{r['plain_obj']:9.2f}"
                         f"{r['objective'] / r['plain_obj']:8.4f}{r['plain_worst']:9.4f}")  # fmt: skip
            print(line, flush=True)
            if not args.no_replan:
                reps += replans(scene, r["plan"], args.repeat, opts)
            rows.append({k: v for k, v in r.items() if k != "plan"})
    ok = [r for r in rows if "failed" not in r]
    print("\nfresh plans, plan_grasp wall time:", spread([r["total_s"] for r in ok]), "; CPU time:",
          spread([r["cpu_s"] for r in ok]))
    for mode in MODES:
        print(f"  {mode:<9}", spread([r["total_s"] for r in ok if r["mode"] == mode]), "; CPU time:",
              spread([r["cpu_s"] for r in ok if r["mode"] == mode]))
    iters = [r["iterations"] for r in ok]
    print("  IPOPT alone:", spread([r["ipopt_s"] for r in ok]),
          f"; iterations median {statistics.median(iters):.0f}, max {max(iters)}")
    print(f"  fine-grid re-check passed: {sum(r['worst'] <= 1.01 for r in ok)} of {len(ok)}; joint-speed limit binding "
          f"(ratio >= 0.99) in {sum(r['joint'] >= 0.99 for r in ok)}")
    if not args.no_plain:
        print("  plain at N = 60:", spread([r["plain_s"] for r in ok]), "; CPU time:",
              spread([r["plain_cpu_s"] for r in ok]),
              f"; objective ratio ours/plain {min(r['objective'] / r['plain_obj'] for r in ok):.4f}"
              f"-{max(r['objective'] / r['plain_obj'] for r in ok):.4f}")
    if reps:
        done = [r for r in reps if "refused" not in r]
        print(f"\nre-plans from T = {', '.join(f'{f:g}' for f in REPLAN_AT)} × t_e, mass × "
              f"{', '.join(f'{f:g}' for f in MASS_FACTORS)}: {len(done)} planned, {len(reps) - len(done)} refused")
        for factor in MASS_FACTORS:
            sel = [r for r in done if r["mass"] == factor]
            if sel:
                print(f"  mass × {factor:g}: plan_grasp", spread([r["total_s"] for r in sel]), "; CPU time:",
                      spread([r["cpu_s"] for r in sel]), "; IPOPT",
                      spread([r["ipopt_s"] for r in sel]),
                      f"; iterations median {statistics.median(r['iterations'] for r in sel):.0f}")
        if done:
            print(f"  largest state jump at T: {max(r['jump'] for r in done):.1e}; worst re-check ratio "
                  f"{max(r['worst'] for r in done):.4f}")
        refused = [r for r in reps if "refused" in r]
        if refused:
            print(f"  refused, e.g. ({refused[0]['path']} {refused[0]['mode']}, T = {refused[0]['at']:.2f} s, mass × "
                  f"{refused[0]['mass']:g}): {refused[0]['refused']}")
    print("\ntargets (wall time; CPU time in brackets, the better guide on a shared machine):")
    done = [r for r in reps if "refused" not in r]
    got: dict[str, tuple[float, float, float]] = {}  # name -> (wall, CPU, target), s
    # the fresh-plan targets over all plans, then for each f_p mode alone
    for label, group in (("", ok), *((f", {mode}", [r for r in ok if r["mode"] == mode]) for mode in MODES)):
        if group:
            wall, cpu = [r["total_s"] for r in group], [r["cpu_s"] for r in group]
            got[f"fresh median{label}"] = (statistics.median(wall), statistics.median(cpu), TARGETS["fresh median"])
            got[f"fresh worst{label}"] = (max(wall), max(cpu), TARGETS["fresh worst"])
    if done:
        got["re-plan median"] = (statistics.median(r["total_s"] for r in done),
                                 statistics.median(r["cpu_s"] for r in done), TARGETS["re-plan median"])
    for name, (wall, cpu, limit) in got.items():
        verdict = "met" if cpu <= limit else "missed"
        print(f"  {name:<24} {wall:6.3f} s ({cpu:.3f} s CPU)  target <= {limit:g} s: {verdict}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"machine": machine(), "fresh": rows, "replans": reps}, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
