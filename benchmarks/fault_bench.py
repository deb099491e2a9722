"""Every fault of the fault catalogue on either arm, early and late in the motion: how the controllers stop.

The ROS-free closed loop (``dual_grasp.app.closed_loop``: the admittance controllers, the MuJoCo arms and box,
each arm's UR10e driver model on the ``ur10e`` profile) on the 6d1 plan (variable f_p). Per fault: the time from
the fault until both arms' joint speeds stay below 0.02 rad/s, the worst true normal force (simulator contact)
against fp_max + 10 N, the palm-to-box motion beyond that of the same run without a fault (the pads'
deflection), the true contact slip, how long the run goes on after the fault, the exit code ``dual-grasp
simulate`` would give (0 held, 3 not held: every fault must end a run with 3 unless the controllers recover
it, as the software tare does for ``tare_fail``), the controllers' first fault reason and who stopped whose arm
through its driver (``hand_back_control``). ``pause`` runs on either arm and on both together (25 ms: neither
controller may take the common stall for the other's silence, and at most one arm may be stopped).

Run: ``.venv/bin/python benchmarks/fault_bench.py [--motion 6d1] [--seed 0] [--kinds protective_stop ...]``
(about 5 s per run here; 32 runs and one without a fault).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dual_grasp.app.closed_loop import run_closed_loop
from dual_grasp.control.admittance import State
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.sim.driver import fidelity_profile
from dual_grasp.sim.faults import FROM_START, KINDS, LASTING, FaultSchedule

STALL = 0.1  # s, duration of a stall (stall, stall_wrench, pause) of one arm
BOTH = 0.025  # s, duration of the pause of both controllers together (a host that starves both)


def _specs(kind: str, side: str, t_e: float) -> list[tuple[str, list[str]]]:
    """(when, fault strings) of a kind on a side: timed kinds early (0.5 s into the motion) and late (1 s before
    its end); the others from the start. Side ``both`` (``pause`` only): both controllers paused together for
    ``BOTH`` s."""
    if kind in FROM_START:
        return [("start", [f"{kind}:{side}"])]
    sides, dur = (SIDES, BOTH) if side == "both" else ((side,), STALL)
    lasts = f"+{dur:g}" if kind in LASTING else ""
    return [(when, [f"{kind}:{sd}@{t:.2f}{lasts}" for sd in sides])
            for when, t in (("early", 0.5), ("late", t_e - 1.0))]


def _handbacks(res) -> str:
    """Who stopped whose arm through its driver (hand_back_control), if anyone."""
    calls = [n.split(" at t = ")[0] for n in res.notes if "hand_back_control" in n]
    return f"[{'; '.join(calls)}] " if calls else ""


def _reason(res) -> str:
    for _, _, state, reason in res.transitions:
        if state == State.ABORTED or reason.startswith("halt"):
            return reason
    return "-"


def _refusal(res) -> str:
    """For a start refused in the pre-squeeze: how long into it, and how long after the true normal force of a
    palm passed 2 N (``sign_force``: where a sensor of the wrong sign reads -2 N, what the sign check watches)."""
    t = res.t - res.t_start
    pre = [k for k, _, state, _ in res.transitions if state == State.PRESQUEEZE]
    ab = [k for k, _, state, _ in res.transitions if state == State.ABORTED]
    if not pre or not ab:
        return ""
    wrong = pre[0] + np.flatnonzero(res.f_n_true[pre[0]:].max(axis=1) > 2.0)
    after = f", {1e3 * (t[ab[0]] - t[wrong[0]]):.0f} ms after the true force passed 2 N" if wrong.size else ""
    return f" [refused {1e3 * (t[ab[0]] - t[pre[0]]):.0f} ms into the pre-squeeze{after}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motion", default="6d1")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    args = ap.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    scene = load_scene()
    plan = plan_grasp(scene, motion_path(args.motion), "variable", PlanOptions())
    profile = fidelity_profile("ur10e", args.seed)
    base = run_closed_loop(plan, scene, hold_time=1.0, profile=profile).metrics
    limit = plan.params.fp_max + 10.0
    print(f"{args.motion} variable f_p, t_e {plan.t_e:.3f} s, fp_max {plan.params.fp_max:g} N (limit {limit:g} N); "
          f"without a fault: palm-to-box {base['palm_mm']:.2f} mm, worst true f_N {base['fn_true_max']:.1f} N")
    print(f"{'fault':<16} {'side':<5} {'when':<5}  {'stop s':>6} {'max f_N':>7} {'palm+ mm':>8} {'slip mm':>7} "
          f"{'after s':>7}  exit  reason")
    for kind in args.kinds:
        for side in ("left", "right", "both") if kind == "pause" else SIDES:
            for when, specs in _specs(kind, side, plan.t_e):
                t0 = time.perf_counter()
                res = run_closed_loop(plan, scene, hold_time=1.0, profile=profile,
                                      faults=FaultSchedule.from_specs(specs))
                m = res.metrics
                held = not m["aborted"] and m["slip_mm"] <= 2.0 and m["inside_cone"]
                stop = m.get("stop_time", float("nan"))
                after = m.get("recorded_after_fault", float("nan"))
                print(f"{kind:<16} {side:<5} {when:<5}  {stop:6.3f} {m['fn_true_max']:7.1f} "
                      f"{m['palm_mm'] - base['palm_mm']:+8.2f} {m['slip_mm']:7.2f} {after:7.2f}  "
                      f"{0 if held else 3:>4}  {_reason(res)[:110]}{_refusal(res) if kind in FROM_START else ''}  "
                      f"{_handbacks(res)}({time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
