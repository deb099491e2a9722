"""Plots of a recorded run against its plan, in the style of the paper's Figs 12 and 14-19.

Every figure draws the plan as a wide pale band and the measurement as a thin solid line on top, so
the two stay apart where they overlap; legends sit outside the axes, below them. File names carry
motion, f_p mode and friction model, so runs of two plans in one directory do not overwrite each other.
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from dual_grasp.analysis.run import RunData, measured_forces  # noqa: E402
from dual_grasp.model.plan import SIDES, Plan  # noqa: E402

PLAN_STYLE = {"lw": 4.0, "alpha": 0.35, "solid_capstyle": "butt"}  # the plan: a wide pale band
MEAS_STYLE = {"lw": 1.0}  # the measurement: a thin line drawn over it


def _figure(rows: int, cols: int, size: tuple[float, float]) -> tuple[plt.Figure, np.ndarray]:
    fig, axes = plt.subplots(rows, cols, figsize=size, sharex=True, layout="constrained", squeeze=False)
    return fig, axes.ravel()


def _shade(ax: plt.Axes, t_e: float) -> None:
    ax.axvspan(0.0, t_e, color="0.93", zorder=0)
    ax.grid(alpha=0.3)


def _legend(fig: plt.Figure, handles: list, ncol: int) -> None:
    """One legend for the figure, below the axes (never over a curve)."""
    fig.legend(handles=handles, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)


def _save(fig: plt.Figure, file: FsPath) -> None:
    fig.savefig(file, dpi=110)
    plt.close(fig)


def _style_keys() -> list[Line2D]:
    return [Line2D([], [], color="0.3", **PLAN_STYLE, label="plan (wide, pale)"),
            Line2D([], [], color="0.1", **MEAS_STYLE, label="measured (thin)")]


def plot_palm_forces(data: RunData, file: FsPath) -> bool:
    """Per palm |f̂_N| and |f̂_T|/μ measured against the plan's |f_N| and |f_T|/μ (Figs 14-15)."""
    plan, mu = data.plan, data.plan.params.mu
    s = plan.samples
    meas = {side: measured_forces(data, side) for side in SIDES}
    if not any(meas.values()):
        return False
    fig, axes = _figure(2, 1, (9, 6))
    for ax, side in zip(axes, SIDES, strict=True):
        f = getattr(s, f"f_{side}")
        _shade(ax, plan.t_e)
        ax.plot(s.t, np.abs(f[:, 2]), color="tab:blue", **PLAN_STYLE)
        ax.plot(s.t, np.hypot(f[:, 0], f[:, 1]) / mu, color="tab:purple", **PLAN_STYLE)
        if (m := meas[side]) is not None:
            t, fm, _ = m
            ax.plot(t, np.abs(fm[:, 2]), color="tab:blue", **MEAS_STYLE)
            ax.plot(t, np.hypot(fm[:, 0], fm[:, 1]) / mu, color="tab:purple", **MEAS_STYLE)
        ax.set_ylabel(f"{side} palm (N)")
    axes[-1].set_xlabel("t (s) from execution start (shaded: the motion)")
    _legend(fig, [Line2D([], [], color="tab:blue", label="$|f_N|$"),
                  Line2D([], [], color="tab:purple", label="$|f_T|/\\mu$ (above $|f_N|$: outside the cone)"),
                  *_style_keys()], 4)
    fig.suptitle(f"{plan.motion}: friction-cone assessment ({plan.fp_mode} $f_p$, {plan.params.friction_model} "
                 f"plan, true μ = {mu:.3f})")
    _save(fig, file)
    return True


def plot_net_force(data: RunData, file: FsPath) -> bool:
    """Σ of the measured palm forces in F_l against the model's net force (eq 2a; Figs 16-19)."""
    ml, mr = measured_forces(data, "left"), measured_forces(data, "right")
    if ml is None or mr is None:
        return False
    plan = data.plan
    s = plan.samples
    t, fl, _ = ml
    fr = np.stack([np.interp(t, mr[0], mr[1][:, k]) for k in range(3)], axis=1)
    model = s.f_left + s.f_right
    fig, axes = _figure(1, 3, (12, 4))
    for k, (ax, lab) in enumerate(zip(axes, ("$f_{l,T_x}+f_{r,T_x}$", "$f_{l,T_y}+f_{r,T_y}$", "$f_{l,N}+f_{r,N}$"),
                                      strict=True)):
        _shade(ax, plan.t_e)
        ax.plot(s.t, model[:, k], color="k", **PLAN_STYLE)
        ax.plot(t, fl[:, k] + fr[:, k], color="tab:red", **MEAS_STYLE)
        ax.set_title(lab, fontsize=10)
        ax.set_xlabel("t (s)")
    axes[0].set_ylabel("N, in $F_l$")
    _legend(fig, [Line2D([], [], color="k", **PLAN_STYLE, label="model (eq 2a), plan"),
                  Line2D([], [], color="tab:red", **MEAS_STYLE, label="measured")], 2)
    fig.suptitle(f"{plan.motion}: net force on the object ({plan.fp_mode} $f_p$, {plan.params.friction_model} plan)")
    _save(fig, file)
    return True


def plot_joint_ratios(data: RunData, file: FsPath) -> bool:
    """Measured joint-velocity ratios q̇/q̇_max (thin) against the plan's (wide, pale) (Fig 12)."""
    if not data.joints:
        return False
    plan = data.plan
    s, qmax = plan.samples, plan.params.qd_max
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = _figure(2, 1, (9, 6))
    for ax, side in zip(axes, SIDES, strict=True):
        _shade(ax, plan.t_e)
        planned = getattr(s, f"qd_{side}")
        for j in range(6):
            ax.plot(s.t, planned[:, j] / qmax[j], color=colors[j], **PLAN_STYLE)
            if side in data.joints:
                t, _, qd = data.joints[side]
                ax.plot(t, qd[:, j] / qmax[j], color=colors[j], **MEAS_STYLE)
        for lim in (1, -1):
            ax.axhline(lim, color="k", lw=0.8, ls=":")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(f"{side}: $\\dot q/\\dot q_{{max}}$")
    axes[-1].set_xlabel("t (s) from execution start (shaded: the motion)")
    _legend(fig, [*(Line2D([], [], color=colors[j], label=f"joint {j + 1}") for j in range(6)), *_style_keys(),
                  Line2D([], [], color="k", lw=0.8, ls=":", label="±1: planner limit $\\dot q_{max}$")], 5)
    fig.suptitle(f"{plan.motion}: joint-velocity ratios ({plan.fp_mode} $f_p$, {plan.params.friction_model} plan)")
    _save(fig, file)
    return True


def plot_name(plan: Plan, name: str) -> str:
    """``<motion>_<fp_mode>_<friction_model>_<name>.png``: the file of plot ``name`` of ``plan``."""
    return f"{plan.motion}_{plan.fp_mode}_{plan.params.friction_model}_{name}.png"


def plot_run(data: RunData, outdir: str | os.PathLike[str]) -> list[FsPath]:
    """Write the palm_forces, net_force and joint_ratios plots (those with data, :func:`plot_name`); returns them."""
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, fn in (("palm_forces", plot_palm_forces), ("net_force", plot_net_force),
                     ("joint_ratios", plot_joint_ratios)):
        f = out / plot_name(data.plan, name)
        if fn(data, f):
            files.append(f)
    return files
