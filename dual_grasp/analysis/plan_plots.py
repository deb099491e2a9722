"""Plots of a plan in the style of the paper's Figs 8-12."""

from __future__ import annotations

import os
from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.model.friction import cone_ratio, friction_model, sliding_weights, torsional_mu  # noqa: E402
from dual_grasp.model.plan import SIDES, Plan  # noqa: E402


def _legend_below(fig: plt.Figure, ax: plt.Axes, ncol: int) -> None:
    """The figure's one legend (the labels of ``ax``) below the axes, where it covers no curve."""
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)


def plot_velocities(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Object velocity twist against time (Figs 8-9): ṙ components and ω components."""
    s = plan.samples
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True, layout="constrained")
    for i, c in enumerate("xyz"):
        axes[0].plot(s.t, s.rd[:, i], label=f"$\\dot r_{c}$, $\\omega_{c}$")
        axes[1].plot(s.t, s.omega[:, i])
    axes[0].plot(s.t, np.linalg.norm(s.rd, axis=1), "k--", lw=1, label="$|\\dot r|$, $|\\omega|$")
    axes[1].plot(s.t, np.linalg.norm(s.omega, axis=1), "k--", lw=1)
    axes[0].set_ylabel("$\\dot r$ (m/s)")
    axes[1].set_ylabel("$\\omega$ (rad/s)")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    _legend_below(fig, axes[0], 4)
    fig.suptitle(f"{plan.motion}: object velocity ({plan.fp_mode} $f_p$, {plan.params.friction_model} model)")
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_friction(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Per palm |f_N|, f_T/μ*, |t_N|/μ_t*, the limit-surface norm and f_p against time (Figs 10-11).

    The limit-surface curve is √((f_T/μ*)² + (t_N/μ_t*)²), μ_t* = (2/3)μ*R (eq 15): the coupled
    condition of the ellipsoidal limit surface holds where it stays under |f_N|. Plans of the
    ``paper`` model bound f_T/μ* and |t_N|/μ_t* apart (eqs 12c, 15), not this norm; it is drawn
    for them too, dotted, as what the flat palm needs but the plan does not check.
    """
    s, p = plan.samples, plan.params
    mu_t = torsional_mu(p.mu_star, p.contact_radius)
    coupled_w = friction_model("limit_surface").cone_weights(p.mu_star, mu_t)
    constrained = p.friction_model == "limit_surface"
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True, layout="constrained")
    for ax, side in zip(axes, SIDES, strict=True):
        f = getattr(s, f"f_{side}")
        t_n = getattr(s, f"t_{side}_N")
        x = np.column_stack([f[:, :2], t_n])
        ax.plot(s.t, np.abs(f[:, 2]), color="tab:blue", lw=1.6, label="$|f_N|$")
        ax.plot(s.t, cone_ratio(x, 1.0, sliding_weights(p.mu_star)), color="tab:purple", label="$f_T/\\mu^*$")
        ax.plot(s.t, np.abs(t_n) / mu_t, color="tab:green", label="$|t_N|/\\mu_t^*$")
        ax.plot(s.t, cone_ratio(x, 1.0, coupled_w), color="tab:red", ls="-." if constrained else ":", lw=1.4,
                label="$\\sqrt{(f_T/\\mu^*)^2 + (t_N/\\mu_t^*)^2}$ (limit surface"
                + ("" if constrained else ", not checked by this plan") + ")")
        ax.plot(s.t, s.f_p, "k--", lw=1, label="$f_p$")
        ax.set_ylabel(f"{side} palm (N)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    _legend_below(fig, axes[0], 3)
    rule = ("limit surface: the grasp holds while the red curve stays under $|f_N|$, "
            "i.e. $\\sqrt{(f_T/\\mu^*)^2 + (t_N/\\mu_t^*)^2}\\,/\\,f_N \\leq 1$" if constrained else
            "paper model: $f_T/\\mu^*$ and $|t_N|/\\mu_t^*$ each under $|f_N|$; the dotted coupled norm "
            "of the flat palm is not bounded")
    fig.suptitle(f"{plan.motion}: friction conditions ({plan.fp_mode} $f_p$, {p.friction_model} model, "
                 f"$\\mu^*$ = {p.mu_star:.3f}, $\\mu_t^* = \\frac{{2}}{{3}}\\mu^* R$)\n{rule}", fontsize=10)
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_joint_speeds(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Joint-velocity ratios q̇/q̇_max of both robots (Fig 12)."""
    s, p = plan.samples, plan.params
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True, layout="constrained")
    for ax, side in zip(axes, SIDES, strict=True):
        qd = getattr(s, f"qd_{side}")
        for j in range(6):
            ax.plot(s.t, qd[:, j] / p.qd_max[j], label=f"joint {j + 1}")
        ax.axhline(1, color="k", lw=0.8, ls=":", label="±1: planner limit $\\dot q_{max}$ (eq 29e)")
        ax.axhline(-1, color="k", lw=0.8, ls=":")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(f"{side}: $\\dot q/\\dot q_{{max}}$")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    _legend_below(fig, axes[0], 7)
    fig.suptitle(f"{plan.motion}: joint-velocity ratios ({plan.fp_mode} $f_p$, {p.friction_model} model)")
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_plan(plan: Plan, outdir: str | os.PathLike[str]) -> list[FsPath]:
    """Write the velocity, friction and joint_speeds plots into ``outdir``; returns the files.

    Names are ``<motion>_<fp_mode>_<friction_model>_<plot>.png``, so plans differing in any of the
    three do not overwrite each other.
    """
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, fn in (("velocity", plot_velocities), ("friction", plot_friction), ("joint_speeds", plot_joint_speeds)):
        f = out / f"{plan.motion}_{plan.fp_mode}_{plan.params.friction_model}_{name}.png"
        fn(plan, f)
        files.append(f)
    return files
