"""The controller's reference: a plan turned, once at load, into palm trajectories of both robots.

Per control step only interpolation on the plan's uniform grid is left (O(1) index, a few
3-vectors and one quaternion nlerp), so a step stays well below a millisecond.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import ObjectMotion, rot_xyz
from dual_grasp.model.plan import Plan
from dual_grasp.model.rotations import continuous_quats, matrix_from_quat, quat_from_matrix
from dual_grasp.model.scene import SIDES, Scene


@dataclass(frozen=True)
class PalmSample:
    """Desired state at one instant (all in F_0).

    Attributes
    ----------
    s : path parameter.
    f_p : N, planned internal force.
    n : (3,) contact normal n_l = z_l.
    p, R : (3,) m and (3, 3) desired pose of this robot's palm.
    v, w : (3,) m/s, rad/s desired palm twist.
    a, wd : (3,) m/s², rad/s² desired palm twist derivative.
    R_other : (3, 3) desired orientation of the other palm (rotates its F/T reading to F_0).
    v_other, a_other : (3,) m/s, m/s² desired velocity and acceleration of the other palm (its tool's inertia).
    r_BEl, r_BEr : (3,) m contact centres relative to B.
    R_0l : (3, 3) F_l axes in F_0.
    sd, sdd : planned path speed ṡ (1/s) and acceleration s̈ (1/s²).
    """

    s: float
    f_p: float
    n: np.ndarray
    p: np.ndarray
    R: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    wd: np.ndarray
    R_other: np.ndarray
    r_BEl: np.ndarray
    r_BEr: np.ndarray
    R_0l: np.ndarray
    v_other: np.ndarray = field(default_factory=lambda: np.zeros(3))
    a_other: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sd: float = 0.0
    sdd: float = 0.0

    def at_rest(self) -> PalmSample:
        """The same pose, forces and frames with zero twist, twist derivative and path speed."""
        z = np.zeros(3)
        return PalmSample(s=self.s, f_p=self.f_p, n=self.n, p=self.p, R=self.R, v=z, w=z, a=z, wd=z,
                          R_other=self.R_other, r_BEl=self.r_BEl, r_BEr=self.r_BEr, R_0l=self.R_0l, v_other=z,
                          a_other=z)

    def time_scaled(self, rate: float, drate: float) -> PalmSample:
        """This sample followed at path-time rate λ = ``rate`` (1) changing at λ̇ = ``drate`` (1/s).

        Twist ·λ, twist derivative ·λ² + twist·λ̇ (and ṡ, s̈ likewise).
        """
        if rate == 1.0 and drate == 0.0:
            return self
        return PalmSample(s=self.s, f_p=self.f_p, n=self.n, p=self.p, R=self.R, v=rate * self.v, w=rate * self.w,
                          a=rate * rate * self.a + drate * self.v, wd=rate * rate * self.wd + drate * self.w,
                          R_other=self.R_other, r_BEl=self.r_BEl, r_BEr=self.r_BEr, R_0l=self.R_0l,
                          v_other=rate * self.v_other, a_other=rate * rate * self.a_other + drate * self.v_other,
                          sd=rate * self.sd, sdd=rate * rate * self.sdd + drate * self.sd)


class PlanReference:
    """Palm trajectories of both robots precomputed from a plan (object motion ∘ contact offset).

    Parameters
    ----------
    plan : the plan (uniform grid ≤ 4 ms).
    scene : the scene (contact offsets r_BE, palm orientations R_bE).
    side : "left" | "right", the robot this reference is for.
    """

    def __init__(self, plan: Plan, scene: Scene, side: str) -> None:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        smp = plan.samples
        n = len(smp)
        zero = np.zeros((n, 3))
        R = rot_xyz(smp.theta)
        motion = ObjectMotion(s=smp.s, r=smp.r, rd=smp.rd, rdd=smp.rdd, rddd=zero, theta=smp.theta, R=R,
                              omega=smp.omega, omegad=smp.omegad, omegadd=zero)
        other = "right" if side == "left" else "left"
        own = palm_motion(scene, side, motion)
        oth = palm_motion(scene, other, motion)
        self.side = side
        self.t = np.asarray(smp.t, dtype=float)
        self.t0 = float(self.t[0])
        self.h = float(self.t[1] - self.t[0])
        self.t_e = float(self.t[-1] - self.t[0])
        self.n = n
        self.s = np.asarray(smp.s, dtype=float)
        self.sd = np.asarray(smp.sd, dtype=float)
        self.sdd = np.asarray(smp.sdd, dtype=float)
        self._s_monotone = np.maximum.accumulate(self.s)
        self.theta = np.asarray(smp.theta, dtype=float)
        self.fp_min = float(plan.params.fp_min)
        self.f_p = np.asarray(smp.f_p, dtype=float)
        self.R_0l = R @ scene.R_bl
        self.normal = self.R_0l[:, :, 2].copy()
        self.p = own.T[:, :3, 3].copy()
        self.q = continuous_quats(quat_from_matrix(own.T[:, :3, :3]))
        self.v = own.twist[:, :3].copy()
        self.w = own.twist[:, 3:].copy()
        self.a = own.twist_dot[:, :3].copy()
        self.wd = own.twist_dot[:, 3:].copy()
        self.R_other = oth.T[:, :3, :3].copy()
        self.v_other = oth.twist[:, :3].copy()
        self.a_other = oth.twist_dot[:, :3].copy()
        self.qd = np.asarray(smp.qd_left if side == "left" else smp.qd_right, dtype=float)
        self.r_BEl = R @ scene.r_BE("left")
        self.r_BEr = R @ scene.r_BE("right")

    def at(self, tau: float) -> PalmSample:
        """Desired state at plan time ``tau`` (s from the plan's first sample), clamped to [0, t_e]."""
        x = (tau - 0.0) / self.h
        if x <= 0.0:
            i, u = 0, 0.0
        elif x >= self.n - 1:
            i, u = self.n - 2, 1.0
        else:
            i = int(x)
            u = x - i
        j = i + 1
        k = j if u >= 0.5 else i
        c0, c1 = 1.0 - u, u
        q = c0 * self.q[i] + c1 * self.q[j]
        q /= np.sqrt(q @ q)
        return PalmSample(
            s=c0 * self.s[i] + c1 * self.s[j],
            f_p=c0 * self.f_p[i] + c1 * self.f_p[j],
            n=self.normal[k],
            p=c0 * self.p[i] + c1 * self.p[j],
            R=matrix_from_quat(q),
            v=c0 * self.v[i] + c1 * self.v[j],
            w=c0 * self.w[i] + c1 * self.w[j],
            a=c0 * self.a[i] + c1 * self.a[j],
            wd=c0 * self.wd[i] + c1 * self.wd[j],
            R_other=self.R_other[k],
            v_other=c0 * self.v_other[i] + c1 * self.v_other[j],
            a_other=c0 * self.a_other[i] + c1 * self.a_other[j],
            r_BEl=self.r_BEl[k],
            r_BEr=self.r_BEr[k],
            R_0l=self.R_0l[k],
            sd=c0 * self.sd[i] + c1 * self.sd[j],
            sdd=c0 * self.sdd[i] + c1 * self.sdd[j],
        )

    def index(self, tau: float) -> int:
        """The sample nearest plan time ``tau`` (s), clamped to the plan."""
        return min(max(int(round(tau / self.h)), 0), self.n - 1)

    def theta_at(self, tau: float) -> np.ndarray:
        """Object XYZ Euler angles θ (3,) rad at plan time ``tau`` (nearest sample)."""
        return self.theta[self.index(tau)]

    def tau_of_s(self, s: float) -> float:
        """Plan time (s from the first sample) at which the plan reaches path parameter ``s``."""
        return float(np.interp(s, self._s_monotone, self.t - self.t0))
