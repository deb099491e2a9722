"""Path constraints of the OCP (eqs 24-25, 29e-g), each defined once.

Along a fixed path every contact quantity of eq 23 and eq 25 is affine in (ṡ², s̈, 1, f_p)
with coefficients that depend on s only (the structure TOPP exploits): r̈ = r''ṡ² + r's̈,
ω = Aθ'ṡ, ω̇ = (Aθ'' + Ȧ'θ')ṡ² + Aθ's̈ and the torque ω×Θω is quadratic in ṡ. Likewise the
joint speeds are q̇ = q'(s)·ṡ with q'(s) = J(q(s))⁻¹ξ'(s) (eq 30b-c). So we evaluate the
math core once on an s-grid at the basis points and keep the coefficient arrays; the OCP
(through a B-spline interpolant), the convex lower bound (at the grid points) and the
fine-grid re-check all read the same constraint objects below.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dual_grasp.model import grasp, kinematics
from dual_grasp.model.friction import friction_model
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import Path
from dual_grasp.model.scene import Scene

SIDES = ("left", "right")
# Force channels per sample: the contact forces projected on F_l and the contact torsions.
CHANNELS = ("left_Tx", "left_Ty", "left_N", "left_tN", "right_Tx", "right_Ty", "right_N", "right_tN")
_SIGN = {"left": 1.0, "right": -1.0}  # sign of f_N that pushes on the box (eqs 12a-b)


def force_channels(forces: grasp.ContactForces) -> np.ndarray:
    """(n, 8) channel matrix in CHANNELS order from the model's contact forces (eq 11)."""
    return np.column_stack(
        [forces.f_left, forces.t_left_N[:, None], forces.f_right, forces.t_right_N[:, None]]
    )


@dataclass(frozen=True)
class FrictionCone:
    """One no-slip cone of one palm, in the channels: ‖(w_i·c_i)_i‖ ≤ σ·f_N.

    The weights come from the math core's friction-model registry
    (:data:`dual_grasp.model.friction.FRICTION_MODELS`), so the OCP, the bound and the re-check
    share its definition. σ = +1 (left), −1 (right) makes σ·f_N > 0 mean "the palm pushes".
    The OCP writes it as Σ(w_i c_i)² − (σ f_N)² ≤ 0 with σ f_N ≥ 0; the bound as a cone.
    """

    name: str
    side: str
    terms: tuple[tuple[int, float], ...]  # (channel index, weight)

    @property
    def normal(self) -> int:
        """Channel index of this palm's f_N."""
        return CHANNELS.index(f"{self.side}_N")

    def tangential_sq(self, ch: Sequence[Any]) -> Any:
        """Σ (w_i·c_i)², for numpy columns or CasADi scalars alike."""
        return sum((w * ch[i]) ** 2 for i, w in self.terms)

    def push(self, ch: Sequence[Any]) -> Any:
        """σ·f_N (> 0 when the palm pushes on the box)."""
        return _SIGN[self.side] * ch[self.normal]


def _cone_name(w: np.ndarray) -> str:
    if w[2] == 0:
        return "sliding"
    return "torsion" if w[0] == w[1] == 0 else "limit surface"


def friction_cones(scene: Scene, model: str) -> list[FrictionCone]:
    """The no-slip cones (eqs 24-25, or the limit surface) of both palms for a friction model."""
    weights = friction_model(model).cone_weights(scene.mu_star, scene.mu_t_star)  # (k, 3) on [f_Tx, f_Ty, t_N]
    cones = []
    for side in SIDES:
        idx = [CHANNELS.index(f"{side}_{c}") for c in ("Tx", "Ty", "tN")]
        for w in weights:
            terms = tuple((i, float(wi)) for i, wi in zip(idx, w, strict=True) if wi != 0)
            cones.append(FrictionCone(f"{side} {_cone_name(w)}", side, terms))
    return cones


@dataclass(frozen=True)
class PathCoefficients:
    """Constraint coefficients on an s-grid (M points).

    channels(s, ṡ, s̈, f_p) = fb·ṡ² + fa·s̈ + fc + ff·f_p, and q̇ = dq·ṡ.

    Attributes
    ----------
    s : (M,) grid in [0, 1].
    fb, fa, fc, ff : (M, 8) force-channel coefficients (N, N m).
    q : (M, 12) joint path [left, right] from the analytic IK branch of the home posture (rad).
    dq : (M, 12) q'(s) (rad per unit s).
    """

    s: np.ndarray
    fb: np.ndarray
    fa: np.ndarray
    fc: np.ndarray
    ff: np.ndarray
    q: np.ndarray
    dq: np.ndarray

    def channels(self, sd: np.ndarray, sdd: np.ndarray, f_p: np.ndarray) -> np.ndarray:
        """(M, 8) channel values at the grid points for given (M,) ṡ, s̈, f_p."""
        return self.fb * (sd**2)[:, None] + self.fa * sdd[:, None] + self.fc + self.ff * f_p[:, None]

    def table(self) -> np.ndarray:
        """(M, 44) [fb, fa, fc, ff, dq] stacked, the interpolant's data."""
        return np.hstack([self.fb, self.fa, self.fc, self.ff, self.dq])


def arms(scene: Scene) -> dict[str, kinematics.Arm]:
    """The two UR10e models of the scene."""
    return {side: kinematics.Arm.from_setup(scene.robot(side)) for side in SIDES}


def joint_path(scene: Scene, path: Path, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint path and q'(s) of both robots (eq 30b-c with ṡ = 1).

    Returns
    -------
    q : (M, 12) [q_l, q_r] along the path on the IK branch nearest each home posture.
    dq : (M, 12) q'(s) = J(q)⁻¹ ξ'(s).
    """
    unit = path.motion(s, np.ones_like(s), np.zeros_like(s))
    qs, dqs = [], []
    for side, arm in arms(scene).items():
        palm = palm_motion(scene, side, unit)
        q0 = arm.ik_nearest(palm.T[0], scene.robot(side).home_q)
        q = kinematics.track_ik(arm, palm.T, q0, s, side)
        dq = np.stack([np.linalg.solve(arm.jacobian(qi), xi) for qi, xi in zip(q, palm.twist, strict=True)])
        qs.append(q)
        dqs.append(dq)
    return np.hstack(qs), np.hstack(dqs)


def path_coefficients(scene: Scene, path: Path, s: np.ndarray) -> PathCoefficients:
    """Evaluate the math core at the basis points (ṡ², s̈, 1, f_p) on the grid s (M,)."""
    zero, one = np.zeros_like(s), np.ones_like(s)

    def ch(sd: np.ndarray, sdd: np.ndarray, f_p: np.ndarray) -> np.ndarray:
        return force_channels(grasp.contact_forces(scene, path.motion(s, sd, sdd), f_p))

    fc = ch(zero, zero, zero)
    q, dq = joint_path(scene, path, s)
    return PathCoefficients(
        s=s,
        fb=ch(one, zero, zero) - fc,
        fa=ch(zero, one, zero) - fc,
        fc=fc,
        ff=ch(zero, zero, one) - fc,
        q=q,
        dq=dq,
    )


def required_fp(coeffs: PathCoefficients, cones: list[FrictionCone], sd: np.ndarray, sdd: np.ndarray) -> np.ndarray:
    """(M,) smallest f_p meeting every cone at the grid points for a given motion law.

    Only f_N depends on f_p, and affinely, so each cone ‖w∘c‖ ≤ σ f_N gives the closed form
    f_p ≥ (‖w∘c‖ − σ·f_N(f_p = 0)) / (σ·∂f_N/∂f_p).

    Parameters
    ----------
    sd, sdd : (M,) ṡ and s̈ at the grid points.
    """
    ch0 = coeffs.channels(sd, sdd, np.zeros_like(sd))
    cols = [ch0[:, i] for i in range(ch0.shape[1])]
    dfdp = [coeffs.ff[:, i] for i in range(coeffs.ff.shape[1])]
    need = [(np.sqrt(c.tangential_sq(cols)) - c.push(cols)) / c.push(dfdp) for c in cones]
    return np.max(need, axis=0)
