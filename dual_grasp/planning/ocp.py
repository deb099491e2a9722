"""The force- and time-optimal control problem (eq 29) by multiple shooting, CasADi + IPOPT.

State x = [σ, σ̇, σ̈] with σ = [s, f_p] (eqs 26-28), control u = σ⃛ (eq 27), free t_e, cost
∫(1 + k1 f_p + k2 uᵀu) dt (eq 29a). Three choices make it small without changing the problem:

* The joint coordinates of eq 28 are not carried as states. Along a fixed path q_j(t) is a
  function of s(t) alone — the analytic IK branch of the home posture — and eq 30b-c with
  q(0) from that branch has exactly that solution, so q̇_j = q_j'(s)·ṡ. The joint-speed
  limits (29e) become |q_j'(s)|·ṡ ≤ q̇_max and q(t) is recovered exactly for the plan.
* Eq 30a is integrated in closed form (constant jerk ⇒ cubic σ), so shooting gaps are exact
  polynomials, no Runge-Kutta.
* The N interval durations are decision variables (t_e is their sum), bounded to a band
  around t_e/N. The control class is the paper's — piecewise-constant jerk on N pieces —
  but the switching times are free, so bang-bang jerk arcs are resolved without refining
  the grid; the uniform grid is a special case, so the optimum can only improve.

All no-slip conditions (29g) come from :mod:`dual_grasp.planning.constraints` through one
B-spline interpolant of the coefficient table in s. Constraints are imposed at the nodes
and at interior points of every interval, so the fine-grid re-check holds between nodes.

Two choices make each IPOPT iteration cheap, again without changing the problem:

* Joint-speed screening. Along the path ṡ is limited by min_i q̇_max,i/|q_i'(s)|; at each s
  only the joint attaining that minimum can bind, the other eleven rows are implied by it.
  Each check point carries only the joints that attain (within 5 %) the minimum somewhere in
  an s-window around the point's place in the guess — 1-5 rows instead of 12, which is most
  of the constraint Jacobian. A dropped row that the optimum violates is detected and the
  problem re-solved with it (:meth:`ReducedOcp.missing_joints`).
* Exact derivatives assembled from per-interval blocks. Every term of the Lagrangian depends
  on z_k = (h_k, x_k, u_k[, f_p]) only, and a check point sees z_k only through its place
  (s, ṡ, s̈, f_p); so the Hessian is block-diagonal and both it and the constraint Jacobian are
  4-variable point derivatives (mapped over all points, the coefficient table entering through
  its Taylor model about the point's s) pushed through the exact steps by the chain rule —
  1.0 and 0.65 ms per call at N = 40 instead of 4.5 and 2.3 ms for CasADi's generic MX
  derivatives of the same graph.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from dual_grasp.planning.constraints import FrictionCone, PathCoefficients
from dual_grasp.planning.trajectory import JerkProfile


@dataclass(frozen=True)
class OcpSetup:
    """Problem data of eq 29 that is not path geometry.

    Attributes
    ----------
    mode : 'constant' (one f_p for the whole motion) or 'variable' (f_p(t)).
    intervals : number N of shooting intervals.
    k1, k2 : cost weights of eq 29a.
    fp_min, fp_max : bounds of eq 29f (N).
    u_max : (2,) jerk bounds of eq 29h [s⁻³, N s⁻³].
    qd_max : (6,) joint-speed limits of eq 29e (rad/s), the same for both robots.
    interior : constraint check points inside each interval (besides the nodes).
    step_band : (lo, hi) bounds of each interval duration, per refinement pass, relative to its
        value at the start of the pass.
    stretch_cap : (lo, hi) bounds of each duration relative to the uniform grid over all passes.
    max_iter, tol : IPOPT settings.
    """

    mode: str
    intervals: int
    k1: float
    k2: float
    fp_min: float
    fp_max: float
    u_max: np.ndarray
    qd_max: np.ndarray
    interior: int = 2
    step_band: tuple[float, float] = (0.5, 2.0)
    stretch_cap: tuple[float, float] = (1 / 3, 3.0)
    max_iter: int = 1000
    tol: float = 1e-8

    @property
    def m(self) -> int:
        """Number of jerk-controlled channels: s only (constant f_p) or s and f_p."""
        return 1 if self.mode == "constant" else 2


@dataclass(frozen=True)
class OcpGuess:
    """Primal guess on the uniform grid: t_e, node states (N+1, 3m), controls (N, m), constant f_p."""

    t_e: float
    x: np.ndarray
    u: np.ndarray
    f_p: float


@dataclass(frozen=True)
class OcpResult:
    """Raw optimum: the jerk profile of [s, f_p] and the solver's report."""

    profile: JerkProfile
    objective: float
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    raw: dict[str, np.ndarray] = field(default_factory=dict)  # IPOPT's x, lam_x, lam_g; the rows kept


def _clamp(s: ca.SX) -> ca.SX:
    """s limited to the table's [0, 1] (IPOPT may probe just outside)."""
    return ca.fmin(ca.fmax(s, 0), 1)


def _step(x: ca.SX, u: ca.SX, h: ca.SX, m: int) -> ca.SX:
    """Closed-form constant-jerk step of eq 30a for x = [σ; σ̇; σ̈] (3m,)."""
    p, v, a = x[0:m], x[m : 2 * m], x[2 * m : 3 * m]
    return ca.vertcat(p + v * h + a * h**2 / 2 + u * h**3 / 6, v + a * h + u * h**2 / 2, a + u * h)


JOINT_MARGIN = 1.05  # a joint is kept where its ṡ limit is within 5 % of the tightest one


def _interval_cost(h: Any, x: Any, u: Any, fp_c: Any, setup: OcpSetup) -> Any:
    """Eq 29a over each interval: (1, N) for h (1, N), x (3m, N), u (m, N); fp_c the constant f_p."""
    if setup.m == 2:
        fp, fpd, fpdd, jf = x[1, :], x[3, :], x[5, :], u[1, :]
        force = h * fp + h**2 / 2 * fpd + h**3 / 6 * fpdd + h**4 / 24 * jf  # ∫ f_p dt, exact
    else:
        force = h * fp_c
    return h + setup.k1 * force + setup.k2 * h * ca.sum1(u**2)


class ReducedOcp:
    """Eq 29 on one path, built once; solve on the uniform grid, then refine the durations.

    Decision vector w = [h (N), x (3m × N+1), u (m × N), f_p (constant mode)] with the
    interval durations h and t_e = Σh. The uniform grid ties neighbours by h_{k+1} = h_k;
    the refinement drops those rows and bounds each h_k to ``step_band`` × its uniform value.
    Every row and column of the constraint Jacobian stays sparse (a shared t_e variable or a
    Σh row would be dense and multiply the cost of each derivative evaluation).

    Check points are the N+1 nodes, then ``interior`` points per interval, interval by interval.
    ``joints`` ((n_points, 12) bool) says which joint-speed rows each point carries; None
    screens them from ``s_nodes`` ((N+1,) s at the nodes of the guess), or keeps all 12.
    """

    def __init__(self, coeffs: PathCoefficients, cones: list[FrictionCone], setup: OcpSetup,
                 s_nodes: np.ndarray | None = None, joints: np.ndarray | None = None) -> None:  # fmt: skip
        t0 = time.perf_counter()
        self.setup = setup
        self.coeffs = coeffs
        self.cones = cones
        n, m, ni = setup.intervals, setup.m, setup.interior
        nx = 3 * m
        table = coeffs.table()
        self._width = table.shape[1]  # coefficients per s
        self._interp = ca.interpolant("coef", "bspline", [coeffs.s], table.ravel(order="C"))
        point = self._point_function(cones, self._width)
        self.n_points = (n + 1) + n * ni
        if joints is None:
            joints = np.ones((self.n_points, 12), bool) if s_nodes is None else self.screen_joints(s_nodes)
        self.joints = joints
        self._joint_rows = slice(2 * len(cones), 2 * len(cones) + 12)  # in the rows of _point_function
        keep = np.ones((point.size1_out(0), self.n_points), bool)  # rows × points, as g_pts below
        keep[self._joint_rows] = joints.T
        self._keep = keep.ravel(order="F")

        # One SX kernel per interval (exact step + interior points), mapped over the horizon in
        # an MX graph: CasADi then differentiates the kernels once instead of N unrolled copies,
        # which makes building ~10x faster at the same solve speed.
        xs, us, hs = ca.SX.sym("x", nx), ca.SX.sym("u", m), ca.SX.sym("h")
        inner = [_step(xs, us, hs * j / (ni + 1), m) for j in range(1, ni + 1)]
        kernel = ca.Function("interval", [xs, us, hs], [_step(xs, us, hs, m), ca.horzcat(*inner)])

        self._ix = n
        self._iu = self._ix + nx * (n + 1)
        n_w = self._iu + m * n + (1 if m == 1 else 0)
        w = ca.MX.sym("w", n_w)
        h = w[:n].T  # (1, N) interval durations
        x = ca.reshape(w[self._ix : self._iu], nx, n + 1)
        u = ca.reshape(w[self._iu : self._iu + m * n], m, n)
        x_next, x_inner = kernel.map(n)(x[:, :-1], u, h)
        pts = ca.horzcat(x, x_inner)
        fp_row = pts[1, :] if m == 2 else ca.repmat(w[-1], 1, pts.shape[1])
        places = ca.vertcat(pts[0, :], pts[m, :], pts[2 * m, :], fp_row)  # (4, n_points): s, ṡ, s̈, f_p
        self._places = ca.Function("places", [w], [places])
        g_pts = point.map(pts.shape[1])(places[0, :], places[1, :], places[2, :], places[3, :])
        self._point_rows = ca.Function("point_rows", [w], [g_pts])
        cost = ca.sum2(_interval_cost(h, x[:, :-1], u, w[-1], setup))
        g = ca.vertcat(ca.vec(x[:, 1:] - x_next), ca.vec(g_pts)[np.flatnonzero(self._keep).tolist()],
                       (h[1:] - h[:-1]).T)  # fmt: skip
        self._n_gap = nx * n
        # w-index of z_k = (h_k, x_k, u_k[, f_p]) per interval (nz, N), and of (x_N[, f_p])
        fp_idx = [np.full((1, n), n_w - 1)] if m == 1 else []
        self._z_index = np.vstack([np.arange(n)[None], self._ix + nx * np.arange(n)[None] + np.arange(nx)[:, None],
                                   self._iu + m * np.arange(n)[None] + np.arange(m)[:, None], *fp_idx])  # fmt: skip
        self._end_index = np.r_[self._ix + nx * n + np.arange(nx), [n_w - 1] if m == 1 else []].astype(int)
        self._lbg, self._ubg = self._constraint_bounds(cones, point.size1_out(0))
        self._lbw, self._ubw = self._variable_bounds()
        nlp = {"x": w, "f": cost, "g": g}
        base = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.max_iter": setup.max_iter,
                "ipopt.tol": setup.tol, "ipopt.linear_solver": "mumps",
                "hess_lag": self._hessian(point.size1_out(0), n_w, g.size1()),
                "jac_g": self._jacobian(point.size1_out(0), w, g)}  # fmt: skip
        self._solver = ca.nlpsol("ocp", "ipopt", nlp, {**base, "ipopt.mu_strategy": "adaptive"})
        # Refinement starts at a KKT point of the uniform grid: keep it, with its multipliers.
        warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-3, "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_strategy": "monotone"}  # fmt: skip
        self._refiner = ca.nlpsol("ocp_refine", "ipopt", nlp, {**base, **warm})
        self.build_time_s = time.perf_counter() - t0

    # --- joint-speed screening ------------------------------------------------------------
    def point_intervals(self) -> np.ndarray:
        """(n_points,) the interval each check point belongs to (node N to the last one)."""
        n, ni = self.setup.intervals, self.setup.interior
        return np.r_[np.minimum(np.arange(n + 1), n - 1), np.repeat(np.arange(n), ni)]

    def screen_joints(self, s_nodes: np.ndarray) -> np.ndarray:
        """(n_points, 12) joints that can bind near each check point, for node values ``s_nodes`` (N+1,).

        A point of interval k may end up anywhere in [s_{k-1}, s_{k+2}] of the guess; a joint is
        kept if its ṡ limit q̇_max/|q'(s)| comes within ``JOINT_MARGIN`` of the tightest joint's
        at some grid point of that window (or next to it).
        """
        c, n = self.coeffs, self.setup.intervals
        ratio = np.abs(c.dq) / np.tile(self.setup.qd_max, 2)  # (M, 12) q̇/q̇_max per unit ṡ
        near = ratio * JOINT_MARGIN >= ratio.max(axis=1, keepdims=True)
        s_nodes = np.maximum.accumulate(np.clip(s_nodes, 0.0, 1.0))
        k = np.arange(n)
        lo = np.searchsorted(c.s, s_nodes[np.maximum(k - 1, 0)], side="right") - 2
        hi = np.searchsorted(c.s, s_nodes[np.minimum(k + 2, n)], side="left") + 2
        cum = np.vstack([np.zeros((1, 12), int), np.cumsum(near, axis=0)])
        lo, hi = np.clip(lo, 0, c.s.size), np.clip(hi, 0, c.s.size)
        per_interval = cum[np.maximum(hi, lo + 1)] - cum[lo] > 0  # (N, 12)
        return per_interval[self.point_intervals()]

    def with_joints(self, joints: np.ndarray) -> ReducedOcp:
        """The same problem with the joint-speed rows ``joints`` ((n_points, 12) bool)."""
        return ReducedOcp(self.coeffs, self.cones, self.setup, joints=joints)

    def missing_joints(self, res: OcpResult, tol: float = 1e-6) -> np.ndarray | None:
        """Screened-out joint rows the optimum ``res`` violates: the enlarged ``joints`` mask, or None."""
        rows = np.asarray(self._point_rows(res.raw["x"]))  # (rows, n_points)
        over = (np.abs(rows[self._joint_rows]).T > 1 + tol) & ~self.joints
        if not over.any():
            return None
        # widen to the whole interval of each offending point, and to its neighbours
        grown = self.joints.copy()
        k = self.point_intervals()
        for j in np.flatnonzero(over.any(axis=0)):
            bad = np.unique(k[over[:, j]])
            grown[np.isin(k, np.r_[bad - 1, bad, bad + 1]), j] = True
        return grown

    # --- construction helpers -------------------------------------------------------------
    def _table_taylor(self, order: int) -> ca.Function:
        """s → (44, order+1): the coefficient table and its first ``order`` derivatives in s."""
        s = ca.SX.sym("s")
        cols = [self._interp(s)]
        for _ in range(order):
            cols.append(ca.jacobian(cols[-1], s))
        return ca.Function(f"coef_taylor{order}", [s], [ca.horzcat(*cols)])

    def _point_derivatives(self, rows: int, order: int) -> tuple[ca.Function, ca.Sparsity]:
        """Derivatives of the point rows in p = (s, ṡ, s̈, f_p), without differentiating the interpolant.

        The table enters as its Taylor model of the given order in δ = s − s_0 about the point's
        own s_0, then δ = 0: the spline's exact value, slope (and curvature). Returns, for
        order 1, p → nonzeros of ∂rows/∂p (rows × 4, with its sparsity); for order 2,
        (p, λ) → [vec ∇²(λ·rows) (16), ∇(λ·rows) (4)].
        """
        width = self._width
        q, c, p4 = ca.SX.sym("q", 4), ca.SX.sym("c", width, order + 1), ca.SX.sym("p", 4)
        coef = sum(c[:, i] * q[0] ** i / math.factorial(i) for i in range(order + 1))
        rows_q = self._rows(coef, q[1], q[2], q[3])
        at = ca.vertcat(0, p4[1:], ca.vec(self._table_taylor(order)(_clamp(p4[0]))))
        inside = ca.diag(ca.vertcat(ca.logic_and(p4[0] > 0, p4[0] < 1), 1, 1, 1))  # the clamp's slope
        sym = ca.vertcat(q, ca.vec(c))
        if order == 1:
            jac = ca.substitute(ca.jacobian(rows_q, q), sym, at) @ inside
            return ca.Function("point_jac", [p4], [ca.vertcat(*jac.nonzeros())]), jac.sparsity()
        lam = ca.SX.sym("lam", rows)
        hess, grad = (ca.substitute(e, sym, at) for e in ca.hessian(ca.dot(lam, rows_q), q))
        out = [ca.vec(inside @ hess @ inside), inside @ grad]
        return ca.Function("point_hess", [p4, lam], out), ca.Sparsity.dense(4, 4)

    def _block_symbols(self) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, list[ca.SX]]:
        """x_k, u_k, h_k, [f_p], z_k and the places (s, ṡ, s̈, f_p) of interval k's check points."""
        m, ni = self.setup.m, self.setup.interior
        xs, us, hs, fps = ca.SX.sym("x", 3 * m), ca.SX.sym("u", m), ca.SX.sym("h"), ca.SX.sym("fp", 2 - m)
        states = [xs] + [_step(xs, us, hs * j / (ni + 1), m) for j in range(1, ni + 1)]
        places = [ca.vertcat(x[0], x[m], x[2 * m], x[1] if m == 2 else fps[0]) for x in states]
        return xs, us, hs, fps, ca.vertcat(hs, xs, us, fps), places

    def _block_inputs(self, w: ca.MX) -> ca.MX:
        """(nz, N) the z_k of every interval, from the decision vector."""
        n, m = self.setup.intervals, self.setup.m
        fp = ca.repmat(w[-1], 1, n) if m == 1 else ca.MX(0, n)
        x = ca.reshape(w[self._ix : self._iu], 3 * m, n + 1)
        return ca.vertcat(w[:n].T, x[:, :-1], ca.reshape(w[self._iu : self._iu + m * n], m, n), fp)

    def _per_interval(self, v: ca.MX) -> ca.MX:
        """Point columns (size, n_points) → (size·(ni+1), N): node k, then interval k's interior points."""
        n, ni = self.setup.intervals, self.setup.interior
        return ca.vertcat(v[:, :n], ca.reshape(v[:, n + 1 :], v.shape[0] * ni, n))

    def _jacobian(self, rows: int, w: ca.MX, g: ca.MX) -> ca.Function:
        """(g, ∂g/∂w) from point Jacobians in p = (s, ṡ, s̈, f_p) and the chain rule per interval.

        Gap rows x_{k+1} − step(z_k) get +I and −∂step/∂z_k, the check-point rows of interval k
        J_p·∂p/∂z_k (node k: a selection of x_k), the duration ties ±1.
        """
        n, m, ni = self.setup.intervals, self.setup.m, self.setup.interior
        nx, n_w, n_g = 3 * m, w.numel(), g.numel()
        point_jac, sp_p = self._point_derivatives(rows, 1)
        nnz_p = sp_p.nnz()
        xs, us, hs, _, z, places = self._block_symbols()
        j_in = ca.SX.sym("j_pts", nnz_p * (ni + 1))
        parts = [-ca.jacobian(_step(xs, us, hs, m), z)]
        parts += [ca.mtimes(ca.SX(sp_p, j_in[nnz_p * j : nnz_p * (j + 1)]), ca.jacobian(p, z))
                  for j, p in enumerate(places)]  # fmt: skip
        block = ca.Function("jac_interval", [z, j_in], [ca.vertcat(*(e for b in parts for e in b.nonzeros()))])

        # (row, col) of each value of [+I of the gaps, blocks (interval-major), last node, ties]
        sel = np.full(self._keep.size, -1)
        sel[self._keep] = self._n_gap + np.arange(int(self._keep.sum()))
        pt_row = sel.reshape(self.n_points, rows)  # g row of (point, row); −1 where screened out
        k = np.arange(n)
        rr = [(nx * k[None] + np.arange(nx)[:, None]).ravel(order="F")]
        cc = [(self._ix + nx * (k[None] + 1) + np.arange(nx)[:, None]).ravel(order="F")]
        blk_r, blk_c = [], []
        for j, b in enumerate(parts):
            r_b, c_b = (np.array(v) for v in b.sparsity().get_triplet())
            if j == 0:
                blk_r.append(nx * k[None] + r_b[:, None])
            else:  # place j − 1: the node (point k), then interior point k·ni + j − 2
                points = k if j == 1 else n + 1 + ni * k + (j - 2)
                blk_r.append(pt_row[points[None], r_b[:, None]])
            blk_c.append(self._z_index[c_b])
        rr.append(np.vstack(blk_r).ravel(order="F"))
        cc.append(np.vstack(blk_c).ravel(order="F"))
        r_p, c_p = (np.array(v) for v in sp_p.get_triplet())
        end_col = np.array([0, m, 2 * m, 1 if m == 2 else nx])  # place of x_N [, f_p] in _end_index
        rr.append(pt_row[n, r_p])
        cc.append(self._end_index[end_col[c_p]])
        tie = self._n_gap + int(self._keep.sum()) + np.arange(n - 1)
        rr += [tie, tie]
        cc += [np.arange(1, n), np.arange(n - 1)]
        rr, cc = np.concatenate(rr), np.concatenate(cc)

        j_all = point_jac.map(self.n_points)(self._places(w))
        vals = ca.vertcat(ca.DM.ones(nx * n), ca.vec(block.map(n)(self._block_inputs(w), self._per_interval(j_all))),
                          j_all[:, n], ca.DM.ones(n - 1), -ca.DM.ones(n - 1))  # fmt: skip
        kept = np.flatnonzero(rr >= 0)  # values of screened-out rows are dropped
        kept = kept[np.argsort(cc[kept] * n_g + rr[kept])]  # CasADi nonzeros are column-major
        sp = ca.Sparsity.triplet(n_g, n_w, rr[kept].tolist(), cc[kept].tolist())
        assert sp.nnz() == kept.size, "each Jacobian entry comes from one term"
        jac = ca.MX(sp, vals[kept.tolist()])
        return ca.Function("nlp_jac_g", [w, ca.MX.sym("p", 0)], [g, jac], ["x", "p"], ["g", "jac_g_x"])

    def _hessian(self, rows: int, n_w: int, n_g: int) -> ca.Function:
        """Exact Hessian of the Lagrangian (upper triangle) from per-interval blocks.

        Every term of the Lagrangian — the cost, the gaps x_{k+1} − step(z_k) and the check
        points of interval k — depends on z_k = (h_k, x_k, u_k[, f_p]) alone (the duration
        ties are linear), and node N on (x_N[, f_p]); the blocks only share the constant f_p.
        A check point sees z_k only through its place p(z_k), a polynomial, so by the chain
        rule a block is Σ_j [J_jᵀ H_j J_j + Σ_i g_ji ∇²p_ji] plus cost and gap terms, with the
        4×4 point Hessians H_j and gradients g_j of λ_j·rows(p) mapped over all points.
        """
        st = self.setup
        n, m, ni = st.intervals, st.m, st.interior
        nx = 3 * m
        point_hess, _ = self._point_derivatives(rows, 2)
        xs, us, hs, fps, z, places = self._block_symbols()
        sigma, lam_gap = ca.SX.sym("sigma"), ca.SX.sym("lam_gap", nx)
        h_in, g_in = ca.SX.sym("h_pts", 16 * (ni + 1)), ca.SX.sym("g_pts", 4 * (ni + 1))

        def chain(z: ca.SX, places: list[ca.SX], h_pts: ca.SX, g_pts: ca.SX) -> ca.SX:
            out = ca.SX(z.numel(), z.numel())
            for j, pj in enumerate(places):
                jac = ca.jacobian(pj, z)
                out += ca.mtimes([jac.T, ca.reshape(h_pts[16 * j : 16 * j + 16], 4, 4), jac])
                out += ca.hessian(ca.dot(g_pts[4 * j : 4 * j + 4], pj), z)[0]
            return out

        own = sigma * _interval_cost(hs, xs, us, fps[0] if m == 1 else None, st) - ca.dot(lam_gap, _step(xs, us, hs, m))
        blk = ca.triu(ca.hessian(own, z)[0] + chain(z, places, h_in, g_in))
        block = ca.Function("hess_interval", [z, sigma, lam_gap, h_in, g_in], [ca.vertcat(*blk.nonzeros())])
        z_end, h_end, g_end = ca.vertcat(xs, fps), ca.SX.sym("h_end", 16), ca.SX.sym("g_end", 4)
        end = ca.triu(chain(z_end, places[:1], h_end, g_end))
        last = ca.Function("hess_node", [z_end, h_end, g_end], [ca.vertcat(*end.nonzeros())])

        r_k, c_k = blk.sparsity().get_triplet()
        r_e, c_e = end.sparsity().get_triplet()
        rows_g = np.r_[self._z_index[r_k].ravel(order="F"), self._end_index[r_e]]
        cols_g = np.r_[self._z_index[c_k].ravel(order="F"), self._end_index[c_e]]
        # CasADi nonzeros are column-major: number the distinct (row, col) pairs in that order
        key = cols_g * n_w + rows_g
        uniq, slot = np.unique(key, return_inverse=True)
        sp = ca.Sparsity.triplet(n_w, n_w, (uniq % n_w).tolist(), (uniq // n_w).tolist())
        gather = ca.DM(ca.Sparsity.triplet(uniq.size, key.size, slot.tolist(), list(range(key.size))), 1.0)
        # the check-point multipliers, scattered back to (rows, points) with zeros where screened out
        n_sel = int(self._keep.sum())
        scatter = ca.DM(ca.Sparsity.triplet(self._keep.size, n_sel, np.flatnonzero(self._keep).tolist(),
                                            list(range(n_sel))), 1.0)  # fmt: skip

        w, lam_f, lam_g = ca.MX.sym("w", n_w), ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
        lam_p = ca.reshape(ca.mtimes(scatter, lam_g[self._n_gap : self._n_gap + n_sel]), rows, self.n_points)
        h_all, g_all = point_hess.map(self.n_points)(self._places(w), lam_p)
        vals = block.map(n)(self._block_inputs(w), lam_f, ca.reshape(lam_g[: self._n_gap], nx, n),
                            self._per_interval(h_all), self._per_interval(g_all))  # fmt: skip
        x_end = w[self._end_index.tolist()]
        hess = ca.MX(sp, ca.mtimes(gather, ca.vertcat(ca.vec(vals), last(x_end, h_all[:, n], g_all[:, n]))))
        return ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"],
                           ["hess"])  # fmt: skip

    def _point_function(self, cones: list[FrictionCone], width: int) -> ca.Function:
        """Constraint values at one point (s, ṡ, s̈, f_p): cones, pushes, joint speeds, f_p.

        Also sets ``_rows``, the same rows for a given coefficient vector c (width,) instead of s.
        """
        c, s, sd, sdd, fp = ca.SX.sym("c", width), *(ca.SX.sym(n) for n in ("s", "sd", "sdd", "fp"))
        fb, fa, fc, ff, dq = c[0:8], c[8:16], c[16:24], c[24:32], c[32:44]
        ch = [fb[i] * sd**2 + fa[i] * sdd + fc[i] + ff[i] * fp for i in range(8)]
        scale = self.setup.fp_max
        g = [(cone.tangential_sq(ch) - cone.push(ch) ** 2) / scale**2 for cone in cones]
        g += [cone.push(ch) / scale for cone in cones]
        qd_max = np.tile(self.setup.qd_max, 2)
        g += [dq[i] * sd / qd_max[i] for i in range(12)]
        g += [fp]
        self._rows = ca.Function("rows", [c, sd, sdd, fp], [ca.vertcat(*g)])
        return ca.Function("point", [s, sd, sdd, fp], [self._rows(self._interp(_clamp(s)), sd, sdd, fp)])

    def _constraint_bounds(self, cones: list[FrictionCone], per_point: int) -> tuple[np.ndarray, np.ndarray]:
        nc = len(cones)
        lo = np.r_[np.full(nc, -np.inf), np.zeros(nc), -np.ones(12), self.setup.fp_min]
        hi = np.r_[np.zeros(nc), np.full(nc, np.inf), np.ones(12), self.setup.fp_max]
        assert lo.size == per_point
        n_tie = self.setup.intervals - 1  # h_{k+1} - h_k = 0 on the uniform grid
        lbg = np.r_[np.zeros(self._n_gap), np.tile(lo, self.n_points)[self._keep], np.zeros(n_tie)]
        ubg = np.r_[np.zeros(self._n_gap), np.tile(hi, self.n_points)[self._keep], np.zeros(n_tie)]
        return lbg, ubg

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        st = self.setup
        n, m = st.intervals, st.m
        nx = 3 * m
        lx = np.full((nx, n + 1), -np.inf)
        ux = np.full((nx, n + 1), np.inf)
        lx[0], ux[0] = 0.0, 1.0  # s ∈ [0, 1]
        lx[m] = 0.0  # ṡ ≥ 0: the path is followed forwards
        if m == 2:
            lx[1], ux[1] = st.fp_min, st.fp_max
        # Boundary conditions (29c-d): s = 0 → 1, rest at both ends, f_p free but steady.
        for k, s_end in ((0, 0.0), (n, 1.0)):
            lx[0, k] = ux[0, k] = s_end
            for row in range(m, nx):
                lx[row, k] = ux[row, k] = 0.0
        umax = st.u_max[:m][:, None] * np.ones((m, n))
        lo = [np.full(n, 1e-3), lx.ravel(order="F"), (-umax).ravel(order="F")]
        hi = [np.full(n, 120.0 / n), ux.ravel(order="F"), umax.ravel(order="F")]
        if m == 1:
            lo.append(np.array([st.fp_min]))
            hi.append(np.array([st.fp_max]))
        return np.concatenate(lo), np.concatenate(hi)

    # --- solving --------------------------------------------------------------------------
    def pack(self, guess: OcpGuess) -> np.ndarray:
        """Decision vector from a guess (clipped into the uniform-grid bounds)."""
        m = self.setup.m
        n = self.setup.intervals
        parts = [np.full(n, guess.t_e / n), guess.x[:, : 3 * m].T.ravel(order="F"), guess.u[:, :m].T.ravel(order="F")]
        parts += [[guess.f_p]] if m == 1 else []
        return np.clip(np.concatenate(parts), self._lbw, self._ubw)

    def solve(self, guess: OcpGuess, progress: Callable[[str], None] | None = None) -> OcpResult:
        """IPOPT on the uniform grid from ``guess``; failure is a normal result."""
        sol, wall = self._run(self._solver, self.pack(guess), self._lbw, self._ubw, self._lbg, self._ubg)
        return self._result(sol, self._solver.stats(), wall, "uniform grid", progress)

    def refine(self, start: OcpResult, uniform: OcpResult, progress: Callable[[str], None] | None = None) -> OcpResult:
        """Free the interval durations, from the optimum ``start`` (the uniform one or a refined one).

        Each duration may move within ``step_band`` × its value in ``start``, and never beyond
        ``stretch_cap`` × its uniform value, so the interior checks stay dense enough.
        """
        st = self.setup
        n = st.intervals
        h_start, h_uni = start.raw["x"][:n], uniform.raw["x"][:n]
        lbw, ubw = self._lbw.copy(), self._ubw.copy()
        lbw[:n] = np.maximum(st.step_band[0] * h_start, st.stretch_cap[0] * h_uni)
        ubw[:n] = np.minimum(st.step_band[1] * h_start, st.stretch_cap[1] * h_uni)
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        lbg[-(n - 1) :], ubg[-(n - 1) :] = -np.inf, np.inf  # untie the durations
        duals = {"lam_x": start.raw["lam_x"], "lam_g": self._row_duals(start.raw)}
        duals["lam_g"][-(n - 1) :] = 0.0  # the untied rows no longer act
        sol, wall = self._run(self._refiner, start.raw["x"], lbw, ubw, lbg, ubg, duals)
        return self._result(sol, self._refiner.stats(), wall, "free switching times", progress)

    def _row_duals(self, raw: dict[str, np.ndarray]) -> np.ndarray:
        """Constraint multipliers of a result laid out for this problem's rows (added rows get 0).

        A result of the same problem with fewer joint-speed rows (before :meth:`with_joints`)
        keeps its multipliers on the rows both have.
        """
        lam, keep = raw["lam_g"], raw["keep"]
        if np.array_equal(keep, self._keep):
            return lam.copy()
        points = np.zeros(self._keep.size)
        points[keep] = lam[self._n_gap : self._n_gap + int(keep.sum())]
        n_tie = self.setup.intervals - 1
        return np.r_[lam[: self._n_gap], points[self._keep], lam[lam.size - n_tie :]]

    def _run(self, solver: ca.Function, x0: np.ndarray, lbw: np.ndarray, ubw: np.ndarray, lbg: np.ndarray,
             ubg: np.ndarray, duals: dict[str, np.ndarray] | None = None) -> tuple[dict, float]:  # fmt: skip
        t0 = time.perf_counter()
        args = {"x0": x0, "lbx": lbw, "ubx": ubw, "lbg": lbg, "ubg": ubg}
        if duals:
            args.update(lam_x0=duals["lam_x"], lam_g0=duals["lam_g"])
        sol = solver(**args)
        return sol, time.perf_counter() - t0

    def _result(self, sol: dict, stats: dict, wall: float, what: str,
                progress: Callable[[str], None] | None) -> OcpResult:  # fmt: skip
        w = np.asarray(sol["x"]).ravel()
        st = self.setup
        n, m = st.intervals, st.m
        nx = 3 * m
        durations = w[:n]
        x = w[self._ix : self._iu].reshape((nx, n + 1), order="F")
        u = w[self._iu : self._iu + m * n].reshape((m, n), order="F")
        if m == 1:
            x0 = np.array([[0.0, w[-1]], [0.0, 0.0], [0.0, 0.0]])
            u2 = np.column_stack([u[0], np.zeros(n)])
        else:
            x0 = x[:, 0].reshape(3, 2)
            u2 = u.T
        if progress:
            progress(f"IPOPT ({what}): {stats['return_status']} after {stats['iter_count']} iterations in {wall:.2f} s")
        return OcpResult(
            profile=JerkProfile(durations, x0, u2),
            objective=float(sol["f"]),
            status=str(stats["return_status"]),
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            wall_time_s=wall,
            raw={**{k: np.asarray(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")}, "keep": self._keep},
        )
