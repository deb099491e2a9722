"""Convex jerk-free minimum-time problem: a lower bound on t_e and a warm start.

Drop the jerk limit (29h) and the jerk/force weights, and write the motion law in the
path coordinate: b(s) = ṡ², a(s) = s̈ with b' = 2a (Verscheure et al. 2009). Then every
contact channel is affine in (b, a, f_p) (see :mod:`constraints`), each no-slip condition
is a second-order cone, the joint limits bound b, and the time ∫ds/√b is convex. Its
optimum is the shortest time any motion law on this path can have, with any f_p(t) within
its bounds; with IPOPT on a convex problem the KKT point is the global optimum.

The coefficient table enters as a parameter, so the solver (whose derivative generation is
~80 % of a bound's time) is built once per process for each distinct problem structure and
reused for every path on the same grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dual_grasp.planning.constraints import PathCoefficients, PathConstraints, SqueezeBounds, affine_channels
from dual_grasp.planning.memo import remembered
from dual_grasp.planning.ocp import OcpGuess, OcpSetup


@dataclass(frozen=True)
class ConvexBound:
    """Optimum of the jerk-free problem on the coefficient grid (M points).

    Attributes
    ----------
    s : (M,) grid.
    b : (M,) ṡ² (s⁻²).
    a : (M-1,) s̈ on each grid segment (s⁻²).
    f_p : (M,) squeeze (N).
    t : (M,) time at each grid point (s); t[-1] = t_lb.
    status : IPOPT return status.
    wall_time_s : solve time.
    """

    s: np.ndarray
    b: np.ndarray
    a: np.ndarray
    f_p: np.ndarray
    t: np.ndarray
    status: str
    wall_time_s: float

    @property
    def t_lb(self) -> float:
        """Lower bound on t_e (s)."""
        return float(self.t[-1])


_SOLVERS: dict[tuple[int, int, bytes], ca.Function] = {}  # bound solvers built in this process
MEMORY = 8  # bound solvers remembered (a path and scene each)


def _solver(nlp: dict[str, ca.SX]) -> ca.Function:
    """IPOPT for ``nlp``, built once per distinct problem.

    Two problems are the same when their cost and rows agree at a fixed pseudo-random point
    (x, p): any constant that differs between them (grid, cone weights, scale) changes that
    fingerprint, for a few ms instead of the ~0.25 s of building the solver.
    """
    nx, n_p = nlp["x"].numel(), nlp["p"].numel()
    probe = np.random.default_rng(1).uniform(0.5, 1.5, nx + n_p)
    f, g = ca.Function("bound_nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])(probe[:nx], probe[nx:])
    key = (nx, n_p, np.r_[float(f), np.asarray(g).ravel()].tobytes())
    opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-9,
            "ipopt.max_iter": 500}  # fmt: skip
    return remembered(_SOLVERS, key, lambda: ca.nlpsol("bound", "ipopt", nlp, opts), MEMORY)


def convex_bound(coeffs: PathCoefficients, constraints: PathConstraints) -> ConvexBound:
    """Solve the jerk-free minimum-time problem (k1 = k2 = 0, variable f_p) on the coefficient grid."""
    t0 = time.perf_counter()
    s = coeffs.s
    m = s.size
    ds = np.diff(s)
    b = ca.SX.sym("b", m)
    c = ca.SX.sym("c", m)  # c ≤ √b: the epigraph trick that keeps the time convex
    a = ca.SX.sym("a", m - 1)
    fp = ca.SX.sym("fp", m)
    table = [[ca.SX.sym(f"{k}{i}", m) for i in range(coeffs.fb.shape[1])] for k in ("fb", "fa", "fc", "ff")]
    a_node = ca.vertcat(a, a[-1])  # the last node sees the last segment's deceleration
    g, lbg, ubg = [b[1:] - b[:-1] - 2 * ds * a], [np.zeros(m - 1)], [np.zeros(m - 1)]
    g.append(c**2 - b)
    lbg.append(np.full(m, -np.inf))
    ubg.append(np.zeros(m))
    ch = affine_channels(*table, b, a_node, fp)
    friction = constraints.friction.grid_rows(ch, m)
    g += friction.expr
    lbg.append(friction.lo)
    ubg.append(friction.hi)
    t_seg = 2 * ds / (c[:-1] + c[1:] + 1e-9)
    p = ca.vertcat(*(col for part in table for col in part))
    solver = _solver({"x": ca.vertcat(b, c, a, fp), "p": p, "f": ca.sum1(t_seg), "g": ca.vertcat(*g)})
    p_val = np.concatenate([getattr(coeffs, k).T.ravel() for k in ("fb", "fa", "fc", "ff")])
    sq = constraints.squeeze
    lbx = np.r_[np.zeros(m), np.zeros(m), np.full(m - 1, -np.inf), np.full(m, sq.fp_min)]
    # The joint speeds bound b alone; the squeeze bounds are bounds on f_p.
    ubx = np.r_[constraints.joint_speed.b_max(), np.full(m, np.inf), np.full(m - 1, np.inf), np.full(m, sq.fp_max)]
    for k in (0, m - 1):  # rest at both ends
        ubx[k] = 0.0
        ubx[m + k] = 0.0
    x0 = np.r_[np.full(m, 0.01), np.full(m, 0.1), np.zeros(m - 1), np.full(m, sq.fp_max)]
    sol = solver(x0=x0, p=p_val, lbx=lbx, ubx=ubx, lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
    w = np.asarray(sol["x"]).ravel()
    bb, cc, aa, ff = w[:m], w[m : 2 * m], w[2 * m : 3 * m - 1], w[3 * m - 1 :]
    cc = np.sqrt(np.maximum(bb, 0.0))
    t = np.r_[0.0, np.cumsum(2 * ds / np.maximum(cc[:-1] + cc[1:], 1e-12))]
    return ConvexBound(
        s=s, b=np.maximum(bb, 0.0), a=aa, f_p=ff, t=t, status=str(solver.stats()["return_status"]),
        wall_time_s=time.perf_counter() - t0,
    )


def warm_start(
    bound: ConvexBound, coeffs: PathCoefficients, constraints: PathConstraints, setup: OcpSetup, slowdown: float
) -> OcpGuess:
    """OCP guess from the bound, slowed down by ``slowdown`` ≥ 1 so the jerk limit can be met.

    Time-scaling t → slowdown·t keeps the path and divides ṡ by the factor, s̈ by its square;
    the squeeze is the least that the slowed motion needs (its maximum for constant mode).
    """
    n, sq, u_max = setup.intervals, constraints.squeeze, constraints.jerk.u_max
    t_e = slowdown * bound.t_lb
    tk = np.linspace(0.0, t_e, n + 1) / slowdown
    s = np.interp(tk, bound.t, bound.s)
    sd = np.sqrt(np.interp(s, bound.s, bound.b)) / slowdown
    a_grid = np.r_[bound.a, bound.a[-1]]
    sdd = np.interp(s, bound.s, a_grid) / slowdown**2
    # With k1 = 0 the bound's f_p is anywhere in its feasible range; start instead from the
    # least squeeze the slowed motion law needs, which is what the k1 term drives towards.
    fp_need = constraints.friction.required_fp(coeffs, np.sqrt(bound.b) / slowdown, a_grid / slowdown**2)
    fp_need = np.clip(fp_need, sq.fp_min, sq.fp_max)
    fp = np.interp(s, bound.s, fp_need)
    h = t_e / n
    u_s = np.clip(np.diff(sdd) / h, -u_max[0], u_max[0])
    fpd = np.gradient(fp, h)
    fpdd = np.gradient(fpd, h)
    u_f = np.clip(np.diff(fpdd) / h, -u_max[1], u_max[1])
    mode = setup.fp
    return OcpGuess(t_e=t_e, x=mode.states((s, sd, sdd), (fp, fpd, fpdd)), u=mode.controls(u_s, u_f),
                    f_p=float(np.max(fp_need)))  # fmt: skip


def cold_start(setup: OcpSetup, squeeze: SqueezeBounds, t_e: float = 5.0) -> OcpGuess:
    """The plain initial guess: s linear in t, mid-range squeeze, zero jerk."""
    n = setup.intervals
    s = np.linspace(0.0, 1.0, n + 1)
    sd = np.full(n + 1, 1.0 / t_e)
    zero = np.zeros(n + 1)
    fp = np.full(n + 1, 0.5 * (squeeze.fp_min + squeeze.fp_max))
    mode = setup.fp
    return OcpGuess(t_e=t_e, x=mode.states((s, sd, zero), (fp, zero, zero)), u=np.zeros((n, mode.m)),
                    f_p=float(fp[0]))  # fmt: skip
