"""``dual-grasp simulate``: a plan executed in the ROS-free closed loop, analysed like a recorded run."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from dual_grasp.analysis.report import joint_speed_note, window_text, write_report
from dual_grasp.analysis.run import RunData, RunMetrics, compute_metrics
from dual_grasp.analysis.run_plots import plot_run
from dual_grasp.analysis.verdict import Verdict, judge
from dual_grasp.app.closed_loop import ClosedLoopResult, run_closed_loop
from dual_grasp.control.admittance import State
from dual_grasp.errors import DualGraspError
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.sim.driver import FidelityProfile, fidelity_profile
from dual_grasp.sim.faults import FaultSchedule
from dual_grasp.sim.simulator import SimulatorWarning


@dataclass(frozen=True)
class SimulateOutput:
    """Files written by :func:`simulate`, its printed summary and the run's verdict (exit code: the CLI's)."""

    report: FsPath
    plots: list[FsPath]
    summary: str
    verdict: Verdict


def closed_loop_run_data(res: ClosedLoopResult, plan: Plan) -> RunData:
    """The closed loop's ground truth as the analysis's RunData (times from the plan's s = 0).

    Contact-against-box slip becomes ``true_slip``, the contact wrenches ``contact`` (force and torsion,
    so the coupled friction ratio is computed too). The closed loop records the controllers' state changes
    with their reasons, not their slip flag (``slip_detected`` None).
    """
    t = res.t - res.t_start
    T = np.repeat(np.eye(4)[None], len(t), axis=0)
    T[:, :3, :3], T[:, :3, 3] = res.object_rot, res.object_pos
    data = RunData(plan=plan, plan_source="--plan", object_pose=(t, T))
    for j, side in enumerate(SIDES):
        data.joints[side] = (t, res.q[:, j], res.qd[:, j])
        data.contact[side] = (t, res.contact_wrench[:, j])
        data.true_slip[side] = (t, res.slip[:, j])
    data.states = [(float(t[k]), SIDES[j], State(state).name, reason, float(res.coupled_ratio[k, j]), None)
                   for k, j, state, reason in res.transitions]
    data.states.sort()
    return data


def simulate_summary(metrics: RunMetrics, res: ClosedLoopResult, plan: Plan, wall: float,
                     profile: FidelityProfile) -> str:
    """Verdict, then per palm ε (contact truth and F/T), slip and the friction cone, as fixed-width text.

    Slip and cone columns are the analysis's (``metrics``: the same window and ratio as report.md);
    ε from the F/T sensors is the closed loop's own (``res.metrics``).
    """
    cl = res.metrics
    fmt = lambda x, f=".3f": "-" if x is None else format(x, f)  # noqa: E731
    lines = [f"simulate {plan.motion}: {plan.fp_mode} f_p, {plan.params.friction_model} friction model, "
             f"t_e {res.t_e:.3f} s; {res.t[-1]:.2f} s simulated in {wall:.1f} s wall; fidelity {profile.name}, "
             f"seed {profile.seed}",
             str(judge(metrics)),
             "palm   eps_max %  eps_med %  (F/T: max  med)  slip mm  slip deg  palm-box mm  deg  "
             "max fT/(mu fN)  max coupled  at/outside cone"]
    for side, q in metrics.palms.items():
        lines.append(f"{side:<6} {q.eps_max:+9.2f} {q.eps_med:+10.2f}  "
                     f"({cl[f'eps_ft_max_{side}']:+6.2f} {cl[f'eps_ft_med_{side}']:+6.2f})  "
                     f"{fmt(q.true_slip_mm):>7} {fmt(q.true_slip_deg):>9} {fmt(q.slip_mm):>12} "
                     f"{fmt(q.slip_deg, '.2f'):>5} "
                     f"{q.friction_max:15.3f} {fmt(q.coupled_max):>12} {q.outside_cone:6d} / {q.cone_samples}")
    lines.append(f"cone window: {window_text(metrics)}; controller aborts: {metrics.aborts}")
    if metrics.qd_ratio_max:
        worst = max(metrics.qd_ratio_max.values())
        lines.append("max |qd|/qd_max: " + ", ".join(f"{k} {r:.3f}" for k, r in metrics.qd_ratio_max.items())
                     + f"; {joint_speed_note(worst, max(metrics.qd_max))}")
    return "\n".join(lines)


def simulate(plan_file: FsPath, scene_file: FsPath | None, hold: float, out: FsPath, fidelity: str = "ur10e",
             seed: int = 0, faults: Sequence[str] = ()) -> SimulateOutput:
    """Run ``plan_file`` in the closed loop for its scene (hold ``hold`` s after s = 1) on the ``fidelity`` profile
    with ``seed`` and the fault strings ``faults``, and analyse it into ``out``."""
    profile = fidelity_profile(fidelity, seed)
    schedule = FaultSchedule.from_specs(list(faults))
    plan = Plan.read_json(plan_file)
    scene = load_scene(scene_file)
    t0 = time.perf_counter()
    try:
        res = run_closed_loop(plan, scene, hold_time=hold, profile=profile, faults=schedule)
    except SimulatorWarning as exc:
        raise DualGraspError(f"the simulation left its valid regime ({exc}); check the plan and --scene") from None
    wall = time.perf_counter() - t0
    data = closed_loop_run_data(res, plan)
    metrics = compute_metrics(data)
    plots = plot_run(data, out)
    report = write_report(metrics, f"{plan_file} (dual-grasp simulate: closed loop without ROS, no bag)", plots,
                          out, extra={"closed_loop": res.metrics})
    summary = simulate_summary(metrics, res, plan, wall, profile)
    (out / "summary.txt").write_text(summary + "\n", encoding="utf-8")
    return SimulateOutput(report=report, plots=plots, summary=summary, verdict=judge(metrics))
