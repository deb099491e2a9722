"""UR10e kinematics: pinocchio model from the nominal DH table, closed-form IK, branch tracking.

The one kinematics module of the project (the planner's J⁻¹·ξ of eq 30b-c, the controller's
Jacobian, the simulator's arms). Frames: ``base`` is the pose of DH frame 0 (UR ``base_link``)
in F_0; the flange is DH frame 6 (UR ``tool0``); the palm is ``flange · tool``.

``Arm.ik`` returns all 8 closed-form branches (the standard UR solution, Hawkins 2013 /
Schreiber & Gosselin 2021) in a fixed order: index = 4·shoulder + 2·wrist + elbow with
shoulder 0: q1 = ψ + asin(d4/ρ), 1: q1 = ψ + π − asin(d4/ρ); wrist 0: q5 = +acos(z1·z6), 1: −acos;
elbow 0: q3 = +acos(c3), 1: −acos(c3). Angles are wrapped to (−π, π]; rows are NaN where a branch
has no solution. It is scalar ``math`` on floats, which beats numpy for one 4×4 pose.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from dual_grasp.errors import ReachabilityError
from dual_grasp.model.palms import PalmMotion, palm_motion
from dual_grasp.model.scene import RobotSetup

__all__ = ["UR10E_DH", "Arm", "PalmMotion", "ik_dh", "nearest_solution", "nearest_solutions", "palm_motion", "track_ik"]

UR10E_DH: dict[str, tuple[float, ...]] = {
    "d": (0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655),
    "a": (0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0),
    "alpha": (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0),
}
"""UR10e nominal DH parameters (m, rad), standard DH: T_i = Rz(q_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)."""

UR10E_JOINT_NAMES: tuple[str, ...] = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                      "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
UR10E_MAX_EFFORT = np.array([330.0, 330.0, 150.0, 56.0, 56.0, 56.0])   # N m, UR10e datasheet
UR10E_QD_HW_MAX = np.array([2.094, 2.094, 3.14, 3.14, 3.14, 3.14])    # rad/s, UR10e datasheet
UR10E_Q_LIMIT = 2 * math.pi                                             # rad, every joint ±360°

# Link masses and COMs in DH link frames (UR's published UR10e dynamics table). Principal moments
# are example-robot-data's UR10 ones with the long axis of links 2-3 mapped to DH x: plausible, not
# identified — nothing here depends on them beyond a gravity-compensated simulation.
UR10E_LINK_MASS = (7.369, 13.051, 3.989, 2.1, 1.98, 0.615)
UR10E_LINK_COM = ((0.021, 0.0, 0.027), (0.38, 0.0, 0.158), (0.24, 0.0, 0.068),
                  (0.0, 0.007, 0.018), (0.0, 0.007, 0.018), (0.0, 0.0, -0.026))
UR10E_LINK_INERTIA = ((0.0315, 0.0315, 0.0219), (0.0364, 0.4218, 0.4218), (0.0109, 0.1111, 0.1111),
                      (0.0051, 0.0051, 0.0055), (0.0051, 0.0051, 0.0055), (0.00053, 0.00053, 0.00057))

_D1, _D4, _D5, _D6 = UR10E_DH["d"][0], UR10E_DH["d"][3], UR10E_DH["d"][4], UR10E_DH["d"][5]
_A2, _A3 = UR10E_DH["a"][1], UR10E_DH["a"][2]
_TWO_PI = 2 * math.pi


def dh_transform(d: float, a: float, alpha: float) -> np.ndarray:
    """Fixed part Tz(d)·Tx(a)·Rx(α) of one standard DH link, (4, 4) (the chain behind eq 30b's J)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0, a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


def _wrap(x: np.ndarray) -> np.ndarray:
    """Angles in (−π, π]."""
    y = np.fmod(x + math.pi, _TWO_PI)
    return np.where(y <= 0.0, y + _TWO_PI, y) - math.pi


def _acos_clip(c: np.ndarray) -> np.ndarray:
    """acos tolerant of rounding just beyond ±1; NaN when genuinely outside."""
    inside = np.abs(c) <= 1.0 + 1e-10
    return np.where(inside, np.arccos(np.clip(c, -1.0, 1.0)), np.nan)


def ik_dh(T06: np.ndarray) -> np.ndarray:
    """All 8 closed-form IK branches of the flange poses T06 in DH frame 0 (eq 29c; order: module doc).

    Parameters
    ----------
    T06 : (..., 4, 4) flange (DH frame 6) poses in DH frame 0.

    Returns
    -------
    (..., 8, 6) joint angles in (−π, π]; NaN rows where a branch does not exist. A wrist singularity
    (sin q5 = 0) sets q6 = 0 and lets q4 absorb the rest. Computed for all poses at once (a joint
    path of a thousand samples: one pass of array arithmetic, not a thousand Python calls).
    """
    T = np.asarray(T06, dtype=float)
    (nx, ox, ax, px), (ny, oy, ay, py), (nz, oz, az, pz) = (np.moveaxis(T[..., i, :], -1, 0) for i in range(3))
    p5x, p5y, p5z = px - _D6 * ax, py - _D6 * ay, pz - _D6 * az
    rho = np.hypot(p5x, p5y)
    reach = rho >= abs(_D4)  # else the wrist centre is inside the shoulder-offset cylinder: no shoulder angle
    psi = np.arctan2(p5y, p5x)
    phi = np.arcsin(np.where(reach, _D4 / np.where(reach, rho, 1.0), np.nan))
    a2a3_2, a2sq_a3sq = 2.0 * _A2 * _A3, _A2 * _A2 + _A3 * _A3
    out = []
    for q1 in (psi + phi, psi + math.pi - phi):
        s1, c1 = np.sin(q1), np.cos(q1)
        acos5 = _acos_clip(s1 * ax - c1 * ay)  # z1·z6 = cos q5
        zx, zy = s1 * nx - c1 * ny, s1 * ox - c1 * oy  # z1·x6 = s5·c6, z1·y6 = −s5·s6
        for q5 in (acos5, -acos5):
            s5, c5 = np.sin(q5), np.cos(q5)
            regular = np.abs(s5) > 1e-12
            safe = np.where(regular, s5, 1.0)
            q6 = np.where(regular, np.arctan2(-zy / safe, zx / safe), 0.0)
            s6, c6 = np.sin(q6), np.cos(q6)
            # frame-4 origin p4 = p5 + d5·y5 with y5 = s6·x6 + c6·y6; x4 = c5c6·x6 − c5s6·y6 − s5·z6
            p4x = p5x + _D5 * (s6 * nx + c6 * ox)
            p4y = p5y + _D5 * (s6 * ny + c6 * oy)
            p4z = p5z + _D5 * (s6 * nz + c6 * oz)
            x4x = c5 * (c6 * nx - s6 * ox) - s5 * ax
            x4y = c5 * (c6 * ny - s6 * oy) - s5 * ay
            x4z = c5 * (c6 * nz - s6 * oz) - s5 * az
            q234 = np.arctan2(x4z, c1 * x4x + s1 * x4y)
            X, Y = c1 * p4x + s1 * p4y, p4z - _D1
            acos3 = _acos_clip((X * X + Y * Y - a2sq_a3sq) / a2a3_2)
            atan_xy = np.arctan2(Y, X)
            for q3 in (acos3, -acos3):
                q2 = atan_xy - np.arctan2(_A3 * np.sin(q3), _A2 + _A3 * np.cos(q3))
                row = np.stack([_wrap(q1), _wrap(q2), q3, _wrap(q234 - q2 - q3), q5, _wrap(q6)], axis=-1)
                # a branch exists only where every angle does (no elbow solution: the whole row NaN)
                out.append(np.where(np.isnan(row).any(axis=-1, keepdims=True), np.nan, row))
    return np.stack(out, axis=-2)


def _build_model(base: np.ndarray, tool: np.ndarray) -> tuple[pin.Model, int, int]:
    """Pinocchio model of one UR10e standing at ``base`` with palm frame ``flange · tool``."""
    model = pin.Model()
    model.name = "ur10e"
    parent, placement = 0, pin.SE3(base)
    for i in range(6):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, UR10E_JOINT_NAMES[i],
                             UR10E_MAX_EFFORT[i:i + 1], UR10E_QD_HW_MAX[i:i + 1],
                             np.array([-UR10E_Q_LIMIT]), np.array([UR10E_Q_LIMIT]))
        # Each link's inertia is given in its DH frame i = joint frame · Tz(d)·Tx(a)·Rx(α).
        link = pin.SE3(dh_transform(UR10E_DH["d"][i], UR10E_DH["a"][i], UR10E_DH["alpha"][i]))
        inertia = pin.Inertia(UR10E_LINK_MASS[i], np.array(UR10E_LINK_COM[i]), np.diag(UR10E_LINK_INERTIA[i]))
        model.appendBodyToJoint(jid, link.act(inertia), pin.SE3.Identity())
        parent, placement = jid, link
    flange = model.addFrame(pin.Frame("flange", parent, placement, pin.FrameType.OP_FRAME))
    palm = model.addFrame(pin.Frame("palm", parent, placement * pin.SE3(tool), pin.FrameType.OP_FRAME))
    return model, flange, palm


class Arm:
    """One UR10e with its base pose and palm tool (the J(q) of eq 30b-c).

    Parameters
    ----------
    base : (4, 4) DH frame 0 in F_0.
    tool : (4, 4) flange → palm.
    name : robot name used in errors ("left" | "right").
    """

    def __init__(self, base: ArrayLike, tool: ArrayLike, name: str = "ur10e") -> None:
        self.name = name
        self.base = np.array(base, dtype=float)
        self.tool = np.array(tool, dtype=float)
        self._base_inv = np.linalg.inv(self.base)
        self._tool_inv = np.linalg.inv(self.tool)
        self.model, self.flange_id, self.palm_id = _build_model(self.base, self.tool)
        self.data = self.model.createData()

    @classmethod
    def from_setup(cls, setup: RobotSetup) -> Arm:
        """The arm of a scene robot (base, tool, name)."""
        return cls(setup.base, setup.tool, setup.name)

    # ----------------------------------------------------------------- forward
    def fk(self, q: ArrayLike) -> np.ndarray:
        """Palm pose in F_0, (4, 4) (the end-effector pose z_d of §4)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return pin.updateFramePlacement(self.model, self.data, self.palm_id).homogeneous

    def fk_flange(self, q: ArrayLike) -> np.ndarray:
        """Flange (UR tool0) pose in F_0, (4, 4) (eq 30b's arm without the palm)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return pin.updateFramePlacement(self.model, self.data, self.flange_id).homogeneous

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Geometric Jacobian of the palm origin, [v; ω] in F_0 axes, (6, 6) (J of eq 30b)."""
        return pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), self.palm_id,
                                        pin.LOCAL_WORLD_ALIGNED)

    def fk_jacobian(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Palm pose (4, 4) and Jacobian (6, 6) from one kinematics pass (eq 30b)."""
        J = pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), self.palm_id,
                                     pin.LOCAL_WORLD_ALIGNED)
        return pin.updateFramePlacement(self.model, self.data, self.palm_id).homogeneous, J

    def manipulability(self, q: ArrayLike) -> float:
        """Yoshikawa manipulability √det(J·Jᵀ) = |det J| of the palm Jacobian (eq 30b's J)."""
        return abs(float(np.linalg.det(self.jacobian(q))))

    # ----------------------------------------------------------------- inverse
    def ik(self, T: ArrayLike) -> np.ndarray:
        """All 8 closed-form branches for palm poses T (..., 4, 4) in F_0 (eq 29c's inverse position analysis).

        Returns
        -------
        (..., 8, 6) rad, branch order and NaN convention of ``ik_dh``.
        """
        return ik_dh(self._base_inv @ np.asarray(T, dtype=float) @ self._tool_inv)

    def ik_nearest(self, T: ArrayLike, q_ref: ArrayLike, s: float = math.nan) -> np.ndarray:
        """The IK solution nearest ``q_ref`` over branches and 2π wraps (eq 29c), (6,).

        Raises
        ------
        ReachabilityError
            When no branch reaches T (``s`` is reported with it).
        """
        q = nearest_solution(self.ik(T), np.asarray(q_ref, dtype=float))
        if q is None:
            p = np.asarray(T)[:3, 3]
            raise ReachabilityError(self.name, s, f"pose x={p[0]:.3f}, y={p[1]:.3f}, z={p[2]:.3f} out of reach")
        return q


def _shifted(solutions: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Each solution moved by multiples of 2π per joint to lie nearest ``q_ref``."""
    return solutions + _TWO_PI * np.round((q_ref - solutions) / _TWO_PI)


def _nearest(solutions: np.ndarray, q_ref: np.ndarray) -> tuple[int, np.ndarray] | None:
    """(index, 2π-shifted row) of the solution nearest ``q_ref``; None if every row is NaN."""
    shifted = _shifted(solutions, q_ref)
    dist = np.sum((shifted - q_ref) ** 2, axis=1)
    if np.all(np.isnan(dist)):
        return None
    k = int(np.nanargmin(dist))
    return k, shifted[k]


def nearest_solution(solutions: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """Row of ``solutions`` (k, 6), 2π-shifted, nearest ``q_ref`` (6,); None if all NaN (eq 29c)."""
    found = _nearest(solutions, q_ref)
    return None if found is None else found[1]


def nearest_solutions(solutions: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """(n, 6) per pose the row of ``solutions`` (n, k, 6), 2π-shifted, nearest ``q_ref`` (n, 6).

    A pose without any solution gets a row with NaN in it.
    """
    shifted = _shifted(solutions, q_ref[:, None])
    dist = np.sum((shifted - q_ref[:, None]) ** 2, axis=2)
    best = np.argmin(np.where(np.isnan(dist), np.inf, dist), axis=1)
    return shifted[np.arange(best.size), best]


def track_ik(arm: Arm, T: ArrayLike, q_start: ArrayLike, s: ArrayLike, robot_name: str | None = None, *,
             min_manipulability: float = 0.02, max_step: float = 0.35) -> np.ndarray:
    """Joint path following one IK branch continuously along palm poses (the q_j(s) behind eq 30b-c).

    Each sample takes the solution nearest the previous one (the first: nearest ``q_start``).

    Parameters
    ----------
    T : (n, 4, 4) palm poses in F_0.
    q_start : (6,) reference posture for the first sample (e.g. the home posture).
    s : (n,) path parameter of each pose, reported in errors.
    robot_name : name in errors (default ``arm.name``).
    min_manipulability : |det J| below this counts as near-singular (UR10e: ~0.14 at the homes).
    max_step : rad, largest joint change allowed between consecutive samples before it is
        called a branch jump (use a grid fine enough that the true motion stays below it).

    Returns
    -------
    (n, 6) rad.

    Raises
    ------
    ReachabilityError
        "pose x=.., y=.., z=.. out of reach" (no branch, or the followed branch ends at the
        workspace boundary), "near singularity (manipulability m < threshold)" or "branch jump",
        with the offending s.
    """
    Ts = np.asarray(T, dtype=float)
    ss = np.asarray(s, dtype=float)
    name = robot_name or arm.name
    out = np.empty((Ts.shape[0], 6))
    prev = np.asarray(q_start, dtype=float)
    branch = -1
    every = arm.ik(Ts)  # (n, 8, 6)
    for k in range(Ts.shape[0]):
        p = Ts[k, :3, 3]
        where = f"pose x={p[0]:.3f}, y={p[1]:.3f}, z={p[2]:.3f}"
        sols = every[k]
        found = _nearest(sols, prev)
        if found is None:
            raise ReachabilityError(name, float(ss[k]), f"{where} out of reach")
        nearest, q = found
        m = arm.manipulability(q)
        if m < min_manipulability:
            raise ReachabilityError(name, float(ss[k]),
                                    f"near singularity (manipulability {m:.4f} < {min_manipulability}) at {where}")
        step = float(np.max(np.abs(q - prev)))
        if k > 0 and step > max_step:
            if np.isnan(sols[branch]).any():  # the followed branch ceased to exist: arm stretched out
                raise ReachabilityError(name, float(ss[k]), f"{where} out of reach of the followed IK branch "
                                        "(workspace boundary)")
            raise ReachabilityError(name, float(ss[k]), f"branch jump (joint step {step:.2f} rad > {max_step} rad "
                                    f"at {where}; refine the grid or move the path away from singularities)")
        out[k] = prev = q
        branch = nearest
    return out
