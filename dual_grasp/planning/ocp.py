"""The force- and time-optimal control problem (eq 29) by multiple shooting, CasADi + IPOPT.

State x = [σ, σ̇, σ̈] with σ = [s, f_p] (eqs 26-28), control u = σ⃛ (eq 27), free t_e, cost
∫(1 + k1 f_p + k2 uᵀu) dt (eq 29a). Two choices make it fast without changing the problem:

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
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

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
    raw: dict[str, np.ndarray] = field(default_factory=dict)  # IPOPT's x, lam_x, lam_g


def _step(x: ca.SX, u: ca.SX, h: ca.SX, m: int) -> ca.SX:
    """Closed-form constant-jerk step of eq 30a for x = [σ; σ̇; σ̈] (3m,)."""
    p, v, a = x[0:m], x[m : 2 * m], x[2 * m : 3 * m]
    return ca.vertcat(p + v * h + a * h**2 / 2 + u * h**3 / 6, v + a * h + u * h**2 / 2, a + u * h)


class ReducedOcp:
    """Eq 29 on one path, built once; solve on the uniform grid, then refine the durations.

    Decision vector w = [h (N), x (3m × N+1), u (m × N), f_p (constant mode)] with the
    interval durations h and t_e = Σh. The uniform grid ties neighbours by h_{k+1} = h_k;
    the refinement drops those rows and bounds each h_k to ``step_band`` × its uniform value.
    Every row and column of the constraint Jacobian stays sparse (a shared t_e variable or a
    Σh row would be dense and multiply the cost of each derivative evaluation).
    """

    def __init__(self, coeffs: PathCoefficients, cones: list[FrictionCone], setup: OcpSetup) -> None:
        t0 = time.perf_counter()
        self.setup = setup
        n, m = setup.intervals, setup.m
        nx = 3 * m
        table = coeffs.table()
        self._interp = ca.interpolant("coef", "bspline", [coeffs.s], table.ravel(order="C"))
        point = self._point_function(cones, table.shape[1])

        # One SX kernel per interval (exact step + interior points), mapped over the horizon in
        # an MX graph: CasADi then differentiates the kernels once instead of N unrolled copies,
        # which makes building ~10x faster at the same solve speed.
        xs, us, hs = ca.SX.sym("x", nx), ca.SX.sym("u", m), ca.SX.sym("h")
        inner = [_step(xs, us, hs * j / (setup.interior + 1), m) for j in range(1, setup.interior + 1)]
        kernel = ca.Function("interval", [xs, us, hs], [_step(xs, us, hs, m), ca.horzcat(*inner)])

        self._ix = n
        self._iu = self._ix + nx * (n + 1)
        n_w = self._iu + m * n + (1 if m == 1 else 0)
        w = ca.MX.sym("w", n_w)
        h = w[:n].T  # (1, N) interval durations
        t_e = ca.sum2(h)
        x = ca.reshape(w[self._ix : self._iu], nx, n + 1)
        u = ca.reshape(w[self._iu : self._iu + m * n], m, n)
        x_next, x_inner = kernel.map(n)(x[:, :-1], u, h)
        pts = ca.horzcat(x, x_inner)
        fp_row = pts[1, :] if m == 2 else ca.repmat(w[-1], 1, pts.shape[1])
        g_pts = point.map(pts.shape[1])(pts[0, :], pts[m, :], pts[2 * m, :], fp_row)

        if m == 2:
            fp, fpd, fpdd, jf = x[1, :-1], x[3, :-1], x[5, :-1], u[1, :]
            fp_int = h * fp + h**2 / 2 * fpd + h**3 / 6 * fpdd + h**4 / 24 * jf
            cost = t_e + setup.k1 * ca.sum2(fp_int)
        else:
            cost = t_e * (1 + setup.k1 * w[-1])
        cost = cost + setup.k2 * ca.sum2(h * ca.sum1(u**2))
        g = ca.vertcat(ca.vec(x[:, 1:] - x_next), ca.vec(g_pts), (h[1:] - h[:-1]).T)
        self._n_gap = nx * n
        self._n_pts = pts.shape[1]
        self._lbg, self._ubg = self._constraint_bounds(cones, point.size1_out(0))
        self._lbw, self._ubw = self._variable_bounds()
        nlp = {"x": w, "f": cost, "g": g}
        base = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.max_iter": setup.max_iter,
                "ipopt.tol": setup.tol, "ipopt.linear_solver": "mumps"}  # fmt: skip
        self._solver = ca.nlpsol("ocp", "ipopt", nlp, {**base, "ipopt.mu_strategy": "adaptive"})
        # Refinement starts at a KKT point of the uniform grid: keep it, with its multipliers.
        warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-3, "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_strategy": "monotone"}  # fmt: skip
        self._refiner = ca.nlpsol("ocp_refine", "ipopt", nlp, {**base, **warm})
        self.build_time_s = time.perf_counter() - t0

    # --- construction helpers -------------------------------------------------------------
    def _point_function(self, cones: list[FrictionCone], width: int) -> ca.Function:
        """Constraint values at one point (s, ṡ, s̈, f_p): cones, pushes, joint speeds, f_p."""
        s, sd, sdd, fp = (ca.SX.sym(n) for n in ("s", "sd", "sdd", "fp"))
        c = self._interp(ca.fmin(ca.fmax(s, 0), 1))
        fb, fa, fc, ff, dq = c[0:8], c[8:16], c[16:24], c[24:32], c[32:44]
        ch = [fb[i] * sd**2 + fa[i] * sdd + fc[i] + ff[i] * fp for i in range(8)]
        scale = self.setup.fp_max
        g = [(cone.tangential_sq(ch) - cone.push(ch) ** 2) / scale**2 for cone in cones]
        g += [cone.push(ch) / scale for cone in cones]
        qd_max = np.tile(self.setup.qd_max, 2)
        g += [dq[i] * sd / qd_max[i] for i in range(12)]
        g += [fp]
        return ca.Function("point", [s, sd, sdd, fp], [ca.vertcat(*g)])

    def _constraint_bounds(self, cones: list[FrictionCone], per_point: int) -> tuple[np.ndarray, np.ndarray]:
        nc = len(cones)
        lo = np.r_[np.full(nc, -np.inf), np.zeros(nc), -np.ones(12), self.setup.fp_min]
        hi = np.r_[np.zeros(nc), np.full(nc, np.inf), np.ones(12), self.setup.fp_max]
        assert lo.size == per_point
        n_tie = self.setup.intervals - 1  # h_{k+1} - h_k = 0 on the uniform grid
        lbg = np.r_[np.zeros(self._n_gap), np.tile(lo, self._n_pts), np.zeros(n_tie)]
        ubg = np.r_[np.zeros(self._n_gap), np.tile(hi, self._n_pts), np.zeros(n_tie)]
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
        duals = dict(start.raw)
        duals["lam_g"] = duals["lam_g"].copy()
        duals["lam_g"][-(n - 1) :] = 0.0  # the untied rows no longer act
        sol, wall = self._run(self._refiner, start.raw["x"], lbw, ubw, lbg, ubg, duals)
        return self._result(sol, self._refiner.stats(), wall, "free switching times", progress)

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
            raw={k: np.asarray(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")},
        )
