"""``report.md`` of a recorded run: Tables 1-3 for the run (paper §5.3), friction, slip, net force, controller."""

from __future__ import annotations

import json
import os
from pathlib import Path as FsPath

from dual_grasp.analysis.run import OBJECT_TOPIC, RunMetrics


def _f(x: float | None, fmt: str = ".2f") -> str:
    return "–" if x is None else format(x, fmt)


def render_report(m: RunMetrics, bag: str, plots: list[FsPath]) -> str:
    """Markdown text of the report (field meanings in docs/recording.md)."""
    p = m.planned
    note = " (recovered: the recorder was killed; read up to its last complete chunk)" if m.recovered else ""
    L = [f"# Run report: {m.motion} ({m.fp_mode} f_p, {p.friction_model} friction model)", "",
         f"- bag: `{bag}`{note}",
         f"- plan: {m.plan_source}; time zero = its execution start (GraspPlan header.stamp)",
         f"- achieved kinematics from: {m.kinematics_source}"
         + ("" if m.kinematics_source == OBJECT_TOPIC else " (no ground-truth object pose recorded: planned values)"),
         "", "## Table 1: object velocity and acceleration maxima", "",
         "| | \\|ṙ\\|max (m/s) | \\|r̈\\|max (m/s²) | \\|ω\\|max (rad/s) | \\|ω̇\\|max (rad/s²) |",
         "|---|---|---|---|---|",
         f"| planned | {p.rd_max:.2f} | {p.rdd_max:.2f} | {p.omega_max:.2f} | {p.omegad_max:.2f} |",
         f"| achieved | {m.rd_max:.2f} | {m.rdd_max:.2f} | {m.omega_max:.2f} | {m.omegad_max:.2f} |",
         "", "## Table 2: motion time and squeeze", "",
         "| t_e plan (s) | t_e achieved (s) | f_p(0) (N) | f_p,max (N) | f_p,med (N) | measured f_p,med (N) "
         "| t_lb (s) |",
         "|---|---|---|---|---|---|---|",
         f"| {m.t_e:.3f} | {_f(m.t_e_achieved, '.3f')} | {p.fp_0:.1f} | {p.fp_max:.1f} | {p.fp_med:.1f} | "
         f"{_f(m.fp_meas_med, '.1f')} | {_f(p.t_lb)} |",
         "", "## Table 3: normal-force accuracy indexes (eqs 36-38, over the motion period)", ""]
    if m.palms:
        L += ["| palm | source | \\|f_N\\|max exp (N) | \\|f_N\\|max mod (N) | ε_max (%) | \\|f_N\\|med exp (N) | "
              "\\|f_N\\|med mod (N) | ε_med (%) | samples |", "|---|---|---|---|---|---|---|---|---|"]
        for side, q in m.palms.items():
            L.append(f"| {side} | `{q.source}` | {q.fN_max_exp:.2f} | {q.fN_max_mod:.2f} | {q.eps_max:+.1f} | "
                     f"{q.fN_med_exp:.2f} | {q.fN_med_mod:.2f} | {q.eps_med:+.1f} | {q.samples} |")
        L += ["", "## Friction cone (true μ of the plan's parameters)", "",
              "| palm | max \\|f̂_T\\|/(μ\\|f̂_N\\|) | samples outside the cone | of |", "|---|---|---|---|"]
        for side, q in m.palms.items():
            L.append(f"| {side} | {q.friction_max:.3f} | {q.outside_cone} | {q.samples} |")
    else:
        L.append("No palm force topic recorded (`/sim/<side>/contact_wrench` or the F/T wrench): no Table 3.")
    L += ["", "## Slip (ground truth: palm pose from joint states vs /sim/object_pose, from t = 0)", ""]
    slips = {k: q for k, q in m.palms.items() if q.slip_mm is not None}
    if slips:
        L += ["| palm | max relative translation (mm) | max relative rotation (deg) |", "|---|---|---|"]
        L += [f"| {k} | {q.slip_mm:.3f} | {q.slip_deg:.3f} |" for k, q in slips.items()]
        L.append("")
        L.append("Palm-to-object motion includes the elastic pad deflection of the simulator (docs/sim.md).")
    else:
        L.append("No simulator ground truth (object pose and joint states) recorded.")
    L += ["", "## Net force on the object (eq 2a)", ""]
    if m.net_force_rms is not None:
        x, y, z = m.net_force_rms
        L.append(f"rms of Σf̂ − Σf in F_l over the motion: T_x {x:.2f} N, T_y {y:.2f} N, N {z:.2f} N")
    else:
        L.append("Needs the forces of both palms.")
    L += ["", "## Joint speeds (Fig 12)", ""]
    if m.qd_ratio_max:
        L.append("| arm | max \\|q̇\\|/q̇max measured |\n|---|---|")
        L += [f"| {k} | {v:.3f} |" for k, v in m.qd_ratio_max.items()]
    else:
        L.append("No joint states recorded.")
    L += ["", "## Admittance controllers", ""]
    if m.transitions:
        L += [f"aborts: {m.aborts}; state messages flagging slip: {m.slip_flags}", "",
              "| t (s) | side | state | reason |", "|---|---|---|---|"]
        L += [f"| {t:.3f} | {side} | {name} | {reason} |" for t, side, name, reason in m.transitions]
    else:
        L.append("No `/<side>/admittance/state` recorded.")
    if plots:
        L += ["", "## Plots", ""] + [f"![{f.stem}]({f.name})" for f in plots]
    return "\n".join(L) + "\n"


def write_report(m: RunMetrics, bag: str, plots: list[FsPath], outdir: str | os.PathLike[str]) -> FsPath:
    """Write report.md and metrics.json into ``outdir``; returns report.md's path."""
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(m.to_dict(), indent=1, default=float), encoding="utf-8")
    f = out / "report.md"
    f.write_text(render_report(m, bag, plots), encoding="utf-8")
    return f
