"""The admittance law of one palm: eqs 31-32 integrated per step, the commanded twist, q̇_c = J⁻¹ξ (eq 34).

Inputs are the internal-wrench error already signed for this palm and rotated into the desired palm
frame; outputs are the admittance offsets (commanded minus desired pose) and the joint velocities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dual_grasp.control.gains import AdmittanceGains
from dual_grasp.control.reference import PalmSample
from dual_grasp.model.rotations import matrix_from_quat


@dataclass
class Offsets:
    """State of eq 31, in the desired palm frame F_d.

    Attributes
    ----------
    dr, dr_dot : (3,) m, m/s, position offset Δr_cd and its rate.
    Q_cd : (4,) unit quaternion [η, ε] of the orientation offset R_dᵀ·R_c.
    dw : (3,) rad/s, angular-velocity offset Δω.
    """

    dr: np.ndarray = field(default_factory=lambda: np.zeros(3))
    dr_dot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    Q_cd: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    dw: np.ndarray = field(default_factory=lambda: np.zeros(3))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors; ``model.grasp.cross`` is vectorised and costs 4× this on single vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def rotation_error(R_c: np.ndarray, R_m: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad in F_0 taking R_m to R_c, small-angle form ½·vee(R_c R_mᵀ − R_m R_cᵀ)."""
    E = R_c @ R_m.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class AdmittanceLaw:
    """Eq 31 with the quaternion stiffness of eq 32, integrated by semi-implicit Euler.

    Parameters
    ----------
    gains : M, D, K of both parts (palm frame) and the pose-feedback gain k_pose.
    """

    def __init__(self, gains: AdmittanceGains) -> None:
        self.gains = gains
        self.offsets = Offsets()
        self._Minv_t = 1.0 / gains.M_t
        self._Minv_r = 1.0 / gains.M_r

    def reset(self) -> None:
        """Zero offsets: commanded pose = desired pose."""
        self.offsets = Offsets()

    def integrate(self, delta_f: np.ndarray, delta_t: np.ndarray, dt: float) -> None:
        """Advance the offsets one step.

        Parameters
        ----------
        delta_f, delta_t : (3,) N, N m, internal-force and -torque error driving this palm, in F_d.
        dt : s, step.
        """
        g = self.gains
        o = self.offsets
        acc = self._Minv_t * (delta_f - g.D_t * o.dr_dot - g.K_t * o.dr)  # eq 31a
        o.dr_dot = o.dr_dot + dt * acc
        o.dr = o.dr + dt * o.dr_dot
        eta, eps = o.Q_cd[0], o.Q_cd[1:]
        K_eps = g.K_r * eps
        # K_r' ε_cd = 2(η I − ε̃)ᵀ K_r ε_cd (eq 32); (η I − ε̃)ᵀ = η I + ε̃, so no matrix is built
        K_r_eps = 2.0 * (eta * K_eps + _cross(eps, K_eps))
        alpha = self._Minv_r * (delta_t - g.D_r * o.dw - K_r_eps)  # eq 31b
        o.dw = o.dw + dt * alpha
        # Q_cd ← exp(½·Δω·dt) ⊗ Q_cd (Δω in the desired frame)
        h = 0.5 * dt * o.dw
        a = math.sqrt(h @ h)
        dq = np.array([1.0, 0.0, 0.0, 0.0]) if a < 1e-12 else np.concatenate([[math.cos(a)], math.sin(a) / a * h])
        w0, v0 = dq[0], dq[1:]
        w1, v1 = o.Q_cd[0], o.Q_cd[1:]
        q = np.concatenate([[w0 * w1 - v0 @ v1], w0 * v1 + w1 * v0 + _cross(v0, v1)])
        o.Q_cd = q / math.sqrt(q @ q)

    def desired_at(self, T_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The desired pose (p (3,) m, R (3, 3)) whose commanded pose, with the present offsets, is ``T_m`` (4, 4):
        the inverse of ``r_c = r_d + R_d·Δr_cd``, ``R_c = R_d·R_cd`` (eq 31)."""
        o = self.offsets
        R_d = T_m[:3, :3] @ matrix_from_quat(o.Q_cd).T
        return T_m[:3, 3] - R_d @ o.dr, R_d

    def commanded_twist(self, ref: PalmSample, T_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Commanded palm twist with pose feedback, ξ = ξ_c + k_pose·[r_c − r_m; rot(R_c R_mᵀ)].

        A velocity-driven robot integrates its tracking error; the feedback on the measured pose keeps
        the palm on the commanded pose, and the squeeze with it.

        Parameters
        ----------
        ref : desired palm pose p, R and twist v, w (F_0).
        T_m : (4, 4) measured palm pose in F_0.

        Returns
        -------
        offset : (3,) m, admittance position offset R_d·Δr_cd in F_0.
        xi : (6,) [m/s, rad/s] commanded twist [v; ω] in F_0.
        """
        o = self.offsets
        R_d = ref.R
        offset = R_d @ o.dr
        p_c = ref.p + offset
        R_c = R_d @ matrix_from_quat(o.Q_cd)
        v_c = ref.v + R_d @ o.dr_dot + _cross(ref.w, offset)
        w_c = ref.w + R_d @ o.dw
        xi = np.empty(6)
        k = self.gains.k_pose
        xi[:3] = v_c + k * (p_c - T_m[:3, 3])
        xi[3:] = w_c + k * rotation_error(R_c, T_m[:3, :3])
        return offset, xi


def joint_velocities(J: np.ndarray, xi: np.ndarray, qd_max: np.ndarray) -> np.ndarray:
    """q̇_c = J(q)⁻¹·ξ (eq 34), scaled down uniformly so that |q̇_c,i| ≤ q̇_max,i.

    One factor for all joints keeps the commanded palm direction.

    Parameters
    ----------
    J : (6, 6) palm Jacobian, rows [v; ω] in F_0.
    xi : (6,) [m/s, rad/s] commanded twist.
    qd_max : (6,) rad/s, joint-speed limits.

    Returns
    -------
    (6,) rad/s; non-finite if J or ξ is (the caller judges that fault).
    """
    qd = np.linalg.solve(J, xi)
    scale = float(np.max(np.abs(qd) / qd_max))
    return qd / scale if scale > 1.0 else qd
