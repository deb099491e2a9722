"""report.md and plots of a Monte Carlo campaign (``dual-grasp campaign``), one or two plans on the same samples.

The report gives each plan's slip rate with its exact (Clopper-Pearson) confidence interval, the worst samples,
the failed ones, and a plot of true slip against each varied parameter with every plan on the same axes. A
sample slipped when its true contact-against-box slip exceeds the verdict's :data:`TRUE_SLIP_MM` or
:data:`TRUE_SLIP_DEG` on either palm. Rows are plain dicts (one per sample, the columns of
``dual_grasp.app.campaign``); a row whose ``error`` is not empty did not run and counts apart.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, NullFormatter  # noqa: E402
from scipy.stats import beta  # noqa: E402

from dual_grasp.analysis.verdict import TRUE_SLIP_DEG, TRUE_SLIP_MM  # noqa: E402

CONFIDENCE = 0.95  # level of the slip rate's interval
WORST = 5  # samples listed per plan in the worst-case table
_FLOOR = 0.01  # mm and deg; a slip below it is drawn at it (log axis)

Row = Mapping[str, Any]


def slipped(slip_mm: float, slip_deg: float) -> bool:
    """True when a true slip of ``slip_mm`` (mm) or ``slip_deg`` (deg) is above the verdict's threshold."""
    return slip_mm > TRUE_SLIP_MM or slip_deg > TRUE_SLIP_DEG


def severity(row: Row) -> float:
    """How far a sample's slip is from the threshold: max(slip_mm / 2 mm, slip_deg / 1°); above 1 it slipped."""
    return max(row["slip_mm"] / TRUE_SLIP_MM, row["slip_deg"] / TRUE_SLIP_DEG)


def clopper_pearson(k: int, n: int, level: float = CONFIDENCE) -> tuple[float, float]:
    """The exact two-sided ``level`` interval of a binomial proportion from ``k`` events in ``n`` trials.

    Clopper and Pearson (1934): the bounds are Beta quantiles, lower B(α/2; k, n-k+1) (0 when k = 0), upper
    B(1-α/2; k+1, n-k) (1 when k = n), α = 1 - level. With k = 0 the upper bound is 1 - (α/2)^(1/n), so
    0 slips in 200 samples bound the rate below 1.8 % at 95 %.
    """
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n > 0, got k = {k}, n = {n}")
    a = 0.5 * (1.0 - level)
    low = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    high = 1.0 if k == n else float(beta.ppf(1.0 - a, k + 1, n - k))
    return low, high


@dataclass(frozen=True)
class SlipRate:
    """One plan's outcome over a campaign.

    Attributes
    ----------
    label : the plan's role in the campaign ("plan" or "compare").
    file : its plan.json.
    samples : rows of this plan.
    ran : rows that ran (no error); the rate is over these.
    slipped, aborted, failed : rows that slipped, in which a controller aborted, that raised an error.
    low, high : the rate's Clopper-Pearson interval at :data:`CONFIDENCE` (NaN when nothing ran).
    """

    label: str
    file: str
    samples: int
    ran: int
    slipped: int
    aborted: int
    failed: int
    low: float
    high: float

    @property
    def rate(self) -> float:
        """Slipped / ran (NaN when nothing ran)."""
        return self.slipped / self.ran if self.ran else math.nan

    def text(self) -> str:
        """One line: counts, rate and its interval."""
        if not self.ran:
            return f"{self.label} ({self.file}): none of {self.samples} samples ran ({self.failed} failed)"
        return (f"{self.label} ({self.file}): {self.slipped} of {self.ran} slipped ({100 * self.rate:.1f} %, "
                f"{100 * CONFIDENCE:.0f} % interval {100 * self.low:.1f}-{100 * self.high:.1f} %), "
                f"{self.aborted} aborted, {self.failed} failed")


def slip_rates(rows: Sequence[Row], plans: Mapping[str, str]) -> list[SlipRate]:
    """The :class:`SlipRate` of each plan (label -> plan file), in the order of ``plans``."""
    out = []
    for label, file in plans.items():
        mine = [r for r in rows if r["plan"] == label]
        ran = [r for r in mine if not r["error"]]
        k = sum(bool(r["slipped"]) for r in ran)
        low, high = clopper_pearson(k, len(ran)) if ran else (math.nan, math.nan)
        out.append(SlipRate(label, file, len(mine), len(ran), k, sum(bool(r["aborted"]) for r in ran),
                            len(mine) - len(ran), low, high))
    return out


@dataclass(frozen=True)
class VariedParam:
    """A parameter the campaign drew: its row column, how it was drawn (text), its unit and whether to plot slip
    against it (not against a fixed value, nor a seed drawn per sample only to make the samples differ)."""

    key: str
    drawn: str
    unit: str
    plot: bool = True


@dataclass(frozen=True)
class CampaignInfo:
    """What the report says about the campaign besides its rows.

    Attributes
    ----------
    plans : label -> plan file, in report order (the campaign's plan first).
    made_for : label -> what the plan was made for (motion, f_p mode, one box or the set it holds).
    scene : the scene the controllers used.
    seed, samples, hold : campaign seed, samples per plan, s of hold after s = 1.
    varied : the drawn parameters, in ``--vary`` order.
    """

    plans: Mapping[str, str]
    made_for: Mapping[str, str]
    scene: str
    seed: int
    samples: int
    hold: float
    varied: Sequence[VariedParam]


def _label(rate: SlipRate) -> str:
    return f"{rate.label}: {FsPath(rate.file).name}, {rate.slipped}/{rate.ran} slipped"


def plot_slip_against(rows: Sequence[Row], param: VariedParam, rates: Sequence[SlipRate],
                      file: str | os.PathLike[str]) -> None:
    """True slip (mm above, degrees below, log axes) of every sample that ran against ``param``, one colour and
    marker per plan (a cross over a dot where both plans' samples coincide), with the slip thresholds dashed."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
    for rate, color, marker in zip(rates, ("tab:blue", "tab:red"), ("o", "x"), strict=False):
        ran = [r for r in rows if r["plan"] == rate.label and not r["error"]]
        x = [r[param.key] for r in ran]
        for ax, col in zip(axes, ("slip_mm", "slip_deg"), strict=True):
            ax.scatter(x, [max(r[col], _FLOOR) for r in ran], s=18, color=color, marker=marker, alpha=0.7,
                       label=_label(rate) if col == "slip_mm" else None)
    for ax, limit, unit, col in zip(axes, (TRUE_SLIP_MM, TRUE_SLIP_DEG), ("mm", "°"), ("slip_mm", "slip_deg"),
                                    strict=True):
        ax.axhline(limit, color="0.2", ls="--", lw=1, label=f"slip threshold {limit:g} {unit}")
        ax.set_yscale("log")
        top = max((r[col] for r in rows if not r["error"]), default=limit)
        ax.set_ylim(_FLOOR, max(10.0 * limit, 2.0 * top))
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_ylabel(f"true slip ({unit})")
        ax.grid(alpha=0.3, which="both")
    unit = f" ({param.unit})" if param.unit else ""
    axes[1].set_xlabel(f"{param.key}{unit}: {param.drawn}")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle(f"true slip (contact against box, worst palm) against {param.key}")
    fig.savefig(file, dpi=110)
    plt.close(fig)


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _worst_table(rows: Sequence[Row], label: str, varied: Sequence[VariedParam]) -> list[str]:
    ran = sorted((r for r in rows if r["plan"] == label and not r["error"]), key=severity, reverse=True)[:WORST]
    keys = [p.key for p in varied]
    head = ["sample", "slip mm", "slip °", "max coupled ratio", "ε_med L / R %", "ε_max L / R %", "controllers", *keys]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in ran:
        controllers = (f"aborted, {r['abort_reason']}" if r["aborted"] else f"stopped, {r['stop_reason']}"
                       if r["stop_reason"] else "ran to the end")
        cells = [str(r["sample"]), f"{r['slip_mm']:.2f}", f"{r['slip_deg']:.2f}", f"{r['max_coupled_ratio']:.3f}",
                 f"{r['eps_med_left']:+.1f} / {r['eps_med_right']:+.1f}",
                 f"{r['eps_max_left']:+.1f} / {r['eps_max_right']:+.1f}", controllers.replace("|", "/"),
                 *(_fmt(r[k]) for k in keys)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def render_campaign_report(rows: Sequence[Row], info: CampaignInfo, plots: Sequence[FsPath]) -> str:
    """report.md's text: the campaign, the slip rate of each plan, the worst and failed samples, the plots."""
    rates = slip_rates(rows, info.plans)
    files = " vs ".join(FsPath(f).name for f in info.plans.values())
    lines = [f"# Campaign: {files}", "",
             f"{info.samples} samples per plan, seed {info.seed}, hold {info.hold:g} s after s = 1; each sample is "
             "one run of the closed loop without ROS (`dual-grasp campaign`), the controllers on the plan's scene "
             f"({info.scene}), the simulated box and the fake hardware as drawn below. A sample **slipped** when "
             f"its true slip (contact against box, either palm) exceeds {TRUE_SLIP_MM:g} mm or {TRUE_SLIP_DEG:g}°.",
             ""]
    lines += [f"- {label} ({FsPath(f).name}): {info.made_for[label]}" for label, f in info.plans.items()]
    lines += ["", "| parameter | drawn |", "|---|---|"]
    lines += [f"| {p.key} | {p.drawn} |" for p in info.varied]
    lines += ["", "## Slip rate", "",
              f"| plan | file | samples | ran | slipped | rate | {100 * CONFIDENCE:.0f} % interval (Clopper-Pearson) "
              "| aborted | failed |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rates:
        rate = "-" if not r.ran else f"{100 * r.rate:.1f} %"
        interval = "-" if not r.ran else f"{100 * r.low:.1f} % – {100 * r.high:.1f} %"
        lines.append(f"| {r.label} | {r.file} | {r.samples} | {r.ran} | {r.slipped} | {rate} | {interval} "
                     f"| {r.aborted} | {r.failed} |")
    if any(r.ran and not r.slipped for r in rates):
        lines += ["", f"With no slip in n samples the {100 * CONFIDENCE:.0f} % upper bound is "
                      f"1 - ({(1 - CONFIDENCE) / 2:g})^(1/n): what a campaign of this size can show at best."]
    for r in rates:
        lines += ["", f"## Worst samples: {r.label} ({FsPath(r.file).name})", "",
                  f"By slip against the threshold, at most {WORST}; ε (eqs 36-38) from the true contact force.", ""]
        lines += _worst_table(rows, r.label, info.varied)
    failed = [r for r in rows if r["error"]]
    if failed:
        lines += ["", "## Failed samples", "", "| plan | sample | error |", "|---|---|---|"]
        lines += [f"| {r['plan']} | {r['sample']} | {str(r['error']).replace('|', '/')} |" for r in failed]
    if plots:
        lines += ["", "## Slip against the varied parameters", ""]
        lines += [f"![{p.stem}]({p.name})" for p in plots]
    return "\n".join(lines) + "\n"


def write_campaign_report(rows: Sequence[Row], info: CampaignInfo,
                          outdir: str | os.PathLike[str]) -> tuple[FsPath, list[FsPath]]:
    """Write report.md and ``slip_vs_<key>.png`` per varied parameter into ``outdir``.

    Returns
    -------
    (report.md, the plot files).
    """
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rates = slip_rates(rows, info.plans)
    plots = []
    if any(r.ran for r in rates):
        for p in info.varied:
            if p.plot:
                f = out / f"slip_vs_{p.key}.png"
                plot_slip_against(rows, p, rates, f)
                plots.append(f)
    report = out / "report.md"
    report.write_text(render_campaign_report(rows, info, plots), encoding="utf-8")
    return report, plots

