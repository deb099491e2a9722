"""The boxes of a scene's uncertainty set: the boxes a robust plan must hold (the ``uncertainty:`` section).

The set is a box in (m_b, e_x, e_y, μ) times a relative squeeze-tracking error ε: every box of one
SKU has a mass in [m_lo, m_hi] (its inertia Θ_B scales with the mass, Θ_B·m/m_b), a centre of mass
anywhere in the offset ranges and a palm-box friction coefficient in [μ_lo, μ_hi]; the controllers
apply f_p·(1 + δ) for the planned f_p, |δ| ≤ ε. Each member is judged with the scene's own safety
factor: μ* = safety_factor·μ (docs/planner.md, "Robust plans").

The palms follow the plan made for the nominal scene, so a member box whose COM sits elsewhere is
held at the same contact points: its COM moves along r(s) + R(s)·d with d = R_bl·[e_x0 − e_x,
e_y0 − e_y, 0] in F_b (:func:`com_shift`, :func:`held_motion`). A simulator that places a member box
must put its COM there too. The set and its members as data are
:mod:`dual_grasp.model.uncertainty_set` (re-exported here).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dual_grasp.model.grasp import cross
from dual_grasp.model.path import ObjectMotion
from dual_grasp.model.scene import Scene
from dual_grasp.model.uncertainty_set import RANGES, Member, UncertaintySet

__all__ = ["RANGES", "Member", "UncertaintySet", "com_shift", "held_motion", "member_scene"]


def member_scene(scene: Scene, member: Member) -> Scene:
    """The scene of one member box: its mass (inertia scaled with it), COM offsets and μ; no uncertainty.

    The squeeze error is not a scene property; it acts on f_p where the member is checked.
    """
    return scene.with_overrides(mass=member.mass, inertia=scene.inertia * (member.mass / scene.mass),
                                e_x=member.e_x, e_y=member.e_y, mu=member.mu, uncertainty=None)  # fmt: skip


def com_shift(nominal: Scene, member: Scene) -> np.ndarray:
    """d = r_BE(nominal) − r_BE(member) in F_b, (3,) m: where a member's COM sits relative to the nominal one.

    Both palms hold the box at the contact points the nominal plan put them, so the member's COM is
    at r + R·d (the same d for both palms, eq 16).
    """
    return nominal.r_BE("left") - member.r_BE("left")


def held_motion(nominal: Scene, member: Scene, motion: ObjectMotion) -> ObjectMotion:
    """The motion of a member box's COM when the palms follow the nominal motion (eqs 17-21).

    The orientation, ω and ω̇ are the box's and unchanged; the COM moves by R·d, so
    r̈ gains ω̇ × Rd + ω × (ω × Rd) (and ṙ gains ω × Rd).
    """
    d = com_shift(nominal, member)
    if not np.any(d):
        return motion
    rd_ = motion.R @ d  # (n, 3)
    w, wd = motion.omega, motion.omegad
    return dataclasses.replace(motion, r=motion.r + rd_, rd=motion.rd + cross(w, rd_),
                               rdd=motion.rdd + cross(wd, rd_) + cross(w, cross(w, rd_)))  # fmt: skip
