"""``dual-grasp simulate``: a plan executed in the ROS-free closed loop, analysed like a recorded run."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from dual_grasp.analysis.report import write_report
from dual_grasp.analysis.run import RunData, compute_metrics
from dual_grasp.analysis.run_plots import plot_run
from dual_grasp.app.closed_loop import ClosedLoopResult, run_closed_loop
from dual_grasp.control.admittance import State
from dual_grasp.errors import DualGraspError
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.sim.simulator import SimulatorWarning


@dataclass(frozen=True)
class SimulateOutput:
    """Files written by :func:`simulate` and its printed summary."""

    report: FsPath
    plots: list[FsPath]
    summary: str


def closed_loop_run_data(res: ClosedLoopResult, plan: Plan) -> RunData:
    """The closed loop's ground truth as the analysis's RunData (times from the plan's s = 0)."""
    t = res.t - res.t_start
    T = np.repeat(np.eye(4)[None], len(t), axis=0)
    T[:, :3, :3], T[:, :3, 3] = res.object_rot, res.object_pos
    data = RunData(plan=plan, plan_source="--plan", object_pose=(t, T))
    for j, side in enumerate(SIDES):
        data.joints[side] = (t, res.q[:, j], res.qd[:, j])
        data.contact[side] = (t, res.contact_force[:, j])
        for k in np.flatnonzero(np.diff(res.state[:, j], prepend=-1)):  # the state changes
            data.states.append((float(t[k]), side, State(res.state[k, j]).name, "", float(res.coupled_ratio[k, j]),
                                False))
    data.states.sort()
    return data


def simulate_summary(res: ClosedLoopResult, plan: Plan, wall: float) -> str:
    """Slip (contact-vs-box), ε per palm (contact truth and F/T) and the friction cone, as fixed-width text."""
    m = res.metrics
    held = res.t > res.t_start
    lines = [f"simulate {plan.motion}: {plan.fp_mode} f_p, {plan.params.friction_model} friction model, "
             f"t_e {res.t_e:.3f} s; {res.t[-1]:.2f} s simulated in {wall:.1f} s wall",
             "palm   eps_max %  eps_med %  (F/T: max  med)  slip mm  slip deg  max fT/(mu fN)  max coupled  "
             "outside cone"]
    for j, side in enumerate(SIDES):
        outside = int((res.sliding_ratio[held, j] >= 1.0).sum())
        lines.append(f"{side:<6} {m[f'eps_max_{side}']:+9.2f} {m[f'eps_med_{side}']:+10.2f}  "
                     f"({m[f'eps_ft_max_{side}']:+6.2f} {m[f'eps_ft_med_{side}']:+6.2f})  "
                     f"{res.slip[:, j, 0].max():7.3f} {res.slip[:, j, 1].max():9.3f} "
                     f"{res.sliding_ratio[held, j].max():15.3f} {res.coupled_ratio[held, j].max():12.3f} "
                     f"{outside:6d} / {int(held.sum())}")
    lines.append(f"friction cone (true mu): {'inside at every held sample' if m['inside_cone'] else 'VIOLATED'}; "
                 f"controller aborted: {'yes' if m['aborted'] else 'no'}")
    return "\n".join(lines)


def simulate(plan_file: FsPath, scene_file: FsPath | None, hold: float, out: FsPath) -> SimulateOutput:
    """Run ``plan_file`` in the closed loop for its scene (hold ``hold`` s after s = 1) and analyse it into ``out``."""
    plan = Plan.read_json(plan_file)
    scene = load_scene(scene_file)
    t0 = time.perf_counter()
    try:
        res = run_closed_loop(plan, scene, hold_time=hold)
    except SimulatorWarning as exc:
        raise DualGraspError(f"the simulation left its valid regime ({exc}); check the plan and --scene") from None
    wall = time.perf_counter() - t0
    data = closed_loop_run_data(res, plan)
    metrics = compute_metrics(data)
    plots = plot_run(data, out)
    report = write_report(metrics, f"{plan_file} (dual-grasp simulate: closed loop without ROS, no bag)", plots,
                          out)
    (out / "metrics.json").write_text(json.dumps({**metrics.to_dict(), "closed_loop": res.metrics}, indent=1,
                                                      default=float), encoding="utf-8")
    summary = simulate_summary(res, plan, wall)
    (out / "summary.txt").write_text(summary + "\n", encoding="utf-8")
    return SimulateOutput(report=report, plots=plots, summary=summary)


