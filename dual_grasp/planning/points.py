"""The OCP's check points: where the path constraints are imposed, and their rows.

Check points are the N+1 nodes, then ``interior`` points per interval, interval by interval,
so the fine-grid re-check also holds between nodes. Every point's rows come from
:class:`dual_grasp.planning.constraints.PathConstraints` through one B-spline interpolant of
the coefficient table in s; a point depends on the decision variables only through its place
(s, ṡ, s̈, f_p).

The point kernels (rows, their Jacobian and Hessian in the place) take the spline's coefficients as inputs,
so they depend on the scene's constraints and the table's grid only, not on the path: they are built once
per process for each such structure and compiled once per machine (:mod:`dual_grasp.planning.compiled`).
The NLP's functions call them point by point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import make_interp_spline

from dual_grasp.planning.compiled import compiled, enabled
from dual_grasp.planning.constraints import PathCoefficients, PathConstraints
from dual_grasp.planning.memo import remembered
from dual_grasp.planning.variables import FpMode

_KERNELS: dict[tuple, PointKernels] = {}  # point kernels built in this process, by structure
KERNEL_MEMORY = 16


def clamp(s: ca.SX) -> ca.SX:
    """s limited to the table's [0, 1] (IPOPT may probe just outside)."""
    return ca.fmin(ca.fmax(s, 0), 1)


def point_intervals(n: int, interior: int) -> np.ndarray:
    """(n_points,) the interval of each check point: nodes 0..N (N in the last interval), then the interiors."""
    return np.r_[np.minimum(np.arange(n + 1), n - 1), np.repeat(np.arange(n), interior)]


@dataclass(frozen=True)
class TableSpline:
    """The coefficient table as a cubic not-a-knot B-spline in s, and the B-splines of its first two derivatives.

    Attributes
    ----------
    knots : per derivative order 0, 1, 2: the knot vector (degree 3, 2, 1).
    coefs : per order, (n_c·width,) the control points, row-major (CasADi's ``bspline`` layout).
    width : table columns.
    """

    knots: tuple[tuple[float, ...], ...]
    coefs: tuple[np.ndarray, ...]
    width: int

    def taylor(self, s: Any, coefs: Sequence[Any], order: int) -> Any:
        """(width, order+1) the table and its first ``order`` derivatives in s at ``s`` (MX), from ``coefs``."""
        return ca.horzcat(*(ca.bspline(s, coefs[i], [list(self.knots[i])], [3 - i], self.width, {})
                            for i in range(order + 1)))  # fmt: skip


def table_spline(s: np.ndarray, table: np.ndarray) -> TableSpline:
    """The not-a-knot cubic interpolant of ``table`` (M, width) on the grid ``s`` (M,), as CasADi's ``bspline``
    interpolant builds it (the same knots; coefficients equal to ~1e-14), with its derivatives."""
    spl = make_interp_spline(s, table, k=3)
    knots, coefs = [], []
    for order in range(3):
        d = spl.derivative(order) if order else spl
        n_c = len(d.t) - d.k - 1
        knots.append(tuple(float(v) for v in d.t))
        coefs.append(np.ascontiguousarray(d.c[:n_c]).ravel(order="C"))
    return TableSpline(tuple(knots), tuple(coefs), table.shape[1])


@dataclass(frozen=True)
class PointKernels:
    """One check point's rows and their derivatives in p = (s, ṡ, s̈, f_p), the spline's coefficients as inputs.

    rows : (p, C0) → rows (per_point,).
    jac : (p, C0, C1) → nonzeros of ∂rows/∂p, with sparsity ``jac_sparsity`` (per_point × 4).
    hess : (p, λ, C0, C1, C2) → [vec ∇²(λ·rows) (16), ∇(λ·rows) (4)].
    """

    rows: ca.Function
    jac: ca.Function
    hess: ca.Function
    jac_sparsity: ca.Sparsity
    _over: dict[tuple[str, int], ca.Function] = field(default_factory=dict, compare=False, repr=False)

    def over(self, kind: str, n_points: int) -> ca.Function:
        """Kernel ``kind`` ("rows", "jac", "hess") at ``n_points`` points: its inputs and outputs with a column per
        point, the spline's coefficients shared. Built once per size (a re-plan has fewer points).

        One call per point inside, not ``kernel.map``: a map repeats its shared inputs, the spline's ~10⁴
        coefficients, for every point.
        """
        if (kind, n_points) not in self._over:
            kernel = getattr(self, kind)
            n_cols = 2 if kind == "hess" else 1  # the place (and the multipliers) per point
            cols = [ca.MX.sym(kernel.name_in(i), kernel.size1_in(i), n_points) for i in range(n_cols)]
            coefs = [ca.MX.sym(kernel.name_in(i), kernel.sparsity_in(i)) for i in range(n_cols, kernel.n_in())]
            split = [ca.horzsplit(c) for c in cols]
            calls = [kernel(*(sp[j] for sp in split), *coefs) for j in range(n_points)]
            calls = [c if isinstance(c, (list, tuple)) else [c] for c in calls]
            outs = [ca.horzcat(*(c[i] for c in calls)) for i in range(kernel.n_out())]
            self._over[kind, n_points] = ca.Function(f"{kernel.name()}_{n_points}", cols + coefs, outs)
        return self._over[kind, n_points]


def _point_kernels(rows: ca.Function, spline: TableSpline, per_point: int) -> PointKernels:
    """Build the kernels of ``rows`` (c, ṡ, s̈, f_p) → rows for the table's spline.

    The derivatives do not differentiate the spline: the table enters as its Taylor model in δ = s − s_0 about
    the point's own s_0, then δ = 0 (the spline's exact value, slope and curvature), and the clamp's slope
    zeroes the s-derivatives outside [0, 1].
    """
    width = spline.width
    p4, lam = ca.SX.sym("p", 4), ca.SX.sym("lam", per_point)
    p_mx, lam_mx = ca.MX.sym("p", 4), ca.MX.sym("lam", per_point)
    c_mx = [ca.MX.sym(f"C{i}", v.size) for i, v in enumerate(spline.coefs)]
    inside = ca.diag(ca.vertcat(ca.logic_and(p4[0] > 0, p4[0] < 1), 1, 1, 1))
    c_row = spline.taylor(clamp(p_mx[0]), c_mx, 0)
    row_fn = ca.Function("point_rows", [p_mx, c_mx[0]], [rows(c_row, p_mx[1], p_mx[2], p_mx[3])])

    def taylor_model(order: int) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
        """rows at q = (δ, ṡ, s̈, f_p) of the table's Taylor model c (width, order+1); what to substitute."""
        q, c = ca.SX.sym("q", 4), ca.SX.sym("c", width, order + 1)
        coef = sum(c[:, i] * q[0] ** i / math.factorial(i) for i in range(order + 1))
        tay = ca.SX.sym("taylor", width * (order + 1))
        return rows(coef, q[1], q[2], q[3]), q, ca.vertcat(q, ca.vec(c)), ca.vertcat(0, p4[1:], tay), tay

    rows_q, q, sym, at, tay1 = taylor_model(1)
    jac = ca.substitute(ca.jacobian(rows_q, q), sym, at) @ inside
    jac_sx = ca.Function("point_jac_sx", [p4, tay1], [ca.vertcat(*jac.nonzeros())])
    rows_q, q, sym, at, tay2 = taylor_model(2)
    hess, grad = (ca.substitute(e, sym, at) for e in ca.hessian(ca.dot(lam, rows_q), q))
    hess_sx = ca.Function("point_hess_sx", [p4, tay2, lam], [ca.vec(inside @ hess @ inside), inside @ grad])
    s_c = clamp(p_mx[0])
    jac_fn = ca.Function("point_jac", [p_mx, *c_mx[:2]], [jac_sx(p_mx, ca.vec(spline.taylor(s_c, c_mx, 1)))])
    hess_fn = ca.Function("point_hess", [p_mx, lam_mx, *c_mx],
                          hess_sx(p_mx, ca.vec(spline.taylor(s_c, c_mx, 2)), lam_mx))  # fmt: skip
    return PointKernels(compiled(row_fn), compiled(jac_fn), compiled(hess_fn), jac.sparsity())


class CheckPoints:
    """Rows of every check point, and which of them the NLP keeps.

    Parameters
    ----------
    coeffs, constraints : the path's coefficient table and its constraints.
    n, interior : N intervals and the check points inside each.
    joints : (n_points, 12) bool, the joint-speed rows each point carries (the others are dropped).
    push : whether the points carry the push rows (:mod:`dual_grasp.planning.screening`).
    squeeze : whether the interior points carry the squeeze row; not for a constant f_p, whose bounds are
        those of its one variable (the rows would be copies of them). The nodes never do: a node's f_p is a
        state with those bounds (or the constant).
    """

    def __init__(self, coeffs: PathCoefficients, constraints: PathConstraints, n: int, interior: int,
                 joints: np.ndarray, push: bool = True, squeeze: bool = True) -> None:  # fmt: skip
        self.n, self.interior = n, interior
        self.n_points = (n + 1) + n * interior
        table = coeffs.table()
        self.width = table.shape[1]  # coefficients per s
        c, sd, sdd, fp = ca.SX.sym("c", self.width), *(ca.SX.sym(v) for v in ("sd", "sdd", "fp"))
        rows = constraints.point_rows(c, sd, sdd, fp)
        self.lo, self.hi = rows.lo, rows.hi
        self.per_point = len(rows.expr)
        # the rows for a given coefficient vector c (width,) instead of s
        self.rows = ca.Function("rows", [c, sd, sdd, fp], [ca.vertcat(*rows.expr)])
        self.spline = table_spline(coeffs.s, table)
        self.kernels = remembered(_KERNELS, self._structure(), lambda: _point_kernels(self.rows, self.spline,
                                                                                      self.per_point), KERNEL_MEMORY)
        self.joint_rows, self.push_rows = constraints.joint_rows(), constraints.push_rows()
        self.joints, self.push = joints, push
        keep = np.ones((self.per_point, self.n_points), bool)  # rows × points
        keep[self.joint_rows] = joints.T
        keep[self.push_rows] = push
        keep[constraints.squeeze_rows()] = squeeze
        keep[constraints.squeeze_rows(), : n + 1] = False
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

    def _structure(self) -> tuple:
        """What the point kernels depend on: the rows' constants (their value at a fixed pseudo-random probe, as
        the bound's solver tells problems apart), the spline's knots and whether they are compiled; not the path."""
        probe = np.random.default_rng(3).uniform(0.5, 1.5, self.width + 3)
        value = np.asarray(self.rows(probe[: self.width], *probe[self.width :])).ravel()
        return (self.width, self.per_point, self.rows.n_instructions(), value.tobytes(), self.spline.knots,
                enabled())

    def _each(self, kind: str, *columns: ca.MX) -> list[ca.MX]:
        """Kernel ``kind`` at every check point for the per-point ``columns`` (k, n_points): its outputs."""
        f = self.kernels.over(kind, self.n_points)
        n_cols = len(columns)
        coefs = [ca.DM(v) for v in self.spline.coefs[: f.n_in() - n_cols]]
        out = f(*columns, *coefs)
        return list(out) if isinstance(out, (list, tuple)) else [out]

    def rows_at(self, places: ca.MX) -> ca.MX:
        """(per_point, n_points) the rows of every check point at its place (4, n_points): s, ṡ, s̈, f_p."""
        return self._each("rows", places)[0]

    def jacobians_at(self, places: ca.MX) -> ca.MX:
        """(nnz, n_points) nonzeros of ∂rows/∂p at every check point (sparsity ``kernels.jac_sparsity``)."""
        return self._each("jac", places)[0]

    def hessians_at(self, places: ca.MX, lam: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(16, n_points) vec ∇²(λ·rows) and (4, n_points) ∇(λ·rows) in p at every check point, for the point
        multipliers ``lam`` (per_point, n_points)."""
        h, g = self._each("hess", places, lam)
        return h, g
