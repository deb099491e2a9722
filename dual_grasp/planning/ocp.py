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

The pieces, one job each: :mod:`.variables` (which variables the f_p mode has, and the
decision vector), :mod:`.points` (the check points and their rows from
:mod:`.constraints`), :mod:`.screening` (which joint-speed rows a point carries),
:mod:`.derivatives` (exact Jacobian and Hessian from per-interval blocks). :class:`ReducedOcp`
puts them together and runs IPOPT.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from dual_grasp.planning.constraints import PathCoefficients, PathConstraints
from dual_grasp.planning.derivatives import constraint_jacobian, lagrangian_hessian
from dual_grasp.planning.points import CheckPoints, point_intervals
from dual_grasp.planning.screening import grow_joints, screen_joints
from dual_grasp.planning.trajectory import JerkProfile
from dual_grasp.planning.variables import FP_MODE, DecisionVector, FpMode


@dataclass(frozen=True)
class OcpSetup:
    """Problem data of eq 29 that is neither path geometry nor a constraint.

    Attributes
    ----------
    mode : 'constant' (one f_p for the whole motion) or 'variable' (f_p(t)).
    intervals : number N of shooting intervals.
    k1, k2 : cost weights of eq 29a.
    interior : constraint check points inside each interval (besides the nodes).
    step_band : (lo, hi) bounds of each interval duration, per refinement pass, relative to its
        value at the start of the pass.
    stretch_cap : (lo, hi) bounds of each duration relative to the uniform grid over all passes.
    max_iter, tol : IPOPT settings.
    start : (3, 2) [σ, σ̇, σ̈] of s and f_p at node 0 (a re-plan from a moving state); None = rest
        at s = 0 (29c).
    grid : (N,) relative interval durations of the first stage, h_k ∝ grid_k with one free scale
        (a re-plan keeps the running plan's switching times); None = the uniform grid.
    """

    mode: str
    intervals: int
    k1: float
    k2: float
    interior: int = 2
    step_band: tuple[float, float] = (0.5, 2.0)
    stretch_cap: tuple[float, float] = (1 / 3, 3.0)
    max_iter: int = 1000
    tol: float = 1e-8
    start: np.ndarray | None = None
    grid: np.ndarray | None = None

    @property
    def fp(self) -> FpMode:
        """The variables of this f_p mode."""
        return FP_MODE[self.mode]

    @property
    def shape(self) -> np.ndarray:
        """(N,) relative interval durations of the first stage, summing to N (ones: uniform)."""
        n = self.intervals
        return np.ones(n) if self.grid is None else n * np.asarray(self.grid, float) / float(np.sum(self.grid))


@dataclass(frozen=True)
class OcpGuess:
    """Primal guess on the uniform grid: t_e, node states (N+1, 3m), controls (N, m), constant f_p."""

    t_e: float
    x: np.ndarray
    u: np.ndarray
    f_p: float


@dataclass(frozen=True)
class OcpResult:
    """Raw optimum: the jerk profile of [s, f_p] and the solver's report.

    ``stages`` are (stage, IPOPT iterations, wall time in s, objective) of every IPOPT run behind it.
    """

    profile: JerkProfile
    objective: float
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    raw: dict[str, np.ndarray] = field(default_factory=dict)  # IPOPT's x, lam_x, lam_g; the rows kept
    stages: tuple[tuple[str, int, float, float], ...] = ()


def interval_cost(setup: OcpSetup) -> Callable[[Any, Any, Any, Any], Any]:
    """Eq 29a over each interval: (h, x, u, constant f_p) → (1, N) for h (1, N), x (3m, N), u (m, N)."""
    mode = setup.fp

    def cost(h: Any, x: Any, u: Any, fp_const: Any) -> Any:
        return h + setup.k1 * mode.squeeze_integral(h, x, u, fp_const) + setup.k2 * h * ca.sum1(u**2)

    return cost


class ReducedOcp:
    """Eq 29 on one path, built once; solve on the uniform grid, then refine the durations.

    Decision vector w (:class:`DecisionVector`) = [h (N), x (3m × N+1), u (m × N), f_p (constant
    mode)] with the interval durations h and t_e = Σh. The first stage ties neighbours by
    h_{k+1}·c_k = h_k·c_{k+1} for the grid shape c (``OcpSetup.shape``; uniform: h_{k+1} = h_k);
    the refinement drops those rows and bounds each h_k to ``step_band`` × its first-stage
    value. Every row and column of the constraint Jacobian stays sparse (a shared t_e
    variable or a Σh row would be dense and multiply the cost of each derivative evaluation).

    ``joints`` ((n_points, 12) bool) says which joint-speed rows each check point carries; None
    screens them from ``s_nodes`` ((N+1,) s at the nodes of the guess), or keeps all 12. ``push``
    says whether the points carry the push rows; None: not when screening from ``s_nodes``
    (:mod:`.screening`), else they do.
    """

    def __init__(self, coeffs: PathCoefficients, constraints: PathConstraints, setup: OcpSetup,
                 s_nodes: np.ndarray | None = None, joints: np.ndarray | None = None,
                 push: bool | None = None) -> None:  # fmt: skip
        t0 = time.perf_counter()
        self.setup, self.coeffs, self.constraints = setup, coeffs, constraints
        mode, n, ni = setup.fp, setup.intervals, setup.interior
        n_points = (n + 1) + n * ni
        if joints is None and s_nodes is not None:
            joints = screen_joints(coeffs.s, constraints.joint_speed, s_nodes, point_intervals(n, ni))
        elif joints is None:
            joints = np.ones((n_points, constraints.joint_speed.qd_max.size), bool)
        self.points = CheckPoints(coeffs, constraints, n, ni, joints, s_nodes is None if push is None else push,
                                  squeeze=mode.fp_is_state)  # fmt: skip
        self.dv = DecisionVector(mode, n)
        self._admitted: tuple[OcpGuess, float] | None = None
        self._build_nlp()
        self.build_time_s = time.perf_counter() - t0

    @property
    def joints(self) -> np.ndarray:
        """(n_points, 12) the joint-speed rows each check point carries."""
        return self.points.joints

    def _build_nlp(self) -> None:
        """The NLP (cost, gaps, kept check-point rows, duration ties), its bounds and the two IPOPT solvers."""
        st, pts, dv = self.setup, self.points, self.dv
        mode, n, ni = dv.mode, dv.n, pts.interior
        nx = mode.nx
        # One SX kernel per interval (exact step + interior points), mapped over the horizon in
        # an MX graph: CasADi then differentiates the kernels once instead of N unrolled copies,
        # which makes building ~10x faster at the same solve speed.
        xs, us, hs = ca.SX.sym("x", nx), ca.SX.sym("u", mode.m), ca.SX.sym("h")
        inner = [mode.step(xs, us, hs * j / (ni + 1)) for j in range(1, ni + 1)]
        kernel = ca.Function("interval", [xs, us, hs], [mode.step(xs, us, hs), ca.horzcat(*inner)])

        w = ca.MX.sym("w", dv.size)
        h, x, u, fp = dv.split(w)
        x_next, x_inner = kernel.map(n)(x[:, :-1], u, h)
        at = ca.horzcat(x, x_inner)
        places = ca.vertcat(*mode.place(at, ca.repmat(fp, 1, at.shape[1])))  # (4, n_points): s, ṡ, s̈, f_p
        self._places = ca.Function("places", [w], [places])
        g_pts = pts.rows_at(places)
        self._point_rows = ca.Function("point_rows", [w], [g_pts])
        cost = interval_cost(st)
        c = st.shape
        g = ca.vertcat(ca.vec(x[:, 1:] - x_next), ca.vec(g_pts)[np.flatnonzero(pts.keep).tolist()],
                       (h[1:] * c[None, :-1] - h[:-1] * c[None, 1:]).T)  # fmt: skip
        self._n_gap = nx * n
        lo_pts, hi_pts = pts.bounds()
        n_tie = n - 1  # h_{k+1}·c_k − h_k·c_{k+1} = 0 on the first-stage grid
        self._lbg = np.r_[np.zeros(self._n_gap), lo_pts, np.zeros(n_tie)]
        self._ubg = np.r_[np.zeros(self._n_gap), hi_pts, np.zeros(n_tie)]
        sq = self.constraints.squeeze
        self._lbw, self._ubw = dv.bounds(sq.fp_min, sq.fp_max, self.constraints.jerk.limits(mode.m, n), st.start)
        nlp = {"x": w, "f": ca.sum2(cost(h, x[:, :-1], u, fp)), "g": g}
        base = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.max_iter": st.max_iter,
                # the compiled check-point rows have no derivatives for CasADi's own multiplier gradient; IPOPT's
                # bound multipliers are lam_x, and there are no parameters
                "calc_lam_p": False, "no_nlp_grad": True,
                "ipopt.tol": st.tol, "ipopt.linear_solver": "mumps",
                "hess_lag": lagrangian_hessian(pts, dv, self._places, cost, g.size1()),
                "jac_g": constraint_jacobian(pts, dv, self._places, w, g, c)}  # fmt: skip
        self._solver = ca.nlpsol("ocp", "ipopt", nlp, {**base, "ipopt.mu_strategy": "adaptive"})
        self._nlp, self._base = nlp, base
        self._refiners: dict[float, ca.Function] = {}

    def refiner(self, mu_init: float) -> ca.Function:
        """IPOPT for a refinement pass starting at barrier parameter ``mu_init``, built when first needed
        (a re-plan has none)."""
        if mu_init not in self._refiners:
            # Refinement starts at a KKT point of the previous stage: keep it, with its multipliers.
            warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": mu_init,
                    "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                    "ipopt.mu_strategy": "monotone"}  # fmt: skip
            self._refiners[mu_init] = ca.nlpsol("ocp_refine", "ipopt", self._nlp, {**self._base, **warm})
        return self._refiners[mu_init]

    # --- row screening (joint-speed and push rows) ------------------------------------------
    def with_rows(self, joints: np.ndarray | None = None, push: bool | None = None) -> ReducedOcp:
        """The same problem with the joint-speed rows ``joints`` ((n_points, 12) bool) and the push rows if
        ``push`` (None: as now)."""
        grown = ReducedOcp(self.coeffs, self.constraints, self.setup, joints=self.joints if joints is None else joints,
                           push=self.points.push if push is None else push)  # fmt: skip
        if self._admitted is not None:
            grown.admit(*self._admitted)
        return grown

    def admit(self, guess: OcpGuess, window: float) -> None:
        """Widen the rows of the check points of the intervals starting within ``window`` s to admit ``guess``.

        A re-plan starts at a running plan's exact state (node 0 fixed), and that plan may exceed a
        row between its own check points by up to the fine-grid tolerance; the new plan cannot
        leave such a state instantly. So near the start each row may be as far out as ``guess``
        (the running plan's remainder) is there, and no further; the fine-grid re-check of the
        result still applies.
        """
        self._admitted = (guess, window)
        w = self.pack(guess)
        rows = np.asarray(self._point_rows(w))  # (rows per point, n_points)
        n, keep = self.setup.intervals, self.points.keep
        starts = np.r_[0.0, np.cumsum(w[:n])[:-1]]
        near = np.zeros(rows.shape, bool)
        near[:, starts[self.points.intervals()] < window] = True
        value, sel = rows.ravel(order="F")[keep], near.ravel(order="F")[keep]
        at = slice(self._n_gap, self._n_gap + self.points.n_kept)
        self._lbg[at] = np.where(sel, np.minimum(self._lbg[at], value - 1e-9), self._lbg[at])
        self._ubg[at] = np.where(sel, np.maximum(self._ubg[at], value + 1e-9), self._ubg[at])

    def missing_joints(self, res: OcpResult, tol: float = 1e-6) -> np.ndarray | None:
        """Screened-out joint rows the optimum ``res`` violates: the enlarged ``joints`` mask, or None."""
        rows = np.asarray(self._point_rows(res.raw["x"]))  # (rows, n_points)
        return grow_joints(self.joints, rows[self.points.joint_rows].T, self.points.intervals(), tol)

    def pulls(self, res: OcpResult) -> bool:
        """Whether a palm pulls (σ f_N < 0) at a check point of the optimum ``res`` while the push rows are
        screened out: the optimum then lies on a cone row's mirror image and needs them."""
        if self.points.push:
            return False
        return bool(np.any(np.asarray(self._point_rows(res.raw["x"]))[self.points.push_rows] < 0))

    # --- solving --------------------------------------------------------------------------
    def pack(self, guess: OcpGuess) -> np.ndarray:
        """Decision vector from a guess on the first-stage grid (clipped into its bounds)."""
        w = self.dv.pack(guess.t_e, guess.x, guess.u, guess.f_p, self.setup.shape)
        return np.clip(w, self._lbw, self._ubw)

    def solve(self, guess: OcpGuess, progress: Callable[[str], None] | None = None) -> OcpResult:
        """IPOPT on the first-stage grid (uniform or ``setup.grid``) from ``guess``; failure is a normal result."""
        sol, wall = self._run(self._solver, self.pack(guess), self._lbw, self._ubw, self._lbg, self._ubg)
        what = "uniform grid" if self.setup.grid is None else "the running plan's grid"
        return self._result(sol, self._solver.stats(), wall, what, progress)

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
        # A later pass starts nearer its optimum (only the durations at the old band move): μ_init 1e-4 there
        # saves 14 % of its iterations on the speed benchmark, in the first pass 1e-4 costs 20 % more (1e-3).
        solver = self.refiner(1e-3 if start is uniform else 1e-4)
        sol, wall = self._run(solver, start.raw["x"], lbw, ubw, lbg, ubg, duals)
        return self._result(sol, solver.stats(), wall, "free switching times", progress)

    def _row_duals(self, raw: dict[str, np.ndarray]) -> np.ndarray:
        """Constraint multipliers of a result laid out for this problem's rows (added rows get 0).

        A result of the same problem with fewer rows (before :meth:`with_rows`) keeps its
        multipliers on the rows both have.
        """
        lam, keep, own = raw["lam_g"], raw["keep"], self.points.keep
        if np.array_equal(keep, own):
            return lam.copy()
        points = np.zeros(own.size)
        points[keep] = lam[self._n_gap : self._n_gap + int(keep.sum())]
        n_tie = self.setup.intervals - 1
        return np.r_[lam[: self._n_gap], points[own], lam[lam.size - n_tie :]]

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
        if progress:
            progress(f"IPOPT ({what}): {stats['return_status']} after {stats['iter_count']} iterations in {wall:.2f} s")
        return OcpResult(
            profile=self.dv.profile(w),
            objective=float(sol["f"]),
            status=str(stats["return_status"]),
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            wall_time_s=wall,
            raw={**{k: np.asarray(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")}, "keep": self.points.keep},
            stages=((what, int(stats["iter_count"]), wall, float(sol["f"])),),
        )

