"""Plots of a recorded run against its plan, in the style of the paper's Figs 12 and 14-19."""

from __future__ import annotations

import os
from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.analysis.run import RunData, measured_forces  # noqa: E402
from dual_grasp.model.plan import SIDES  # noqa: E402


def _finish(fig: plt.Figure, ax: plt.Axes, file: FsPath) -> None:
    ax.set_xlabel("t (s) from execution start")
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def _shade(ax: plt.Axes, t_e: float) -> None:
    ax.axvspan(0.0, t_e, color="0.92", zorder=0)
    ax.grid(alpha=0.3)


def plot_palm_forces(data: RunData, file: FsPath) -> bool:
    """Per palm |f̂_N| and |f̂_T|/μ measured against the plan's |f_N| and |f_T|/μ (Figs 14-15)."""
    plan, mu = data.plan, data.plan.params.mu
    s = plan.samples
    meas = {side: measured_forces(data, side) for side in SIDES}
    if not any(meas.values()):
        return False
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, side in zip(axes, SIDES, strict=True):
        f = getattr(s, f"f_{side}")
        _shade(ax, plan.t_e)
        ax.plot(s.t, np.abs(f[:, 2]), "k--", lw=1, label="plan $|f_N|$")
        ax.plot(s.t, np.hypot(f[:, 0], f[:, 1]) / mu, ":", color="tab:purple", lw=1.2, label="plan $|f_T|/\\mu$")
        if (m := meas[side]) is not None:
            t, fm, _ = m
            ax.plot(t, np.abs(fm[:, 2]), color="tab:blue", lw=1, label="$|\\hat f_N|$")
            ax.plot(t, np.hypot(fm[:, 0], fm[:, 1]) / mu, color="tab:purple", lw=1, label="$|\\hat f_T|/\\mu$")
        ax.set_ylabel(f"{side} palm (N)")
        ax.legend(fontsize=8, ncol=4, loc="lower center")
    fig.suptitle(f"{plan.motion}: friction-cone assessment ({plan.fp_mode} $f_p$, μ = {mu:.3f})")
    _finish(fig, axes[-1], file)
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
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharex=True)
    for k, (ax, lab) in enumerate(zip(axes, ("$f_{l,T_x}+f_{r,T_x}$", "$f_{l,T_y}+f_{r,T_y}$", "$f_{l,N}+f_{r,N}$"),
                                      strict=True)):
        _shade(ax, plan.t_e)
        ax.plot(t, fl[:, k] + fr[:, k], color="tab:red", lw=1, label="measured")
        ax.plot(s.t, model[:, k], "k--", lw=1, label="model (eq 2a)")
        ax.set_title(lab, fontsize=10)
        ax.set_xlabel("t (s)")
    axes[0].set_ylabel("N, in $F_l$")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{plan.motion}: net force on the object ({plan.fp_mode} $f_p$)")
    _finish(fig, axes[-1], file)
    return True


def plot_joint_ratios(data: RunData, file: FsPath) -> bool:
    """Measured joint-velocity ratios q̇/q̇_max (solid) against the plan's (dashed) (Fig 12)."""
    if not data.joints:
        return False
    plan = data.plan
    s, qmax = plan.samples, plan.params.qd_max
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for ax, side in zip(axes, SIDES, strict=True):
        _shade(ax, plan.t_e)
        planned = getattr(s, f"qd_{side}")
        for j in range(6):
            (line,) = ax.plot(s.t, planned[:, j] / qmax[j], "--", lw=0.8)
            if side in data.joints:
                t, _, qd = data.joints[side]
                ax.plot(t, qd[:, j] / qmax[j], color=line.get_color(), lw=1, label=f"joint {j + 1}")
        ax.axhline(1, color="k", lw=0.8)
        ax.axhline(-1, color="k", lw=0.8)
        ax.set_ylabel(f"{side}: $\\dot q/\\dot q_{{max}}$")
        ax.legend(fontsize=8, ncol=6)
    fig.suptitle(f"{plan.motion}: joint-velocity ratios, measured (solid) vs plan (dashed)")
    _finish(fig, axes[-1], file)
    return True


def plot_run(data: RunData, outdir: str | os.PathLike[str]) -> list[FsPath]:
    """Write palm_forces.png, net_force.png and joint_ratios.png (those with data); returns the files."""
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, fn in (("palm_forces", plot_palm_forces), ("net_force", plot_net_force),
                     ("joint_ratios", plot_joint_ratios)):
        f = out / f"{name}.png"
        if fn(data, f):
            files.append(f)
    return files
