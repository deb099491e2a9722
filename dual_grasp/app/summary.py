"""The demo's summary: the run's rows of Tables 1-3, slip, friction cone, speed, the recording and the verdict."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dual_grasp.analysis.report import slip_flag_text, window_text
from dual_grasp.analysis.verdict import judge

if TYPE_CHECKING:
    from dual_grasp.app.demo import DemoResult


def summary_table(res: DemoResult) -> str:
    """The run's rows of Tables 1-3, slip, friction cone, speed and, last, the verdict, as fixed-width text."""
    m = res.metrics
    p = m.planned
    fmt = lambda x, f=".3f": "-" if x is None else format(x, f)  # noqa: E731
    lines = [
        f"run {res.out}: {m.motion}, {m.fp_mode} f_p, {p.friction_model} friction model; fake hardware "
        f"{res.fidelity}, seed {res.seed}" + (f", faults {', '.join(res.faults)}" if res.faults else ""),
        f"Table 1   |rd|max {m.rd_max:.2f} m/s (plan {p.rd_max:.2f})   |rdd|max {m.rdd_max:.2f} m/s² "
        f"(plan {p.rdd_max:.2f})   |w|max {m.omega_max:.2f} rad/s (plan {p.omega_max:.2f})   "
        f"|wd|max {m.omegad_max:.2f} rad/s² (plan {p.omegad_max:.2f})",
        f"Table 2   t_e {m.t_e:.3f} s (achieved {fmt(m.t_e_achieved)} s)   f_p(0) {p.fp_0:.1f} N   "
        f"f_p,max {p.fp_max:.1f} N   f_p,med {p.fp_med:.1f} N (measured {fmt(m.fp_meas_med, '.1f')} N)",
        "Table 3   palm   eps_max %  eps_med %  palm-box mm  deg  max fT/(mu fN)  at/outside cone",
    ]
    for side, q in m.palms.items():
        lines.append(f"          {side:<6} {q.eps_max:+9.2f} {q.eps_med:+10.2f} {fmt(q.slip_mm):>12} "
                     f"{fmt(q.slip_deg, '.2f'):>5} {q.friction_max:15.3f} {q.outside_cone:6d} / {q.cone_samples}")
    lines += [
        f"cone window: {window_text(m)}; controller aborts: {m.aborts}; {slip_flag_text(m)}",
        f"speed     {res.realtime_factor:.2f}x real time ({res.sim_time:.2f} s sim in {res.exec_wall:.2f} s wall); "
        f"planning {res.plan_wall:.1f} s; total {res.total_wall:.1f} s",
    ]
    if res.replan:
        lines.append(res.replan)
    if res.published:
        lost = {k: v - res.recorded.get(k, 0) for k, v in res.published.items() if v != res.recorded.get(k, 0)}
        lines.append("recording: " + ("no message lost" if not lost else f"LOST {lost}") +
                     f" ({sum(res.recorded.values())} messages)")
    lines.append(str(judge(m)))
    return "\n".join(lines)
