"""The uncertainty set of a scene: the boxes a robust plan must hold (the ``uncertainty:`` section).

The set is a box in (m_b, e_x, e_y, μ) times a relative squeeze-tracking error ε: every box of one
SKU has a mass in [m_lo, m_hi] (its inertia Θ_B scales with the mass, Θ_B·m/m_b), a centre of mass
anywhere in the offset ranges and a palm-box friction coefficient in [μ_lo, μ_hi]; the controllers
apply f_p·(1 + δ) for the planned f_p, |δ| ≤ ε. Each member is judged with the scene's own safety
factor: μ* = safety_factor·μ (docs/planner.md, "Robust plans").

The palms follow the plan made for the nominal scene, so a member box whose COM sits elsewhere is
held at the same contact points: its COM moves along r(s) + R(s)·d with d = R_bl·[e_x0 − e_x,
e_y0 − e_y, 0] in F_b (:func:`com_shift`, :func:`held_motion`). A simulator that places a member box
must put its COM there too.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

from dual_grasp.model.grasp import cross
from dual_grasp.model.path import ObjectMotion

if TYPE_CHECKING:
    from dual_grasp.model.scene import Scene

RANGES = ("mass", "e_x", "e_y", "mu")  # the uncertain scene parameters, in Member order


@dataclasses.dataclass(frozen=True)
class Member:
    """One box of the set and the squeeze it gets.

    Attributes
    ----------
    mass : kg; e_x, e_y : m, COM offsets along x_l, y_l (eq 16); mu : 1, friction coefficient.
    squeeze : 1 + δ, the applied squeeze per newton of planned f_p.
    """

    mass: float
    e_x: float
    e_y: float
    mu: float
    squeeze: float = 1.0

    def to_dict(self) -> dict[str, float]:
        """Plain floats, for plan.json and reports."""
        return {k: float(v) for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class UncertaintySet:
    """The box set of a scene: closed ranges (lo, hi) of m_b (kg), e_x, e_y (m), μ (1), and ε (1).

    A range with lo = hi is a known value; ranges the YAML leaves out are the scene's value.
    """

    mass: tuple[float, float]
    e_x: tuple[float, float]
    e_y: tuple[float, float]
    mu: tuple[float, float]
    tracking_error: float = 0.0

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Name → (lo, hi), in :data:`RANGES` order."""
        return {k: getattr(self, k) for k in RANGES}

    def corners(self) -> list[Member]:
        """Every vertex of the set: all (lo, hi) combinations of the four ranges and of δ = ±ε (≤ 32, unique)."""
        axes = [sorted(set(r)) for r in self.ranges().values()] + [sorted({1.0 - self.tracking_error,
                                                                         1.0 + self.tracking_error})]
        return [Member(*v) for v in itertools.product(*axes)]

    def binding_corners(self) -> list[Member]:
        """The vertices the planner imposes: the (e_x, e_y) corners of the heaviest, most slippery box at the
        smallest applied squeeze (≤ 4).

        With the palms pushing (f_N > 0) a cone ‖w(μ)∘x‖ ≤ f_N has w ∝ 1/μ, so it is tightest at the
        smallest μ; the squeeze adds to f_N only, so it is tightest at the smallest applied squeeze; and
        every other term of the contact forces is proportional to m_b (Θ_B scales with it), so a cone
        reads m_b·c ≤ f_p(1 + δ) with c independent of m_b: tightest at the largest mass.
        """
        return [m for m in self.corners()
                if m.mass == self.mass[1] and m.mu == self.mu[0] and m.squeeze == 1.0 - self.tracking_error]

    def sample(self, n: int, seed: int = 0) -> list[Member]:
        """``n`` members drawn uniformly from the set (ranges and δ), reproducibly from ``seed``."""
        rng = np.random.default_rng(seed)
        lo = np.array([r[0] for r in self.ranges().values()] + [1.0 - self.tracking_error])
        hi = np.array([r[1] for r in self.ranges().values()] + [1.0 + self.tracking_error])
        return [Member(*map(float, v)) for v in lo + (hi - lo) * rng.random((n, lo.size))]

    def to_dict(self) -> dict[str, Any]:
        """The set as plan.json records it (``extras.robust.set``)."""
        return {**{k: list(v) for k, v in self.ranges().items()}, "tracking_error": self.tracking_error}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> UncertaintySet:
        """Inverse of :meth:`to_dict` (no validation: the scene loader validates user input)."""
        return cls(**{k: tuple(d[k]) for k in RANGES}, tracking_error=float(d["tracking_error"]))


def member_scene(scene: Scene, member: Member) -> Scene:
    """The scene of one member box: its mass (inertia scaled with it), COM offsets and μ; no uncertainty.

    The squeeze error is not a scene property; it acts on f_p where the member is checked.
    """
    return scene.with_overrides(mass=member.mass, inertia=scene.inertia * (member.mass / scene.mass),
                                e_x=member.e_x, e_y=member.e_y, mu=member.mu, uncertainty=None)  # fmt: skip


def nominal_member(scene: Scene) -> Member:
    """The scene's own box as a member (δ = 0)."""
    return Member(scene.mass, scene.e_x, scene.e_y, scene.mu)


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
