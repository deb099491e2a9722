"""Exact constraint Jacobian and Lagrangian Hessian of the reduced OCP from per-interval blocks.

Every term of the Lagrangian depends on z_k = (h_k, x_k, u_k[, f_p]) only, and a check point
sees z_k only through its place (s, ṡ, s̈, f_p); so the Hessian is block-diagonal and both it
and the constraint Jacobian are 4-variable point derivatives (compiled kernels called at every
point, the coefficient table entering through its Taylor model about the point's s) pushed
through the exact steps by the chain rule — 0.39 and 0.37 ms per call on 6d1 at N = 40 (1.0 and
0.65 ms with the kernels mapped in CasADi's virtual machine) instead of 4.5 and 2.3 ms for
CasADi's generic MX derivatives of the same graph.

Row layout of g (shared with :class:`dual_grasp.planning.ocp.ReducedOcp`): the 3m·N shooting
gaps x_{k+1} − step(z_k), the kept check-point rows point by point, the N − 1 duration ties
h_{k+1}·c_k − h_k·c_{k+1} of the first-stage grid shape c.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from dual_grasp.planning.memo import remembered
from dual_grasp.planning.points import CheckPoints
from dual_grasp.planning.variables import DecisionVector

IntervalCost = Callable[[Any, Any, Any, Any], Any]  # (h, x, u, constant f_p) → cost of each interval
_KERNELS: dict[tuple, Any] = {}  # per-interval derivative kernels built in this process, by structure
KERNEL_MEMORY = 16


def _kernel(key: tuple, build: Callable[[], Any]) -> Any:
    """``build()``, once per process for each ``key``: the interval kernels depend on the f_p mode,
    the interior points, the point Jacobian's sparsity and the cost weights only, not on the path."""
    return remembered(_KERNELS, key, build, KERNEL_MEMORY)


def constraint_jacobian(points: CheckPoints, dv: DecisionVector, places: ca.Function, w: ca.MX, g: ca.MX,
                        shape: np.ndarray) -> ca.Function:  # fmt: skip
    """(g, ∂g/∂w) from point Jacobians in p = (s, ṡ, s̈, f_p) and the chain rule per interval.

    Gap rows x_{k+1} − step(z_k) get +I and −∂step/∂z_k, the check-point rows of interval k
    J_p·∂p/∂z_k (node k: a selection of x_k), the duration ties h_{k+1}·c_k − h_k·c_{k+1} their
    constants from the grid ``shape`` c (N,). ``places`` maps w to the (4, n_points) places of
    all check points.
    """
    mode, n, ni, rows = dv.mode, dv.n, points.interior, points.per_point
    nx, m, n_w, n_g = mode.nx, mode.m, w.numel(), g.numel()
    n_gap = nx * n
    z_index, end_index = dv.z_index(), dv.end_index()
    sp_p = points.kernels.jac_sparsity
    nnz_p = sp_p.nnz()

    def kernel() -> tuple[ca.Function, list[tuple[list[int], list[int]]]]:
        xs, us, hs, _, z, block_places = points.interval_places(mode)
        j_in = ca.SX.sym("j_pts", nnz_p * (ni + 1))
        parts = [-ca.jacobian(mode.step(xs, us, hs), z)]
        parts += [ca.mtimes(ca.SX(sp_p, j_in[nnz_p * j : nnz_p * (j + 1)]), ca.jacobian(p, z))
                  for j, p in enumerate(block_places)]  # fmt: skip
        out = ca.vertcat(*(e for b in parts for e in b.nonzeros()))
        return ca.Function("jac_interval", [z, j_in], [out]), [b.sparsity().get_triplet() for b in parts]

    block, part_triplets = _kernel(("jac", mode.name, ni, sp_p.serialize()), kernel)

    # (row, col) of each value of [+I of the gaps, blocks (interval-major), last node, ties]
    sel = np.full(points.keep.size, -1)
    sel[points.keep] = n_gap + np.arange(points.n_kept)
    pt_row = sel.reshape(points.n_points, rows)  # g row of (point, row); −1 where screened out
    k = np.arange(n)
    rr = [(nx * k[None] + np.arange(nx)[:, None]).ravel(order="F")]
    cc = [(dv.ix + nx * (k[None] + 1) + np.arange(nx)[:, None]).ravel(order="F")]
    blk_r, blk_c = [], []
    for j, triplet in enumerate(part_triplets):
        r_b, c_b = (np.array(v) for v in triplet)
        if j == 0:
            blk_r.append(nx * k[None] + r_b[:, None])
        else:  # place j − 1: the node (point k), then interior point k·ni + j − 2
            pts = k if j == 1 else n + 1 + ni * k + (j - 2)
            blk_r.append(pt_row[pts[None], r_b[:, None]])
        blk_c.append(z_index[c_b])
    rr.append(np.vstack(blk_r).ravel(order="F"))
    cc.append(np.vstack(blk_c).ravel(order="F"))
    r_p, c_p = (np.array(v) for v in sp_p.get_triplet())
    # place of (s, ṡ, s̈, f_p) of node N in end_index: its state rows, or the constant f_p after them
    end_col = np.array([0, m, 2 * m, mode.fp_slot])
    rr.append(pt_row[n, r_p])
    cc.append(end_index[end_col[c_p]])
    tie = n_gap + points.n_kept + np.arange(n - 1)
    rr += [tie, tie]
    cc += [np.arange(1, n), np.arange(n - 1)]
    rr, cc = np.concatenate(rr), np.concatenate(cc)

    j_all = points.jacobians_at(places(w))
    vals = ca.vertcat(ca.DM.ones(nx * n), ca.vec(block.map(n)(dv.block_inputs(w), points.per_interval(j_all))),
                      j_all[:, n], ca.DM(shape[:-1]), -ca.DM(shape[1:]))  # fmt: skip
    kept = np.flatnonzero(rr >= 0)  # values of screened-out rows are dropped
    kept = kept[np.argsort(cc[kept] * n_g + rr[kept])]  # CasADi nonzeros are column-major
    sp = ca.Sparsity.triplet(n_g, n_w, rr[kept].tolist(), cc[kept].tolist())
    assert sp.nnz() == kept.size, "each Jacobian entry comes from one term"
    jac = ca.MX(sp, vals[kept.tolist()])
    return ca.Function("nlp_jac_g", [w, ca.MX.sym("p", 0)], [g, jac], ["x", "p"], ["g", "jac_g_x"])


def lagrangian_hessian(points: CheckPoints, dv: DecisionVector, places: ca.Function, cost: IntervalCost, n_g: int
                       ) -> ca.Function:  # fmt: skip
    """Exact Hessian of the Lagrangian (upper triangle) from per-interval blocks.

    Every term of the Lagrangian — the cost, the gaps x_{k+1} − step(z_k) and the check
    points of interval k — depends on z_k = (h_k, x_k, u_k[, f_p]) alone (the duration
    ties are linear), and node N on (x_N[, f_p]); the blocks only share the constant f_p.
    A check point sees z_k only through its place p(z_k), a polynomial, so by the chain
    rule a block is Σ_j [J_jᵀ H_j J_j + Σ_i g_ji ∇²p_ji] plus cost and gap terms, with the
    4×4 point Hessians H_j and gradients g_j of λ_j·rows(p) mapped over all points.
    """
    mode, n, ni, rows = dv.mode, dv.n, points.interior, points.per_point
    nx, n_w = mode.nx, dv.size
    n_gap = nx * n
    z_index, end_index = dv.z_index(), dv.end_index()

    def kernels() -> tuple[ca.Function, ca.Function, tuple[list[int], list[int]], tuple[list[int], list[int]]]:
        xs, us, hs, fps, z, block_places = points.interval_places(mode)
        sigma, lam_gap = ca.SX.sym("sigma"), ca.SX.sym("lam_gap", nx)
        h_in, g_in = ca.SX.sym("h_pts", 16 * (ni + 1)), ca.SX.sym("g_pts", 4 * (ni + 1))

        def chain(z: ca.SX, places_z: list[ca.SX], h_pts: ca.SX, g_pts: ca.SX) -> ca.SX:
            out = ca.SX(z.numel(), z.numel())
            for j, pj in enumerate(places_z):
                jac = ca.jacobian(pj, z)
                out += ca.mtimes([jac.T, ca.reshape(h_pts[16 * j : 16 * j + 16], 4, 4), jac])
                out += ca.hessian(ca.dot(g_pts[4 * j : 4 * j + 4], pj), z)[0]
            return out

        own = sigma * cost(hs, xs, us, fps) - ca.dot(lam_gap, mode.step(xs, us, hs))
        blk = ca.triu(ca.hessian(own, z)[0] + chain(z, block_places, h_in, g_in))
        block = ca.Function("hess_interval", [z, sigma, lam_gap, h_in, g_in], [ca.vertcat(*blk.nonzeros())])
        z_end, h_end, g_end = ca.vertcat(xs, fps), ca.SX.sym("h_end", 16), ca.SX.sym("g_end", 4)
        end = ca.triu(chain(z_end, block_places[:1], h_end, g_end))
        last = ca.Function("hess_node", [z_end, h_end, g_end], [ca.vertcat(*end.nonzeros())])
        return block, last, blk.sparsity().get_triplet(), end.sparsity().get_triplet()

    # the cost's weights tell the kernels apart: its value at a fixed pseudo-random z (as bound._solver does)
    probe = np.random.default_rng(1).uniform(0.5, 1.5, 1 + nx + mode.m + mode.n_const)
    split = np.cumsum([1, nx, mode.m])
    weights = float(cost(*(ca.DM(v) for v in np.split(probe, split))))
    block, last, (r_k, c_k), (r_e, c_e) = _kernel(("hess", mode.name, ni, weights), kernels)
    rows_g = np.r_[z_index[r_k].ravel(order="F"), end_index[r_e]]
    cols_g = np.r_[z_index[c_k].ravel(order="F"), end_index[c_e]]
    # CasADi nonzeros are column-major: number the distinct (row, col) pairs in that order
    key = cols_g * n_w + rows_g
    uniq, slot = np.unique(key, return_inverse=True)
    sp = ca.Sparsity.triplet(n_w, n_w, (uniq % n_w).tolist(), (uniq // n_w).tolist())
    gather = ca.DM(ca.Sparsity.triplet(uniq.size, key.size, slot.tolist(), list(range(key.size))), 1.0)
    # the check-point multipliers, scattered back to (rows, points) with zeros where screened out
    n_sel = points.n_kept
    scatter = ca.DM(ca.Sparsity.triplet(points.keep.size, n_sel, np.flatnonzero(points.keep).tolist(),
                                        list(range(n_sel))), 1.0)  # fmt: skip

    w, lam_f, lam_g = ca.MX.sym("w", n_w), ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
    lam_p = ca.reshape(ca.mtimes(scatter, lam_g[n_gap : n_gap + n_sel]), rows, points.n_points)
    h_all, g_all = points.hessians_at(places(w), lam_p)
    vals = block.map(n)(dv.block_inputs(w), lam_f, ca.reshape(lam_g[:n_gap], nx, n),
                        points.per_interval(h_all), points.per_interval(g_all))  # fmt: skip
    x_end = w[end_index.tolist()]
    hess = ca.MX(sp, ca.mtimes(gather, ca.vertcat(ca.vec(vals), last(x_end, h_all[:, n], g_all[:, n]))))
    return ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"],
                       ["hess"])  # fmt: skip
