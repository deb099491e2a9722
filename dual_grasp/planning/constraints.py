"""Path constraints of the OCP (eqs 24-25, 29e-h), one object per constraint.

Along a fixed path every contact quantity of eq 23 and eq 25 is affine in (ṡ², s̈, 1, f_p)
with coefficients that depend on s only (the structure TOPP exploits): r̈ = r''ṡ² + r's̈,
ω = Aθ'ṡ, ω̇ = (Aθ'' + Ȧ'θ')ṡ² + Aθ's̈ and the torque ω×Θω is quadratic in ṡ. Likewise the
joint speeds are q̇ = q'(s)·ṡ with q'(s) = J(q(s))⁻¹ξ'(s) (eq 30b-c). So the math core is
evaluated once on an s-grid at the basis points (:class:`PathCoefficients`), and each
constraint object turns those parameters into what a consumer needs, as in TOPP-RA's
constraint module: the OCP's rows at one check point (CasADi), the convex bound's rows or
variable bounds on the grid, and the worst ratio on the plan's fine sample grid. The solvers
only consume them.

The fine-grid ratios are evaluated from the plan's samples, which the planner computes with the
math core on the sampled motion, not from the coefficient table.

A robust plan (docs/planner.md, "Robust plans") holds several boxes at once: the table then has one
block of the 8 channels per box (:class:`ChannelBlock`: a member scene of the uncertainty set and the
squeeze it gets), each block with its own friction cones at its own μ*, and the friction re-check
covers every member of the set it was given. A plan for the scene alone is the one-block case.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dual_grasp.errors import ReachabilityError
from dual_grasp.model import grasp, kinematics
from dual_grasp.model.friction import friction_model
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import ObjectMotion, Path, rot_xyz
from dual_grasp.model.plan import PlanSamples
from dual_grasp.model.scene import Scene
from dual_grasp.model.uncertainty import Member, held_motion, member_scene
from dual_grasp.planning.memo import remembered

SIDES = ("left", "right")
# Force channels per sample: the contact forces projected on F_l and the contact torsions.
CHANNELS = ("left_Tx", "left_Ty", "left_N", "left_tN", "right_Tx", "right_Ty", "right_N", "right_tN")
_SIGN = {"left": 1.0, "right": -1.0}  # sign of f_N that pushes on the box (eqs 12a-b)


def affine_channel(fb: Any, fa: Any, fc: Any, ff: Any, b: Any, a: Any, f_p: Any) -> Any:
    """One force channel fb·ṡ² + fa·s̈ + fc + ff·f_p (eqs 23, 25 along the path): the one place it is written.

    Parameters
    ----------
    fb, fa, fc, ff : the channel's coefficients (N or N m per unit of ṡ², s̈, 1, f_p): scalars,
        (M,) columns or CasADi expressions.
    b : ṡ² (s⁻²), a : s̈ (s⁻²), f_p : squeeze (N), of matching kind.
    """
    return fb * b + fa * a + fc + ff * f_p


def affine_channels(fb: Sequence[Any], fa: Sequence[Any], fc: Sequence[Any], ff: Sequence[Any],
                    b: Any, a: Any, f_p: Any) -> list[Any]:  # fmt: skip
    """The 8·K force channels, CHANNELS order per block (:func:`affine_channel` with 8·K coefficients each)."""
    return [affine_channel(fb[i], fa[i], fc[i], ff[i], b, a, f_p) for i in range(len(fb))]


def point_channels(c: Any, sd: Any, sdd: Any, f_p: Any) -> list[Any]:
    """The 8·K channels at one point (CasADi) from its table row ``c`` (32·K + 12) and ṡ, s̈, f_p.

    ṡ² is formed per channel rather than shared: the exact derivatives then round exactly as the
    OCP's have always rounded, so a solve takes the same path (a shared node sums the adjoints
    first, which moves the Hessian by ~1e-14 and can tip a joint-limited solve to another local
    optimum).
    """
    (fb, fa, fc, ff), _ = split_table(c)
    return [affine_channel(fb[i], fa[i], fc[i], ff[i], sd**2, sdd, f_p) for i in range(fb.shape[0])]


def force_channels(forces: grasp.ContactForces) -> np.ndarray:
    """(n, 8) channel matrix in CHANNELS order from the model's contact forces (eq 11)."""
    return np.column_stack(
        [forces.f_left, forces.t_left_N[:, None], forces.f_right, forces.t_right_N[:, None]]
    )


@dataclass(frozen=True)
class Rows:
    """Constraint rows lo ≤ expr ≤ hi: a list of CasADi expressions and their (len,) bounds."""

    expr: list[Any]
    lo: np.ndarray
    hi: np.ndarray


@dataclass(frozen=True)
class ChannelBlock:
    """One box whose 8 force channels the constraints hold: its scene and the squeeze it gets.

    Attributes
    ----------
    scene : the box (the planned scene, or a member scene of its uncertainty set).
    member : that box as a member of the set, with the applied squeeze per planned newton (1 + δ).
    """

    scene: Scene
    member: Member


def member_block(scene: Scene, member: Member) -> ChannelBlock:
    """The block of one member of ``scene``'s uncertainty set."""
    return ChannelBlock(member_scene(scene, member), member)


@dataclass(frozen=True)
class PathCoefficients:
    """Constraint parameters on an s-grid (M points), for K boxes.

    channels(s, ṡ, s̈, f_p) = fb·ṡ² + fa·s̈ + fc + ff·f_p, and q̇ = dq·ṡ.

    Attributes
    ----------
    s : (M,) grid in [0, 1].
    fb, fa, fc, ff : (M, 8·K) force-channel coefficients (N, N m), K blocks of CHANNELS.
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
        return np.column_stack(affine_channels(self.fb.T, self.fa.T, self.fc.T, self.ff.T, sd**2, sdd, f_p))

    def table(self) -> np.ndarray:
        """(M, 32·K + 12) [fb, fa, fc, ff, dq] stacked, the interpolant's data (see :func:`split_table`)."""
        return np.hstack([self.fb, self.fa, self.fc, self.ff, self.dq])


def split_table(c: Any) -> tuple[Any, Any]:
    """A row of :meth:`PathCoefficients.table` (32·K + 12,) → ((fb, fa, fc, ff) of 8·K each, dq (12,))."""
    k = (c.shape[0] - 12) // 4
    return (c[0:k], c[k : 2 * k], c[2 * k : 3 * k], c[3 * k : 4 * k]), c[4 * k : 4 * k + 12]


@dataclass(frozen=True)
class FrictionCone:
    """One no-slip cone of one palm, in the channels: ‖(w_i·c_i)_i‖ ≤ σ·f_N.

    σ = +1 (left), −1 (right) makes σ·f_N > 0 mean "the palm pushes".
    """

    name: str
    side: str
    terms: tuple[tuple[int, float], ...]  # (channel index, weight)
    block: int = 0  # the channel block (box) it holds

    @property
    def normal(self) -> int:
        """Channel index of this palm's f_N."""
        return len(CHANNELS) * self.block + CHANNELS.index(f"{self.side}_N")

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


def friction_cones(scene: Scene, model: str, block: int = 0) -> list[FrictionCone]:
    """The no-slip cones (eqs 24-25, or the limit surface) of both palms for a friction model.

    ``block``: the channel block (box) of the table the cones read, for a robust plan.
    """
    weights = friction_model(model).cone_weights(scene.mu_star, scene.mu_t_star)  # (k, 3) on [f_Tx, f_Ty, t_N]
    cones = []
    for side in SIDES:
        idx = [len(CHANNELS) * block + CHANNELS.index(f"{side}_{c}") for c in ("Tx", "Ty", "tN")]
        for w in weights:
            terms = tuple((i, float(wi)) for i, wi in zip(idx, w, strict=True) if wi != 0)
            cones.append(FrictionCone(f"{side} {_cone_name(w)}", side, terms, block))
    return cones


@dataclass(frozen=True)
class Friction:
    """No slip at both palms (29g): every cone of the friction model, and a pushing f_N (eqs 12a-b).

    The weights come from the math core's friction-model registry
    (:data:`dual_grasp.model.friction.FRICTION_MODELS`). Each cone is written as the smooth row
    (Σ(w_i c_i)² − (σ f_N)²)/scale² ≤ 0 with the push row σ f_N/scale ≥ 0; ``scale`` (N) keeps the
    rows of order one.

    ``blocks`` are the boxes whose channels the cones hold (the scene's alone, or the corners of its
    uncertainty set); ``members`` (robust plans only) are the boxes of the set the re-check covers on
    the plan's samples, each with its squeeze error: the "friction" ratios are then the worst over them.
    The member scenes and the last samples' ratios of ``members`` are kept (``memo``): the re-check,
    the interior search and the plan's record of one sampled plan share one evaluation.
    """

    cones: tuple[FrictionCone, ...]
    scene: Scene
    model: str
    scale: float
    blocks: tuple[ChannelBlock, ...] = ()
    members: tuple[Member, ...] = ()
    memo: dict[Any, Any] = dataclasses.field(default_factory=dict, compare=False, repr=False)

    def _pairs(self, ch: Sequence[Any]) -> list[tuple[Any, Any]]:
        """(cone row, push row) of every cone for the 8 channel values ``ch``."""
        return [((c.tangential_sq(ch) - c.push(ch) ** 2) / self.scale**2, c.push(ch) / self.scale) for c in self.cones]

    def ocp_rows(self, ch: Sequence[Any]) -> Rows:
        """Rows at one check point: all cone rows, then all push rows."""
        pairs, nc = self._pairs(ch), len(self.cones)
        return Rows([p[0] for p in pairs] + [p[1] for p in pairs], np.r_[np.full(nc, -np.inf), np.zeros(nc)],
                    np.r_[np.zeros(nc), np.full(nc, np.inf)])  # fmt: skip

    def grid_rows(self, ch: Sequence[Any], m: int) -> Rows:
        """Rows on a grid of ``m`` points (each channel an (m,) expression): cone then push, cone by cone."""
        expr, lo, hi = [], [], []
        for cone, push in self._pairs(ch):
            expr += [cone, push]
            lo += [np.full(m, -np.inf), np.zeros(m)]
            hi += [np.zeros(m), np.full(m, np.inf)]
        return Rows(expr, np.concatenate(lo), np.concatenate(hi))

    def required_fp(self, coeffs: PathCoefficients, sd: np.ndarray, sdd: np.ndarray) -> np.ndarray:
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
        need = [(np.sqrt(c.tangential_sq(cols)) - c.push(cols)) / c.push(dfdp) for c in self.cones]
        return np.max(need, axis=0)

    def block_required_fp(self, coeffs: PathCoefficients, sd: np.ndarray, sdd: np.ndarray) -> np.ndarray:
        """(K, M) :meth:`required_fp` of each block alone."""
        out = []
        for k in range(len(self.blocks) or 1):
            part = dataclasses.replace(self, cones=tuple(c for c in self.cones if c.block == k))
            out.append(part.required_fp(coeffs, sd, sdd))
        return np.array(out)

    def recheck(self, samples: PlanSamples) -> dict[str, float]:
        """Worst friction utilisation per palm on the samples (≤ 1 satisfied), over the set's members if any."""
        if self.members:
            ratio = self.member_ratios(samples, self.members).max(axis=1)
        else:
            forces = grasp.ContactForces(
                f_left=samples.f_left, f_right=samples.f_right, t_left_N=samples.t_left_N,
                t_right_N=samples.t_right_N,
            )  # fmt: skip
            ratio = grasp.friction_ratio(forces, self.scene, self.model)
        return {f"{side} friction": float(np.max(ratio[:, j])) for j, side in enumerate(SIDES)}

    def member_ratios(self, samples: PlanSamples, members: Sequence[Member]) -> np.ndarray:
        """(n, K, 2) friction utilisation of each member box [left, right] on the samples.

        Each member is the box :func:`dual_grasp.model.uncertainty.member_scene` describes, held where
        the planned palms are (:func:`dual_grasp.model.uncertainty.held_motion`) and squeezed with
        ``member.squeeze``·f_p; it is judged with its own μ* (the scene's safety factor on its μ).
        """
        last = self.memo.get("last")
        if last is not None and last[0] is samples and last[1] == tuple(members):
            return last[2]
        boxes = self.memo.setdefault("boxes", {})
        motion = sampled_motion(samples)
        out = []
        for m in members:
            box = boxes[m] if m in boxes else boxes.setdefault(m, member_scene(self.scene, m))
            forces = grasp.contact_forces(box, held_motion(self.scene, box, motion), samples.f_p * m.squeeze)
            out.append(grasp.friction_ratio(forces, box, self.model))
        ratios = np.stack(out, axis=1)
        self.memo["last"] = (samples, tuple(members), ratios)
        return ratios


def sampled_motion(samples: PlanSamples) -> ObjectMotion:
    """The object motion of a plan's samples (eqs 17-21); jerk and ω̈, which no force needs, are NaN."""
    nan = np.full_like(samples.r, np.nan)
    return ObjectMotion(s=samples.s, r=samples.r, rd=samples.rd, rdd=samples.rdd, rddd=nan, theta=samples.theta,
                        R=rot_xyz(samples.theta), omega=samples.omega, omegad=samples.omegad, omegadd=nan)  # fmt: skip


@dataclass(frozen=True)
class JointSpeed:
    """Joint-speed limits (29e) |q_j'(s)|·ṡ ≤ q̇_max,j of both robots, with q̇ = q'(s)·ṡ (eq 30b-c).

    Attributes
    ----------
    dq : (M, 12) q'(s) on the coefficient grid (rad per unit s).
    qd_max : (12,) limits [left, right] (rad/s).
    """

    dq: np.ndarray
    qd_max: np.ndarray

    def ocp_rows(self, dq: Sequence[Any], sd: Any) -> Rows:
        """The 12 rows q_j'·ṡ/q̇_max,j ∈ [−1, 1] at one check point, for its q'(s) ``dq`` (12)."""
        n = self.qd_max.size
        return Rows([dq[i] * sd / self.qd_max[i] for i in range(n)], -np.ones(n), np.ones(n))

    def b_max(self) -> np.ndarray:
        """(M,) largest ṡ² at each grid point: q'(s)²·ṡ² ≤ q̇_max² bounds ṡ² alone, by the tightest joint."""
        with np.errstate(divide="ignore"):
            return np.min((self.qd_max / np.abs(self.dq)) ** 2, axis=1)

    def near_binding(self, margin: float) -> np.ndarray:
        """(M, 12) joints whose ṡ cap q̇_max/|q'(s)| is within ``margin`` (≥ 1) of the tightest one's."""
        ratio = np.abs(self.dq) / self.qd_max  # q̇/q̇_max per unit ṡ
        return ratio * margin >= ratio.max(axis=1, keepdims=True)

    def recheck(self, samples: PlanSamples) -> dict[str, float]:
        """Worst |q̇|/q̇_max per robot on the samples."""
        lim = {"left": self.qd_max[:6], "right": self.qd_max[6:]}
        return {f"{side} joint speed": float(np.max(np.abs(getattr(samples, f"qd_{side}")) / lim[side]))
                for side in SIDES}  # fmt: skip


@dataclass(frozen=True)
class SqueezeBounds:
    """Squeeze bounds (29f) f_p,min ≤ f_p ≤ f_p,max (N)."""

    fp_min: float
    fp_max: float

    def ocp_rows(self, f_p: Any) -> Rows:
        """The row f_p ∈ [f_p,min, f_p,max] at one check point."""
        return Rows([f_p], np.array([self.fp_min]), np.array([self.fp_max]))

    def recheck(self, samples: PlanSamples) -> dict[str, float]:
        """max f_p / f_p,max and f_p,min / min f_p on the samples."""
        f_p = samples.f_p
        return {"f_p max": float(np.max(f_p) / self.fp_max), "f_p min": float(self.fp_min / np.min(f_p))}


@dataclass(frozen=True)
class JerkBounds:
    """Jerk bounds (29h) |s⃛| ≤ u_max[0] (s⁻³), |f⃛_p| ≤ u_max[1] (N s⁻³): bounds on the controls.

    The convex bound drops them (that is what makes it a lower bound).
    """

    u_max: np.ndarray

    def limits(self, m: int, n: int) -> np.ndarray:
        """(m, N) bound on |u| of the first ``m`` jerk channels over N intervals."""
        return self.u_max[:m][:, None] * np.ones((m, n))

    def recheck(self, u: np.ndarray) -> dict[str, float]:
        """Worst |u|/u_max of both channels, for the jerks ``u`` (n, 2) active at the samples."""
        return {"s jerk": float(np.max(np.abs(u[:, 0])) / self.u_max[0]),
                "f_p jerk": float(np.max(np.abs(u[:, 1])) / self.u_max[1])}  # fmt: skip


@dataclass(frozen=True)
class PathConstraints:
    """All constraints of eq 29 on one path: friction, joint speed, squeeze and jerk bounds."""

    friction: Friction
    joint_speed: JointSpeed
    squeeze: SqueezeBounds
    jerk: JerkBounds

    def point_rows(self, c: Any, sd: Any, sdd: Any, f_p: Any) -> Rows:
        """Rows at one check point (friction, joint speed, squeeze) for its table row ``c`` (44)."""
        dq = split_table(c)[1]
        parts = [self.friction.ocp_rows(point_channels(c, sd, sdd, f_p)), self.joint_speed.ocp_rows(dq, sd),
                 self.squeeze.ocp_rows(f_p)]  # fmt: skip
        return Rows([e for p in parts for e in p.expr], np.concatenate([p.lo for p in parts]),
                    np.concatenate([p.hi for p in parts]))  # fmt: skip

    def push_rows(self) -> slice:
        """Where the push rows σ f_N/scale ≥ 0 sit in :meth:`point_rows` (after the cone rows)."""
        nc = len(self.friction.cones)
        return slice(nc, 2 * nc)

    def joint_rows(self) -> slice:
        """Where the joint-speed rows sit in :meth:`point_rows` (after the push rows)."""
        start = self.push_rows().stop
        return slice(start, start + self.joint_speed.qd_max.size)

    def squeeze_rows(self) -> slice:
        """Where the squeeze row sits in :meth:`point_rows` (after the joint-speed rows, last)."""
        start = self.joint_rows().stop
        return slice(start, start + 1)

    def recheck(self, samples: PlanSamples, u: np.ndarray) -> dict[str, float]:
        """Worst ratio of every constraint on the sample grid (≤ 1 satisfied), named for reports.

        Parameters
        ----------
        u : (n, 2) jerks [s⃛, f⃛_p] active at each sample.
        """
        return {**self.friction.recheck(samples), **self.joint_speed.recheck(samples),
                **self.squeeze.recheck(samples), **self.jerk.recheck(u)}  # fmt: skip


def path_constraints(scene: Scene, model: str, coeffs: PathCoefficients, blocks: Sequence[ChannelBlock] = (),
                     members: Sequence[Member] = ()) -> PathConstraints:  # fmt: skip
    """The constraints of eq 29 for a scene, a friction model and the path's coefficient table.

    ``blocks``: the boxes of the table (as given to :func:`path_coefficients`; none = the scene's);
    ``members``: the boxes of the set the friction re-check covers (robust plans).
    """
    if blocks:
        cones = tuple(c for k, b in enumerate(blocks) for c in friction_cones(b.scene, model, k))
    else:
        cones = tuple(friction_cones(scene, model))
    return PathConstraints(
        friction=Friction(cones, scene, model, scale=scene.fp_max, blocks=tuple(blocks), members=tuple(members)),
        joint_speed=JointSpeed(coeffs.dq, np.tile(scene.qd_max, 2)),
        squeeze=SqueezeBounds(scene.fp_min, scene.fp_max),
        jerk=JerkBounds(np.asarray(scene.u_max, dtype=float)),
    )


def arms(scene: Scene) -> dict[str, kinematics.Arm]:
    """The two UR10e models of the scene."""
    return {side: kinematics.Arm.from_setup(scene.robot(side)) for side in SIDES}


BRANCH_GAP = 0.35  # rad: track_ik's largest step; a sample this far from the table's branch is on another
MIN_MANIPULABILITY = 0.02  # track_ik's default singularity threshold, for the samples between table points
_TRACKED: dict[bytes, np.ndarray] = {}  # joint paths tracked in this process (re-plans)
_TRACKED_MAX = 16


def _tracked(arm: kinematics.Arm, palm_T: np.ndarray, home_q: np.ndarray, s: np.ndarray, side: str
             ) -> np.ndarray:  # fmt: skip
    """track_ik of ``palm_T`` (M, 4, 4) from the branch nearest ``home_q``, remembered per process.

    A re-plan tabulates the running plan's path again for a new box; the joint path depends on the
    palm poses and the robot only, so equal inputs (compared bytewise) give it back without IK.
    """
    key = b"".join(np.ascontiguousarray(a, float).tobytes() for a in (arm.base, arm.tool, home_q, palm_T, s))
    key += side.encode()
    return remembered(_TRACKED, key, lambda: kinematics.track_ik(arm, palm_T, arm.ik_nearest(palm_T[0], home_q), s,
                                                                side), _TRACKED_MAX)  # fmt: skip


def _branch_ik(arm: kinematics.Arm, palm_T: np.ndarray, ref: np.ndarray, s: np.ndarray, side: str) -> np.ndarray:
    """(n, 6) the closed-form IK solution of each pose ``palm_T`` (n, 4, 4) nearest ``ref`` (n, 6), 2π-shifted.

    Raises
    ------
    ReachabilityError
        When no solution lies within BRANCH_GAP of ``ref`` (the branch was left or ends there).
    """
    q = kinematics.nearest_solutions(arm.ik(palm_T), ref)
    gap = np.max(np.abs(q - ref), axis=1)
    bad = np.flatnonzero(~(gap <= BRANCH_GAP))
    if bad.size:
        raise ReachabilityError(side, float(s[bad[0]]), "the sampled pose is out of reach of the followed IK branch")
    return q


def joint_path(scene: Scene, path: Path, s: np.ndarray, branch: PathCoefficients | None = None
               ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Joint path and q'(s) of both robots (eq 30b-c with ṡ = 1).

    Without ``branch`` the IK branch nearest each home posture is tracked along ``s`` (the
    coefficient table, where reachability is established). With it, each s takes the closed-form
    solution nearest that table's joint path interpolated there: the same branch, the same
    solution, without tracking sample by sample (the plan's fine grid, ~4x faster).

    Returns
    -------
    q : (M, 12) [q_l, q_r] along the path on the IK branch nearest each home posture.
    dq : (M, 12) q'(s) = J(q)⁻¹ ξ'(s).
    """
    unit = path.motion(s, np.ones_like(s), np.zeros_like(s))
    qs, dqs = [], []
    for j, (side, arm) in enumerate(arms(scene).items()):
        palm = palm_motion(scene, side, unit)
        if branch is None:
            q = _tracked(arm, palm.T, scene.robot(side).home_q, s, side)
        else:
            ref = np.column_stack([np.interp(s, branch.s, branch.q[:, 6 * j + i]) for i in range(6)])
            q = _branch_ik(arm, palm.T, ref, s, side)
        jac = np.stack([arm.jacobian(qi) for qi in q])
        if branch is not None:
            near = np.abs(np.linalg.det(jac)) < MIN_MANIPULABILITY
            if near.any():
                k = int(np.argmax(near))
                raise ReachabilityError(side, float(s[k]), f"near singularity (manipulability "
                                        f"{abs(np.linalg.det(jac[k])):.4f} < {MIN_MANIPULABILITY})")  # fmt: skip
        qs.append(q)
        dqs.append(np.linalg.solve(jac, palm.twist[..., None])[..., 0])
    return np.hstack(qs), np.hstack(dqs)


def path_coefficients(scene: Scene, path: Path, s: np.ndarray, blocks: Sequence[ChannelBlock] = (),
                      branch: PathCoefficients | None = None) -> PathCoefficients:  # fmt: skip
    """Evaluate the math core at the basis points (ṡ², s̈, 1, f_p) on the grid s (M,).

    ``blocks``: the boxes whose channels to tabulate side by side (none = the scene's own), see
    :func:`force_coefficients`; ``branch``: a table whose IK branch the joint path follows
    (:func:`joint_path`).
    """
    q, dq = joint_path(scene, path, s, branch)
    return PathCoefficients(s, *force_coefficients(scene, path, s, blocks), q=q, dq=dq)


def force_coefficients(scene: Scene, path: Path, s: np.ndarray, blocks: Sequence[ChannelBlock] = ()
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """fb, fa, fc, ff (M, 8·K) of :class:`PathCoefficients` on the grid s (M,).

    Each block's box is held at the scene's palm contact points
    (:func:`dual_grasp.model.uncertainty.held_motion`) and squeezed with ``member.squeeze``·f_p.
    """
    zero, one = np.zeros_like(s), np.ones_like(s)

    def ch(sd: np.ndarray, sdd: np.ndarray, f_p: np.ndarray) -> np.ndarray:
        motion = path.motion(s, sd, sdd)
        if not blocks:
            return force_channels(grasp.contact_forces(scene, motion, f_p))
        return np.hstack([force_channels(grasp.contact_forces(b.scene, held_motion(scene, b.scene, motion),
                                                              f_p * b.member.squeeze)) for b in blocks])  # fmt: skip

    fc = ch(zero, zero, zero)
    return ch(one, zero, zero) - fc, ch(zero, one, zero) - fc, fc, ch(zero, zero, one) - fc
