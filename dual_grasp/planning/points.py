"""The OCP's check points: where the path constraints are imposed, and their rows.

Check points are the N+1 nodes, then ``interior`` points per interval, interval by interval,
so the fine-grid re-check also holds between nodes. Every point's rows come from
:class:`dual_grasp.planning.constraints.PathConstraints` through one B-spline interpolant of
the coefficient table in s; a point depends on the decision variables only through its place
(s, ṡ, s̈, f_p).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from dual_grasp.planning.constraints import PathCoefficients, PathConstraints
from dual_grasp.planning.variables import FpMode


def clamp(s: ca.SX) -> ca.SX:
    """s limited to the table's [0, 1] (IPOPT may probe just outside)."""
    return ca.fmin(ca.fmax(s, 0), 1)


def point_intervals(n: int, interior: int) -> np.ndarray:
    """(n_points,) the interval of each check point: nodes 0..N (N in the last interval), then the interiors."""
    return np.r_[np.minimum(np.arange(n + 1), n - 1), np.repeat(np.arange(n), interior)]


class CheckPoints:
    """Rows of every check point, and which of them the NLP keeps.

    Parameters
    ----------
    coeffs, constraints : the path's coefficient table and its constraints.
    n, interior : N intervals and the check points inside each.
    joints : (n_points, 12) bool, the joint-speed rows each point carries (the others are dropped).
    push : whether the points carry the push rows (:mod:`dual_grasp.planning.screening`).
    squeeze : whether the points carry the squeeze row; not for a constant f_p, whose bounds are
        those of its one variable (the rows would be copies of them).
    """

    def __init__(self, coeffs: PathCoefficients, constraints: PathConstraints, n: int, interior: int,
                 joints: np.ndarray, push: bool = True, squeeze: bool = True) -> None:  # fmt: skip
        self.n, self.interior = n, interior
        self.n_points = (n + 1) + n * interior
        table = coeffs.table()
        self.width = table.shape[1]  # coefficients per s
        self.interp = ca.interpolant("coef", "bspline", [coeffs.s], table.ravel(order="C"))
        c, s, sd, sdd, fp = ca.SX.sym("c", self.width), *(ca.SX.sym(v) for v in ("s", "sd", "sdd", "fp"))
        rows = constraints.point_rows(c, sd, sdd, fp)
        self.lo, self.hi = rows.lo, rows.hi
        self.per_point = len(rows.expr)
        # the same rows for a given coefficient vector c (width,) instead of s
        self.rows = ca.Function("rows", [c, sd, sdd, fp], [ca.vertcat(*rows.expr)])
        self.point = ca.Function("point", [s, sd, sdd, fp], [self.rows(self.interp(clamp(s)), sd, sdd, fp)])
        self.joint_rows, self.push_rows = constraints.joint_rows(), constraints.push_rows()
        self.joints, self.push = joints, push
        keep = np.ones((self.per_point, self.n_points), bool)  # rows × points
        keep[self.joint_rows] = joints.T
        keep[self.push_rows] = push
        keep[constraints.squeeze_rows()] = squeeze
        self.keep = keep.ravel(order="F")

    @property
    def n_kept(self) -> int:
        """Rows the NLP carries over all points."""
        return int(self.keep.sum())

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the kept rows, point by point."""
        return np.tile(self.lo, self.n_points)[self.keep], np.tile(self.hi, self.n_points)[self.keep]

    def intervals(self) -> np.ndarray:
        """(n_points,) the interval each check point belongs to (:func:`point_intervals`)."""
        return point_intervals(self.n, self.interior)

    def per_interval(self, v: ca.MX) -> ca.MX:
        """Point columns (size, n_points) → (size·(ni+1), N): node k, then interval k's interior points."""
        n, ni = self.n, self.interior
        return ca.vertcat(v[:, :n], ca.reshape(v[:, n + 1 :], v.shape[0] * ni, n))

    def interval_places(self, mode: FpMode) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, list[ca.SX]]:
        """x_k, u_k, h_k, [f_p], z_k and the places (s, ṡ, s̈, f_p) of interval k's check points."""
        ni = self.interior
        xs, us, hs, fps = ca.SX.sym("x", mode.nx), ca.SX.sym("u", mode.m), ca.SX.sym("h"), ca.SX.sym("fp", mode.n_const)
        states = [xs] + [mode.step(xs, us, hs * j / (ni + 1)) for j in range(1, ni + 1)]
        places = [ca.vertcat(*mode.place(x, fps)) for x in states]
        return xs, us, hs, fps, ca.vertcat(hs, xs, us, fps), places

    def table_taylor(self, order: int) -> ca.Function:
        """s → (44, order+1): the coefficient table and its first ``order`` derivatives in s."""
        s = ca.SX.sym("s")
        cols = [self.interp(s)]
        for _ in range(order):
            cols.append(ca.jacobian(cols[-1], s))
        return ca.Function(f"coef_taylor{order}", [s], [ca.horzcat(*cols)])

    def derivatives(self, order: int) -> tuple[ca.Function, ca.Sparsity]:
        """Derivatives of the point rows in p = (s, ṡ, s̈, f_p), without differentiating the interpolant.

        The table enters as its Taylor model of the given order in δ = s − s_0 about the point's
        own s_0, then δ = 0: the spline's exact value, slope (and curvature). Returns, for
        order 1, p → nonzeros of ∂rows/∂p (rows × 4, with its sparsity); for order 2,
        (p, λ) → [vec ∇²(λ·rows) (16), ∇(λ·rows) (4)].
        """
        q, c, p4 = ca.SX.sym("q", 4), ca.SX.sym("c", self.width, order + 1), ca.SX.sym("p", 4)
        coef = sum(c[:, i] * q[0] ** i / math.factorial(i) for i in range(order + 1))
        rows_q = self.rows(coef, q[1], q[2], q[3])
        at = ca.vertcat(0, p4[1:], ca.vec(self.table_taylor(order)(clamp(p4[0]))))
        inside = ca.diag(ca.vertcat(ca.logic_and(p4[0] > 0, p4[0] < 1), 1, 1, 1))  # the clamp's slope
        sym = ca.vertcat(q, ca.vec(c))
        if order == 1:
            jac = ca.substitute(ca.jacobian(rows_q, q), sym, at) @ inside
            return ca.Function("point_jac", [p4], [ca.vertcat(*jac.nonzeros())]), jac.sparsity()
        lam = ca.SX.sym("lam", self.per_point)
        hess, grad = (ca.substitute(e, sym, at) for e in ca.hessian(ca.dot(lam, rows_q), q))
        out = [ca.vec(inside @ hess @ inside), inside @ grad]
        return ca.Function("point_hess", [p4, lam], out), ca.Sparsity.dense(4, 4)
