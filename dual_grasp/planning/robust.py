"""Robust plans: eq 29's no-slip conditions for every box of the scene's uncertainty set.

The constraints are imposed at the set's binding corners (:meth:`UncertaintySet.binding_corners`:
the (m_b, e_x, e_y) corners at the smallest μ and the smallest applied squeeze), one channel block
each (:class:`dual_grasp.planning.constraints.ChannelBlock`). Every no-slip condition is convex in
m_b, in the squeeze and (for a fixed COM path) in e_x and e_y separately, so those corners would
suffice, but the COM path of a member box moves with its offset (it is held where the nominal
palms are), which makes the torsion quadratic in (e_x, e_y): the planner therefore searches the
interior (:func:`search_members`) after each solve and adds the worst member found as a block when
it exceeds the corners. The re-check covers every corner, the search and a seeded sample of the set
(docs/planner.md, "Robust plans", has the derivation and the measured figures).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model import grasp
from dual_grasp.model.path import Path
from dual_grasp.model.plan import PlanSamples
from dual_grasp.model.scene import Scene
from dual_grasp.model.uncertainty import RANGES, Member, UncertaintySet, member_scene
from dual_grasp.planning.constraints import ChannelBlock, Friction, PathCoefficients, member_block

SAMPLE_SIZE = 256  # members of the seeded uniform sample the re-check covers
SAMPLE_SEED = 0
SEARCH_POINTS = 15  # e_x × e_y grid of the interior search
GAP = 1e-4  # an interior member this much worse than the corners becomes a block
MAX_ADDED = 3  # interior members added (and re-solves) at most

_DESCRIBE = {
    "mass": "the heaviest box (m_b = {mass:g} kg)",
    "mu": "the most slippery box (μ = {mu:g})",
    "e_x": "the box whose COM is farthest along x_l (e_x = {e_x:g} m)",
    "e_y": "the box whose COM is farthest along y_l (e_y = {e_y:g} m)",
    "tracking_error": "a squeeze {err:.0%} below the plan",
}


def require_set(scene: Scene) -> UncertaintySet:
    """The scene's uncertainty set; ConfigError when it has none."""
    if scene.uncertainty is None:
        raise ConfigError("uncertainty", f"{scene.source} has no uncertainty: section, which a robust plan needs; "
                                         "add one (config/scene.yaml shows the keys) or plan without --robust")
    return scene.uncertainty


def corner_blocks(scene: Scene) -> list[ChannelBlock]:
    """One channel block per binding corner of the scene's set (≤ 8)."""
    return [member_block(scene, m) for m in require_set(scene).binding_corners()]


def search_members(u: UncertaintySet) -> list[Member]:
    """The interior search: an e_x × e_y grid of the heaviest, most slippery box at the smallest squeeze.

    The corners themselves are left out (they are imposed), so a degenerate set searches nothing.
    """
    ex, ey = (np.unique(np.linspace(*r, SEARCH_POINTS)) for r in (u.e_x, u.e_y))
    return [Member(u.mass[1], float(x), float(y), u.mu[0], 1.0 - u.tracking_error)
            for x, y in itertools.product(ex, ey) if not (x in u.e_x and y in u.e_y)]  # fmt: skip


def check_members(u: UncertaintySet) -> tuple[Member, ...]:
    """Every member the re-check covers: all corners, the interior search and the seeded sample."""
    return (*u.corners(), *search_members(u), *u.sample(SAMPLE_SIZE, SAMPLE_SEED))


def quasi_static_check(scene: Scene, path: Path, model: str, coeffs: PathCoefficients, friction: Friction) -> None:
    """Refuse a set that no plan can hold: some box needs more than fp_max even moving infinitely slowly.

    A path can be run as slowly as needed, so this is the exact feasibility limit of the set:
    the least squeeze of each corner block at ṡ = s̈ = 0 along the whole path
    (:meth:`Friction.block_required_fp`). The error names the range whose far end costs most.

    Raises
    ------
    ConfigError
        ``uncertainty.<key>: <the box> needs f_p = … N > limits.fp_max … at s = …; narrow …``.
    """
    zero = np.zeros_like(coeffs.s)
    need = friction.block_required_fp(coeffs, zero, zero)  # (K, M)
    k, i = np.unravel_index(int(np.argmax(need)), need.shape)
    worst = float(need[k, i])
    if worst <= scene.fp_max:
        return
    u = require_set(scene)
    member, s = friction.blocks[k].member, float(coeffs.s[i])
    theta = path.theta(np.array([s]))[0]

    def need_of(m: Member) -> float:
        return grasp.static_fp_min(member_scene(scene, m), model, theta) / m.squeeze

    relief = {name: worst - need_of(dataclasses.replace(member, **{name: _other_end(u, name, member)}))
              for name in RANGES if len(set(getattr(u, name))) > 1}  # fmt: skip
    if u.tracking_error > 0:
        relief["tracking_error"] = worst - need_of(dataclasses.replace(member, squeeze=1.0))
    name = max(relief, key=relief.get) if relief else "mass"
    what = _DESCRIBE[name].format(**member.to_dict(), err=u.tracking_error)
    raise ConfigError(f"uncertainty.{name}", f"{what} needs f_p = {worst:.1f} N > limits.fp_max {scene.fp_max:g} N "
                      f"at s = {s:.2f} even at rest (worst box: m_b = {member.mass:g} kg, e_x = {member.e_x:g} m, "
                      f"e_y = {member.e_y:g} m, mu = {member.mu:g}, squeeze {member.squeeze - 1:+.0%}); narrow the "
                      "range or raise limits.fp_max")


def _other_end(u: UncertaintySet, name: str, m: Member) -> float:
    lo, hi = getattr(u, name)
    return hi if getattr(m, name) == lo else lo


def worst_members(friction: Friction, samples: PlanSamples) -> tuple[np.ndarray, tuple[Member, ...]]:
    """(K,) worst friction ratio of each re-checked member on the samples, and the members."""
    members = friction.members
    return friction.member_ratios(samples, members).max(axis=(0, 2)), members


def interior_to_add(friction: Friction, samples: PlanSamples) -> Member | None:
    """The worst member that is not a block, if it exceeds the blocks (and 1) by more than GAP; else None."""
    ratio, members = worst_members(friction, samples)
    imposed = {b.member for b in friction.blocks}
    is_block = np.array([m in imposed for m in members])
    j = int(np.argmax(np.where(is_block, -np.inf, ratio)))
    limit = max(1.0, float(ratio[is_block].max()) if is_block.any() else 1.0)
    return members[j] if ratio[j] > limit + GAP else None


def robust_record(u: UncertaintySet, friction: Friction, samples: PlanSamples) -> dict:
    """``extras["robust_check"]`` of plan.json: what was imposed and checked, and the worst member."""
    ratio, members = worst_members(friction, samples)
    j = int(np.argmax(ratio))
    n_corners, n_search = len(u.corners()), len(search_members(u))
    return {
        "imposed": [b.member.to_dict() for b in friction.blocks],
        "corners": n_corners, "searched": n_search, "sampled": SAMPLE_SIZE, "sample_seed": SAMPLE_SEED,
        "worst_ratio": float(ratio[j]), "worst_member": members[j].to_dict(),
        "worst_corner_ratio": float(ratio[:n_corners].max()),
        "worst_interior_ratio": float(ratio[n_corners:].max()) if len(members) > n_corners else None,
    }  # fmt: skip
