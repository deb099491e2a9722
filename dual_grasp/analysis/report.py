"""``report.md`` of a recorded run: Tables 1-3 for the run (paper §5.3), friction, slip, net force, controller."""

from __future__ import annotations

import json
import os
from pathlib import Path as FsPath
from typing import Any

from dual_grasp.analysis.run import CONE_LIMIT, RunMetrics
from dual_grasp.analysis.verdict import (
    CONE_RUN_S,
    PALM_MOTION_DEG,
    PALM_MOTION_MM,
    TRUE_SLIP_DEG,
    TRUE_SLIP_MM,
    judge,
)
from dual_grasp.topics import OBJECT_POSE_TOPIC


def _f(x: float | None, fmt: str = ".2f") -> str:
    return "–" if x is None else format(x, fmt)


def joint_speed_note(ratio: float, qd_max: float) -> str:
    """What a measured max |q̇_i|/q̇_max,i means, in words; ``qd_max`` (rad/s) is the largest planner limit."""
    if ratio <= 1.0:
        return "within the planner's joint-speed limit."
    return (f"{(ratio - 1.0) * 100:.1f} % above the joint-speed limit the planner used (eq 29e, q̇_max up to "
            f"{qd_max:.2f} rad/s): the plan keeps every joint ≤ 1, the admittance corrections add to it.")


def slip_flag_text(m: RunMetrics) -> str:
    """The controllers' slip flag (AdmittanceState.slip_detected) over the grasp window, one line."""
    if m.slip_flags is None:
        return "controller slip flag: not recorded"
    parts = [f"{side} {'never set' if f.onsets == 0 else f'set {f.onsets}× for {f.flagged_s:.2f} s in all, first at t = {f.first_t:.3f} s'}"  # noqa: E501
             for side, f in m.slip_flags.items()]
    return "controller slip flag (its F/T friction estimate, not ground truth): " + "; ".join(parts)


def window_text(m: RunMetrics) -> str:
    """The grasp window [0, release or end of record] in words."""
    end = m.grasp_window[1]
    return f"t = 0 to {'the release' if m.released else 'the end of the record'} at {end:.3f} s"


def render_report(m: RunMetrics, bag: str, plots: list[FsPath]) -> str:
    """Markdown text of the report (field meanings in docs/recording.md)."""
    p = m.planned
    note = " (recovered: the recorder was killed; read up to its last complete chunk)" if m.recovered else ""
    v = judge(m)
    L = [f"# Run report: {m.motion} ({m.fp_mode} f_p, {p.friction_model} friction model)", "",
         f"**{'Box held: yes' if v.held else 'Box held: NO'}** — " + "; ".join(v.reasons) + ".", "",
         f"Not held means: a controller abort; palm-to-box motion > {PALM_MOTION_MM:g} mm or > {PALM_MOTION_DEG:g}° "
         f"(the pads' deflection alone is about 2 mm / 2°); true contact slip > {TRUE_SLIP_MM:g} mm or "
         f"> {TRUE_SLIP_DEG:g}° where the simulator's ground truth is known; the friction cone with the true μ "
         f"reached for more than {CONE_RUN_S * 1e3:g} ms in a row ({window_text(m)}). docs/recording.md, \"Verdict\".",
         "",
         f"- bag: `{bag}`{note}",
         f"- plan: {m.plan_source}; time zero = its execution start (GraspPlan header.stamp)",
         f"- achieved kinematics from: {m.kinematics_source}"
         + ("" if m.kinematics_source == OBJECT_POSE_TOPIC
            else " (no ground-truth object pose recorded: planned values)"),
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
        L += ["", f"## Friction cone (true μ = {m.mu:g}, {window_text(m)})", "",
              f"Samples at or outside the cone: ratio ≥ {CONE_LIMIT:g} (a sliding contact's friction saturates at "
              "the cone; +inf where the contact opened, f̂_N ≤ 0). Coupled: √((f̂_T/μ)² + (t̂_N/μ_t)²)/f̂_N, "
              "μ_t = (2/3)μR, the ellipsoidal limit surface with the true μ (needs the simulator's contact torque).",
              "", "| palm | max \\|f̂_T\\|/(μ f̂_N) | at or outside | of | longest stretch (ms) | max coupled |",
              "|---|---|---|---|---|---|"]
        for side, q in m.palms.items():
            L.append(f"| {side} | {q.friction_max:.3f} | {q.outside_cone} | {q.cone_samples} | "
                     f"{q.cone_run_s * 1e3:.0f} | {_f(q.coupled_max, '.3f')} |")
    else:
        L.append("No palm force topic recorded (`/sim/<side>/contact_wrench` or the F/T wrench): no Table 3.")
    L += ["", "## Slip (palm pose from joint states vs /sim/object_pose, from t = 0)", ""]
    slips = {k: q for k, q in m.palms.items() if q.slip_mm is not None}
    if slips:
        L += ["| palm | palm-to-box translation (mm) | palm-to-box rotation (deg) | true slip (mm) | true slip (deg) |",
              "|---|---|---|---|---|"]
        L += [f"| {k} | {q.slip_mm:.3f} | {q.slip_deg:.3f} | {_f(q.true_slip_mm, '.3f')} | "
              f"{_f(q.true_slip_deg, '.3f')} |" for k, q in slips.items()]
        L.append("")
        L.append("Palm-to-box motion includes the elastic pad deflection of the simulator (docs/sim.md); true slip, "
                 "contact against box, is known in `dual-grasp simulate` only (– otherwise).")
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
        qd_max = max(m.qd_max)
        L.append("| arm | max \\|q̇\\|/q̇max measured | meaning |\n|---|---|---|")
        L += [f"| {k} | {r:.3f} | {joint_speed_note(r, qd_max)} |" for k, r in m.qd_ratio_max.items()]
        L += ["", "The controller caps its commands at the UR10e's hardware limits (scene `limits.qd_hw_max`), "
              "which are higher than the planner's."]
    else:
        L.append("No joint states recorded.")
    L += ["", "## Admittance controllers", ""]
    if m.transitions:
        L += [f"aborts: {m.aborts}; {slip_flag_text(m)}", "",
              "| t (s) | side | state | reason |", "|---|---|---|---|"]
        L += [f"| {t:.3f} | {side} | {name} | {reason or '–'} |" for t, side, name, reason in m.transitions]
        if not any(reason for *_, reason in m.transitions):
            L += ["", "No reasons recorded (– ): the source of this run keeps the controllers' states only."]
    else:
        L.append("No `/<side>/admittance/state` recorded.")
    if plots:
        L += ["", "## Plots", ""] + [f"![{f.stem}]({f.name})" for f in plots]
    return "\n".join(L) + "\n"


def write_report(m: RunMetrics, bag: str, plots: list[FsPath], outdir: str | os.PathLike[str],
                 extra: dict[str, Any] | None = None) -> FsPath:
    """Write report.md and metrics.json (the metrics, ``verdict`` and ``extra``'s keys) into ``outdir``.

    Returns report.md's path.
    """
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    d = {**m.to_dict(), "verdict": judge(m).to_dict(), **(extra or {})}
    (out / "metrics.json").write_text(json.dumps(d, indent=1, default=float), encoding="utf-8")
    f = out / "report.md"
    f.write_text(render_report(m, bag, plots), encoding="utf-8")
    return f
