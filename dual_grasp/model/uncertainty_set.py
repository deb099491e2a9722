"""The uncertainty set as data: ranges of m_b, e_x, e_y, μ and a squeeze-tracking error, and its members.

What the scene's ``uncertainty:`` section parses into (:mod:`dual_grasp.model.scene`); it needs no
scene, so the scene can hold one. The boxes of a scene's set, and how a member box is held by the
nominal plan's palms, are in :mod:`dual_grasp.model.uncertainty`.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np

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
