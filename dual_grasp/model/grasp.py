"""The grasp model: net wrench, grasp matrix, force distribution and friction (eqs 1-16).

Everything is vectorised over n samples. Frames: wrenches are in F_0 unless a name says
otherwise; ``ContactForces`` are projected on F_l (eq 11). Friction models come from
:mod:`dual_grasp.model.friction`: each is a set of second-order cones on [f_Tx, f_Ty, t_N] against the
normal force, so the numpy checks here and the planner's CasADi constraints share one definition.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from dual_grasp.model import friction
from dual_grasp.model.path import ObjectMotion

if TYPE_CHECKING:
    from dual_grasp.model.scene import Scene


def skew(v: ArrayLike) -> np.ndarray:
    """Skew-symmetric matrix ṽ with ṽ·x = v × x (the r̃ of eq 2b), (..., 3) -> (..., 3, 3)."""
    a = np.asarray(v, dtype=float)
    z = np.zeros_like(a[..., 0])
    return np.stack([
        np.stack([z, -a[..., 2], a[..., 1]], axis=-1),
        np.stack([a[..., 2], z, -a[..., 0]], axis=-1),
        np.stack([-a[..., 1], a[..., 0], z], axis=-1),
    ], axis=-2)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (n, 3) arrays, as in eq 1b (np.cross has a large per-call overhead)."""
    if a.ndim == 1 and b.ndim == 1:  # one vector (the 500 Hz controller): Python floats, ~2 µs instead of ~6.5
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


# ===================================================================== grasp matrices (eqs 4-9)
def _blocks(rows: list[list[np.ndarray | float]], lead: tuple[int, ...]) -> np.ndarray:
    eye = np.broadcast_to(np.eye(3), lead + (3, 3))
    zero = np.zeros(lead + (3, 3))

    def block(b: np.ndarray | float) -> np.ndarray:
        if isinstance(b, np.ndarray):
            return b
        return zero if b == 0 else b * eye

    return np.concatenate([np.concatenate([block(b) for b in row], axis=-1) for row in rows], axis=-2)


def grasp_matrix(r_BEl: ArrayLike, r_BEr: ArrayLike) -> np.ndarray:
    """Grasp matrix W with W·h_{l,r} = h_b (eq 4).

    Parameters
    ----------
    r_BEl, r_BEr : (..., 3) contact centres relative to B, in the caller's common frame.

    Returns
    -------
    (..., 6, 12).
    """
    rl, rr = skew(r_BEl), skew(r_BEr)
    return _blocks([[1, 0, 1, 0], [rl, 1, rr, 1]], rl.shape[:-2])


def W_pinv(r_BEl: ArrayLike, r_BEr: ArrayLike) -> np.ndarray:
    """Weighted pseudo-inverse W† = G·Wᵀ(W·G·Wᵀ)⁻¹ with the G of eq 6, in closed form (eq 7).

    Returns
    -------
    (..., 12, 6).
    """
    rl, rr = skew(r_BEl), skew(r_BEr)
    return _blocks([[0.5, 0], [-0.5 * rl, 0.5], [0.5, 0], [-0.5 * rr, 0.5]], rl.shape[:-2])


def G_weight() -> np.ndarray:
    """Weighting matrix G of eq 6, (12, 12)."""
    return _blocks([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]], ())


def V(r_BEl: ArrayLike, r_BEr: ArrayLike) -> np.ndarray:
    """Orthogonal complement V of W (W·V = 0) mapping the internal wrench h_p into h_{l,r} (eq 8).

    Returns
    -------
    (..., 12, 6).
    """
    rl, rr = skew(r_BEl), skew(r_BEr)
    return _blocks([[1, 0], [-rl, 1], [-1, 0], [rr, -1]], rl.shape[:-2])


def V_pinv(r_BEl: ArrayLike, r_BEr: ArrayLike) -> np.ndarray:
    """Pseudo-inverse V† of V, h_p = V†·h_{l,r} (eq 9).

    Returns
    -------
    (..., 6, 12).
    """
    rl, rr = skew(r_BEl), skew(r_BEr)
    return 0.5 * _blocks([[1, 0, -1, 0], [rl, 1, -rr, -1]], rl.shape[:-2])


def internal_wrench(h_l: ArrayLike, h_r: ArrayLike, r_BEl: ArrayLike, r_BEr: ArrayLike) -> np.ndarray:
    """Internal (prestress) wrench h_p = V†·[h_l; h_r] from two palm wrenches (eq 9).

    Parameters
    ----------
    h_l, h_r : (..., 6) wrenches [f; t] the palms exert on the object, torques about E_l / E_r.
    r_BEl, r_BEr : (..., 3) contact centres relative to B, same frame as the wrenches.

    Returns
    -------
    (..., 6) h_p = [f_p; t_p].
    """
    hl, hr = np.asarray(h_l, dtype=float), np.asarray(h_r, dtype=float)
    fl, tl, fr, tr = hl[..., :3], hl[..., 3:], hr[..., :3], hr[..., 3:]
    f_p = 0.5 * (fl - fr)
    rl, rr = np.asarray(r_BEl, dtype=float), np.asarray(r_BEr, dtype=float)
    t_p = 0.5 * (cross(rl, fl) + tl - cross(rr, fr) - tr)
    return np.concatenate([f_p, t_p], axis=-1)


# ===================================================================== wrenches (eqs 1, 10, 11)
def net_wrench(scene: Scene, motion: ObjectMotion) -> np.ndarray:
    """Net wrench h_b = [f_b; t_b] the palms must exert on the object, in F_0 (eq 1).

    f_b = m_b(r̈ − g) with g = [0, 0, −g]; t_b = Θ·ω̇ + ω × Θ·ω with Θ = R·Θ_B·Rᵀ (about B).

    Returns
    -------
    (n, 6).
    """
    f_b = scene.mass * (motion.rdd - scene.g_vec)
    # Euler's equation in F_b (constant Θ_B), rotated back: avoids forming R·Θ_B·Rᵀ per sample.
    w_b = np.einsum("nji,nj->ni", motion.R, motion.omega)
    wd_b = np.einsum("nji,nj->ni", motion.R, motion.omegad)
    t_body = wd_b @ scene.inertia.T + cross(w_b, w_b @ scene.inertia.T)
    t_b = np.einsum("nij,nj->ni", motion.R, t_body)
    return np.concatenate([f_b, t_b], axis=1)


def contact_offsets(scene: Scene, motion: ObjectMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """r_BEl, r_BEr and the contact normal n_l = z_l, all in F_0 (eq 16), each (n, 3)."""
    r_l = motion.R @ scene.r_BE("left")
    r_r = motion.R @ scene.r_BE("right")
    n_l = motion.R @ scene.R_bl[:, 2]
    return r_l, r_r, n_l


def contact_wrenches(scene: Scene, motion: ObjectMotion, f_p: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Palm wrenches on the object for prestress f_p along n_l and t_p = 0, in F_0 (eq 10).

    Parameters
    ----------
    f_p : (n,) or scalar, N.

    Returns
    -------
    h_l, h_r : (n, 6) [f; t], torques about E_l and E_r.
    """
    h_b = net_wrench(scene, motion)
    r_l, r_r, n_l = contact_offsets(scene, motion)
    fp = np.broadcast_to(np.asarray(f_p, dtype=float), (motion.n,))[:, None] * n_l
    half_f, half_t = 0.5 * h_b[:, :3], 0.5 * h_b[:, 3:]
    f_l, f_r = half_f + fp, half_f - fp
    t_l = half_t - cross(r_l, f_l)
    t_r = half_t - cross(r_r, f_r)
    return np.concatenate([f_l, t_l], axis=1), np.concatenate([f_r, t_r], axis=1)


@dataclasses.dataclass(frozen=True, eq=False)
class ContactForces:
    """Contact forces projected on F_l and contact torsions about z_l (eq 11).

    Attributes
    ----------
    f_left, f_right : (n, 3) [f_Tx, f_Ty, f_N] in F_l; pushing means f_left N > 0, f_right N < 0 (eq 12a-b).
    t_left_N, t_right_N : (n,) torsion about z_l of each palm's wrench about its own contact centre, N m.
    """

    f_left: np.ndarray
    f_right: np.ndarray
    t_left_N: np.ndarray
    t_right_N: np.ndarray

    @property
    def normal(self) -> np.ndarray:
        """Pushing normal force of each side, (n, 2) [f_l,N, −f_r,N]: > 0 when both palms push."""
        return np.stack([self.f_left[:, 2], -self.f_right[:, 2]], axis=1)

    @property
    def tangential(self) -> np.ndarray:
        """Tangential force magnitudes f_T = √(f_Tx² + f_Ty²), (n, 2) [left, right] (eq 12c)."""
        return np.stack([np.hypot(self.f_left[:, 0], self.f_left[:, 1]),
                         np.hypot(self.f_right[:, 0], self.f_right[:, 1])], axis=1)

    @property
    def torsion(self) -> np.ndarray:
        """Contact torsions (n, 2) [t_l,N, t_r,N] (eq 15)."""
        return np.stack([self.t_left_N, self.t_right_N], axis=1)


def contact_forces(scene: Scene, motion: ObjectMotion, f_p: ArrayLike) -> ContactForces:
    """Contact forces on F_l and torsions about z_l for prestress f_p (eqs 10-11).

    Parameters
    ----------
    f_p : (n,) or scalar, N.
    """
    h_l, h_r = contact_wrenches(scene, motion, f_p)
    r_0l = motion.R @ scene.R_bl  # (n, 3, 3): F_l axes in F_0
    f_left = np.einsum("nji,nj->ni", r_0l, h_l[:, :3])
    f_right = np.einsum("nji,nj->ni", r_0l, h_r[:, :3])
    z_l = r_0l[:, :, 2]
    return ContactForces(f_left=f_left, f_right=f_right, t_left_N=np.einsum("ni,ni->n", z_l, h_l[:, 3:]),
                         t_right_N=np.einsum("ni,ni->n", z_l, h_r[:, 3:]))


# ===================================================================== friction (eqs 12, 15)
def _contact_x(forces: ContactForces) -> np.ndarray:
    """[f_Tx, f_Ty, t_N] per sample and side, (n, 2, 3) [left, right]."""
    return np.stack([np.stack([forces.f_left[:, 0], forces.f_left[:, 1], forces.t_left_N], axis=1),
                     np.stack([forces.f_right[:, 0], forces.f_right[:, 1], forces.t_right_N], axis=1)], axis=1)


def friction_ratio(forces: ContactForces, scene: Scene, model: str | None = None) -> np.ndarray:
    """Friction utilisation per side, (n, 2) [left, right]; ≤ 1 means no slip (eqs 12, 15).

    ``model`` (default ``scene.friction_model``, a key of :data:`dual_grasp.model.friction.FRICTION_MODELS`):
    "paper" = max(f_T/(μ*f_N), |t_N|/(μ_t*f_N)); "limit_surface" = √((f_T/μ*)² + (t_N/μ_t*)²)/f_N.
    A palm that pulls (eq 12a-b violated) gives +inf.
    """
    fm = friction.friction_model(model or scene.friction_model)
    return fm.ratio(_contact_x(forces), forces.normal, scene.mu_star, scene.mu_t_star)


def sliding_ratio(forces: ContactForces, scene: Scene) -> np.ndarray:
    """f_T/(μ*·f_N) per side, (n, 2); +inf for a pulling palm (eq 12c, the paper's Figs 10-11)."""
    return friction.cone_ratio(_contact_x(forces), forces.normal, friction.sliding_weights(scene.mu_star))


def torsion_ratio(forces: ContactForces, scene: Scene) -> np.ndarray:
    """|t_N|/(μ_t*·f_N) per side, (n, 2); +inf for a pulling palm (eq 15)."""
    return friction.cone_ratio(_contact_x(forces), forces.normal, friction.torsion_weights(scene.mu_t_star))


def static_fp_min(scene: Scene, model: str | None = None, theta: ArrayLike = (0.0, 0.0, 0.0)) -> float:
    """Smallest prestress f_p that holds the box at rest in orientation θ (eqs 12, 15 with r̈ = ω = ω̇ = 0).

    Solves max_side friction_ratio(f_p) = 1 for f_p with a bracketing root finder, so it holds
    for any registered model and any orientation; at θ = 0 with the default scene it gives
    m_b·g/(2μ*) = 20.7 N (paper) and √(20.73² + 18.65²) = 27.9 N (limit surface).

    Returns
    -------
    float, N.
    """
    rest = ObjectMotion.at_rest(np.zeros(3), theta)

    def excess(fp: float) -> float:
        return float(friction_ratio(contact_forces(scene, rest, fp), scene, model).max()) - 1.0

    # Below |½ f_b · n_l| one palm pulls (eq 12a-b); just above it the ratio is huge but finite.
    normal_load = abs(float(contact_forces(scene, rest, 0.0).f_left[0, 2]))
    lo = normal_load * (1 + 1e-12) + 1e-9
    if excess(lo) <= 0:
        return lo
    hi = 2 * lo + 1.0
    while excess(hi) > 0:
        hi *= 2
    return float(brentq(excess, lo, hi, xtol=1e-10, rtol=1e-12))
