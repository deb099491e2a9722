"""Plots of a plan in the style of the paper's Figs 8-12."""

from __future__ import annotations

import os
from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dual_grasp.model.plan import Plan  # noqa: E402

SIDES = ("left", "right")


def plot_velocities(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Object velocity twist against time (Figs 8-9): ṙ components and ω components."""
    s = plan.samples
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharex=True)
    for i, c in enumerate("xyz"):
        axes[0].plot(s.t, s.rd[:, i], label=f"$\\dot r_{c}$")
        axes[1].plot(s.t, s.omega[:, i], label=f"$\\omega_{c}$")
    axes[0].plot(s.t, np.linalg.norm(s.rd, axis=1), "k--", lw=1, label="$|\\dot r|$")
    axes[1].plot(s.t, np.linalg.norm(s.omega, axis=1), "k--", lw=1, label="$|\\omega|$")
    axes[0].set_ylabel("m/s")
    axes[1].set_ylabel("rad/s")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=4)
    fig.suptitle(f"{plan.motion}: object velocity ({plan.fp_mode} $f_p$)")
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_friction(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Per palm |f_N|, f_T/μ*, |t_N|/(2/3 μ* R) and f_p against time (Figs 10-11)."""
    s, p = plan.samples, plan.params
    mu_t = 2.0 / 3.0 * p.mu_star * p.contact_radius
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, side in zip(axes, SIDES, strict=True):
        f = getattr(s, f"f_{side}")
        t_n = getattr(s, f"t_{side}_N")
        ax.plot(s.t, np.abs(f[:, 2]), color="tab:blue", label="$|f_N|$")
        ax.plot(s.t, np.hypot(f[:, 0], f[:, 1]) / p.mu_star, color="tab:purple", label="$f_T/\\mu^*$")
        ax.plot(s.t, np.abs(t_n) / mu_t, color="tab:green", label="$|t_N|/(\\frac{2}{3}\\mu^* R)$")
        if p.friction_model == "limit_surface":  # the coupled norm is what must stay below |f_N|
            coupled = np.hypot(np.hypot(f[:, 0], f[:, 1]) / p.mu_star, t_n / mu_t)
            ax.plot(s.t, coupled, color="tab:red", ls="-.", label="limit surface")
        ax.plot(s.t, s.f_p, "k--", label="$f_p$")
        ax.set_ylabel(f"{side} palm (N)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=5, loc="lower center")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{plan.motion}: friction conditions ({plan.fp_mode} $f_p$, {p.friction_model} model)")
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_joint_speeds(plan: Plan, file: str | os.PathLike[str]) -> None:
    """Joint-velocity ratios q̇/q̇_max of both robots (Fig 12)."""
    s, p = plan.samples, plan.params
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for ax, side in zip(axes, SIDES, strict=True):
        qd = getattr(s, f"qd_{side}")
        for j in range(6):
            ax.plot(s.t, qd[:, j] / p.qd_max[j], label=f"joint {j + 1}")
        ax.axhline(1, color="k", lw=0.8)
        ax.axhline(-1, color="k", lw=0.8)
        ax.set_ylabel(f"{side}: $\\dot q/\\dot q_{{max}}$")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=6)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{plan.motion}: joint-velocity ratios ({plan.fp_mode} $f_p$)")
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def plot_plan(plan: Plan, outdir: str | os.PathLike[str]) -> list[FsPath]:
    """Write velocity.png, friction.png and joint_speeds.png into ``outdir``; returns the files."""
    out = FsPath(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, fn in (("velocity", plot_velocities), ("friction", plot_friction), ("joint_speeds", plot_joint_speeds)):
        f = out / f"{plan.motion}_{plan.fp_mode}_{name}.png"
        fn(plan, f)
        files.append(f)
    return files
