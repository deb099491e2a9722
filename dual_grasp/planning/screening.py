"""Joint-speed screening: which of the 12 joint-speed rows each check point needs.

Along the path ṡ is limited by min_i q̇_max,i/|q_i'(s)|; at each s only the joint attaining
that minimum can bind, the other eleven rows are implied by it. Each check point therefore
carries only the joints that attain (within ``JOINT_MARGIN``) the minimum somewhere in an
s-window around the point's place in the guess — 1-5 rows instead of 12, which is most of the
constraint Jacobian. This changes no optimum: a dropped row that the optimum violates is found
by :func:`grow_joints` and the problem is solved again with it.

The push rows σ f_N ≥ 0 are screened out the same way, all of them. Each cone row
‖w∘c‖² ≤ (σ f_N)² holds on the cone and on its mirror image σ f_N ≤ −‖w∘c‖, which touch only
where every tangential channel vanishes, never along a path that carries the box; the push
rows only say which of the two is meant. The warm start and every optimum lie on the cone, so
the rows change no optimum; an optimum with a palm pulling (``ReducedOcp.pulls``) is solved
again with them. Without them the 201 check points of 6d1 (variable) carry 1069 rows instead
of 1471, and a fresh plan takes about a fifth less time (docs/planner.md, "Speed").
"""

from __future__ import annotations

import numpy as np

from dual_grasp.planning.constraints import JointSpeed

JOINT_MARGIN = 1.05  # a joint is kept where its ṡ limit is within 5 % of the tightest one


def screen_joints(s_grid: np.ndarray, joint_speed: JointSpeed, s_nodes: np.ndarray, point_intervals: np.ndarray
                  ) -> np.ndarray:  # fmt: skip
    """(n_points, 12) joints that can bind near each check point, for node values ``s_nodes`` (N+1,).

    A point of interval k may end up anywhere in [s_{k-1}, s_{k+2}] of the guess; a joint is
    kept if its ṡ limit q̇_max/|q'(s)| comes within ``JOINT_MARGIN`` of the tightest joint's
    at some point of the coefficient grid ``s_grid`` (M,) in that window (or next to it).

    Parameters
    ----------
    point_intervals : (n_points,) the interval of each check point.
    """
    n = s_nodes.size - 1
    near = joint_speed.near_binding(JOINT_MARGIN)  # (M, 12)
    s_nodes = np.maximum.accumulate(np.clip(s_nodes, 0.0, 1.0))
    k = np.arange(n)
    lo = np.searchsorted(s_grid, s_nodes[np.maximum(k - 1, 0)], side="right") - 2
    hi = np.searchsorted(s_grid, s_nodes[np.minimum(k + 2, n)], side="left") + 2
    cum = np.vstack([np.zeros((1, near.shape[1]), int), np.cumsum(near, axis=0)])
    lo, hi = np.clip(lo, 0, s_grid.size), np.clip(hi, 0, s_grid.size)
    per_interval = cum[np.maximum(hi, lo + 1)] - cum[lo] > 0  # (N, 12)
    return per_interval[point_intervals]


def grow_joints(joints: np.ndarray, ratios: np.ndarray, point_intervals: np.ndarray, tol: float = 1e-6
                ) -> np.ndarray | None:  # fmt: skip
    """The enlarged ``joints`` mask when screened-out rows are violated, or None.

    Parameters
    ----------
    joints : (n_points, 12) bool, the rows carried.
    ratios : (n_points, 12) q_j'·ṡ/q̇_max,j at every check point of an optimum, all joints.
    point_intervals : (n_points,) the interval of each check point.
    tol : violation that counts.
    """
    over = (np.abs(ratios) > 1 + tol) & ~joints
    if not over.any():
        return None
    # widen to the whole interval of each offending point, and to its neighbours
    grown = joints.copy()
    k = point_intervals
    for j in np.flatnonzero(over.any(axis=0)):
        bad = np.unique(k[over[:, j]])
        grown[np.isin(k, np.r_[bad - 1, bad, bad + 1]), j] = True
    return grown
