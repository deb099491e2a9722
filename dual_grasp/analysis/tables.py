"""The paper's Table 1 (object velocity/acceleration maxima) and Table 2 (t_e, f_p statistics)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dual_grasp.model.plan import Plan


@dataclass(frozen=True)
class PlanSummary:
    """One motion's rows of Tables 1 and 2 (units: m/s, m/s², rad/s, rad/s², s, N)."""

    motion: str
    fp_mode: str
    friction_model: str
    rd_max: float
    rdd_max: float
    omega_max: float
    omegad_max: float
    t_e: float
    fp_0: float
    fp_max: float
    fp_med: float  # mean over the samples, as eq 38 averages
    t_lb: float | None

    @property
    def t_ratio(self) -> float | None:
        """t_e / t_lb, the distance from the jerk-free optimum."""
        return self.t_e / self.t_lb if self.t_lb else None


def summarize(plan: Plan) -> PlanSummary:
    """Table 1 and Table 2 figures of a plan."""
    s = plan.samples
    norm = lambda a: float(np.max(np.linalg.norm(a, axis=1)))  # noqa: E731
    return PlanSummary(
        motion=plan.motion,
        fp_mode=plan.fp_mode,
        friction_model=plan.params.friction_model,
        rd_max=norm(s.rd),
        rdd_max=norm(s.rdd),
        omega_max=norm(s.omega),
        omegad_max=norm(s.omegad),
        t_e=plan.t_e,
        fp_0=float(s.f_p[0]),
        fp_max=float(np.max(s.f_p)),
        fp_med=float(np.mean(s.f_p)),
        t_lb=plan.solver.t_lb,
    )


# Widths of the text columns; a longer name is cut with "…" so one space always separates columns.
LABEL_WIDTHS = (12, 10, 15)  # motion, f_p mode, friction model


def cell(text: str, width: int) -> str:
    """``text`` left-aligned in ``width`` characters, cut to width − 1 with a trailing "…" if longer."""
    if len(text) > width - 1:
        text = text[: width - 2] + "…"
    return f"{text:<{width}}"


def labels(motion: str, fp_mode: str, friction_model: str) -> str:
    """The three text columns of a table row (motion, f_p mode, friction model)."""
    return "".join(cell(t, w) for t, w in zip((motion, fp_mode, friction_model), LABEL_WIDTHS, strict=True))


TABLE_HEADER = labels("motion", "f_p", "friction") + (
    f"{'|rd|max':>8}{'|rdd|max':>9}{'|w|max':>8}{'|wd|max':>8}"
    f"{'t_e':>7}{'f_p(0)':>8}{'f_p,max':>8}{'f_p,med':>8}{'t_lb':>7}{'t_e/t_lb':>9}"
)


def table_row(p: PlanSummary) -> str:
    """One fixed-width line under TABLE_HEADER."""
    lb = f"{p.t_lb:7.2f}{p.t_ratio:9.3f}" if p.t_lb else f"{'-':>7}{'-':>9}"
    return (
        f"{labels(p.motion, p.fp_mode, p.friction_model)}{p.rd_max:8.2f}{p.rdd_max:9.2f}{p.omega_max:8.2f}"
        f"{p.omegad_max:8.2f}{p.t_e:7.2f}{p.fp_0:8.1f}{p.fp_max:8.1f}{p.fp_med:8.1f}{lb}"
    )
