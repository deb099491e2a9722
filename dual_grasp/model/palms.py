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

TOOL_MASS = 0.3
"""kg, the shipped palm disc and pad below each F/T sensor (the simulator's ``palm_mass`` + ``pad_mass``)."""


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


def tool_inertia(R_palm: np.ndarray, a_palm: np.ndarray, tool_mass: float) -> np.ndarray:
    """The part of an F/T reading that the tool's own inertia takes away: add it to recover the contact wrench.

    The sensor carries the palm and pad below it (mass ``tool_mass``); accelerating them at ``a_palm`` takes
    m·a of the contact force, so the sensor reads ``f_env − m·R_palmᵀ·a`` (the driver's payload compensation
    removes only the weight). The tool's centre of mass is taken at the TCP and its rotational inertia is left
    out: for the shipped palm (:data:`TOOL_MASS`, COM 3.3 mm behind the contact face, 2.5e-4 kg m²) both are
    below 0.01 N m.

    Parameters
    ----------
    R_palm : (..., 3, 3) palm (tool) orientation in F_0.
    a_palm : (..., 3) m/s², acceleration of the palm's contact centre in F_0.
    tool_mass : kg, mass below the sensor (palm + pad).

    Returns
    -------
    (..., 6) [N, N m] in the reading's convention (tool frame, about the TCP); the torque part is zero.
    """
    f = tool_mass * np.einsum("...ji,...j->...i", R_palm, a_palm)
    return np.concatenate([f, np.zeros_like(f)], axis=-1)
