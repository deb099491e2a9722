"""Palm poses, twists and accelerations implied by the object motion (the ξ_j of eq 30b-c).

A palm stuck to the box moves rigidly with it: its contact centre E_j sits at
r + R·r_BEj (eq 16) with orientation R·R_bEj, so v_E = ṙ + ω × p and
a_E = r̈ + ω̇ × p + ω × (ω × p) with p = R·r_BEj.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dual_grasp.model.grasp import cross
from dual_grasp.model.path import ObjectMotion
from dual_grasp.model.scene import Scene


@dataclasses.dataclass(frozen=True, eq=False)
class PalmMotion:
    """Desired palm trajectory of one robot, in F_0 (eq 30's ξ_j and §4's z_d, ξ_d, ξ̇_d).

    Attributes
    ----------
    T : (n, 4, 4) palm pose (origin E_j, z = that palm's pushing direction).
    twist : (n, 6) [v_E; ω], m/s and rad/s.
    twist_dot : (n, 6) [a_E; ω̇], time derivative of ``twist``.
    """

    T: np.ndarray
    twist: np.ndarray
    twist_dot: np.ndarray


def palm_motion(scene: Scene, side: str, motion: ObjectMotion) -> PalmMotion:
    """Palm pose, twist and its derivative for ``side`` riding rigidly on the object (eqs 16, 30b-c).

    Parameters
    ----------
    side : "left" | "right".

    Returns
    -------
    PalmMotion with n samples.
    """
    p = motion.R @ scene.r_BE(side)                      # (n, 3) B → E_j in F_0
    T = np.zeros((motion.n, 4, 4))
    T[:, :3, :3] = motion.R @ scene.R_bE(side)
    T[:, :3, 3] = motion.r + p
    T[:, 3, 3] = 1.0
    w = motion.omega
    v = motion.rd + cross(w, p)
    a = motion.rdd + cross(motion.omegad, p) + cross(w, cross(w, p))
    return PalmMotion(T=T, twist=np.concatenate([v, w], axis=1), twist_dot=np.concatenate([a, motion.omegad], axis=1))
