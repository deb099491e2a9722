"""The paper's reference formulation of eq 29: plain multiple shooting, as the paper writes it.

This is the reference the fast planner (:mod:`dual_grasp.planning.ocp`) is compared against;
the planner itself never uses it. State x ∈ R^18 = [σ, σ̇, σ̈, q_l, q_r] (eq 28; R^15 plus one
f_p for constant mode), RK4 on eq 30 with q̇_j = J_j(q_j)⁻¹ ξ_j(s, ṡ) through a symbolic 6×6
solve, a fixed uniform grid, constraints at the nodes only, cold start.
``benchmarks/plan_bench.py`` solves it at twice the fast planner's resolution and compares
objectives. Because the pinocchio wheel has no CasADi bindings, the UR10e forward
kinematics is restated symbolically here from the same DH table (a test checks it against
:mod:`dual_grasp.model.kinematics`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from dual_grasp.model import kinematics
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import Path
from dual_grasp.model.scene import Scene
from dual_grasp.planning.bound import cold_start
from dual_grasp.planning.constraints import SIDES, PathCoefficients, PathConstraints, point_channels
from dual_grasp.planning.ocp import OcpResult, OcpSetup, interval_cost


def dh_fk_casadi(q: ca.SX, base: np.ndarray, tool: np.ndarray) -> tuple[ca.SX, ca.SX]:
    """Symbolic palm pose and geometric Jacobian [v; ω] in F_0 of a UR10e (standard DH).

    Returns
    -------
    T : (4, 4) SX palm pose.
    J : (6, 6) SX Jacobian of the palm origin, world-aligned.
    """
    dh = kinematics.UR10E_DH
    T = ca.SX(base)
    frames = [T]
    for i in range(6):
        ct, st = ca.cos(q[i]), ca.sin(q[i])
        ca_, sa = float(np.cos(dh["alpha"][i])), float(np.sin(dh["alpha"][i]))
        a, d = float(dh["a"][i]), float(dh["d"][i])
        A = ca.vertcat(
            ca.horzcat(ct, -st * ca_, st * sa, a * ct),
            ca.horzcat(st, ct * ca_, -ct * sa, a * st),
            ca.horzcat(0, sa, ca_, d),
            ca.horzcat(0, 0, 0, 1),
        )
        T = T @ A
        frames.append(T)
    T = T @ ca.SX(tool)
    p_e = T[:3, 3]
    cols = []
    for i in range(6):
        z, p = frames[i][:3, 2], frames[i][:3, 3]
        cols.append(ca.vertcat(ca.cross(z, p_e - p), z))
    return T, ca.horzcat(*cols)


class PlainOcp:
    """Eq 29 with q in the state, RK4 and node-only constraints (the paper's formulation).

    The rows come from the same constraint objects as the fast planner's; only the joint speeds
    are q̇ from the state's q through the symbolic Jacobian instead of q'(s)·ṡ.
    """

    def __init__(self, scene: Scene, path: Path, coeffs: PathCoefficients, constraints: PathConstraints,
                 setup: OcpSetup) -> None:  # fmt: skip
        t0 = time.perf_counter()
        self.setup, self.constraints = setup, constraints
        mode, n = setup.fp, setup.intervals
        m, ns = mode.m, mode.nx
        # ξ_j'(s): palm twists per unit ṡ (eq 30b-c), interpolated like the force coefficients.
        s_grid = coeffs.s
        unit = path.motion(s_grid, np.ones_like(s_grid), np.zeros_like(s_grid))
        twists = np.hstack([palm_motion(scene, side, unit).twist for side in SIDES])
        data = np.hstack([coeffs.table()[:, :32], twists])
        interp = ca.interpolant("plain", "bspline", [s_grid], data.ravel(order="C"))
        q_l, q_r = ca.SX.sym("ql", 6), ca.SX.sym("qr", 6)
        jac = {}
        for side, q in (("left", q_l), ("right", q_r)):
            jac[side] = dh_fk_casadi(q, scene.robot(side).base, scene.robot(side).tool)[1]
        s, sd = ca.SX.sym("s"), ca.SX.sym("sd")
        c = interp(ca.fmin(ca.fmax(s, 0), 1))
        qdot = ca.vertcat(ca.solve(jac["left"], c[32:38] * sd), ca.solve(jac["right"], c[38:44] * sd))
        f_qdot = ca.Function("qdot", [s, sd, q_l, q_r], [qdot])

        def rhs(x: ca.SX, u: ca.SX) -> ca.SX:
            sig = ca.vertcat(x[m : 2 * m], x[2 * m : 3 * m], u)
            return ca.vertcat(sig, f_qdot(x[0], x[m], x[ns : ns + 6], x[ns + 6 : ns + 12]))

        nx = ns + 12
        t_e = ca.SX.sym("t_e")
        x = ca.SX.sym("x", nx, n + 1)
        u = ca.SX.sym("u", m, n)
        fp_c = ca.SX.sym("f_p", mode.n_const)
        h = t_e / n
        g, lbg, ubg = [], [], []
        for k in range(n):
            xk, uk = x[:, k], u[:, k]
            k1 = rhs(xk, uk)
            k2 = rhs(xk + h / 2 * k1, uk)
            k3 = rhs(xk + h / 2 * k2, uk)
            k4 = rhs(xk + h * k3, uk)
            g.append(x[:, k + 1] - (xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
            lbg.append(np.zeros(nx))
            ubg.append(np.zeros(nx))
        qd_max = constraints.joint_speed.qd_max
        for k in range(n + 1):
            xk = x[:, k]
            sk, sdk, sddk, fpk = mode.place(xk, fp_c)
            ch = point_channels(interp(ca.fmin(ca.fmax(sk, 0), 1)), sdk, sddk, fpk)  # the table's first 32 columns
            rows = constraints.friction.grid_rows(ch, 1)
            g += rows.expr
            lbg.append(rows.lo)
            ubg.append(rows.hi)
            g.append(f_qdot(sk, sdk, xk[ns : ns + 6], xk[ns + 6 : ns + 12]) / qd_max)
            lbg.append(-np.ones(12))
            ubg.append(np.ones(12))
        cost = ca.sum2(interval_cost(setup)(ca.repmat(h, 1, n), x[:ns, :-1], u, fp_c))
        w = ca.vertcat(t_e, ca.vec(x), ca.vec(u), fp_c)

        q0 = coeffs.q[0]
        sq = constraints.squeeze
        lx, ux = np.full((nx, n + 1), -np.inf), np.full((nx, n + 1), np.inf)
        lx[:ns], ux[:ns] = mode.state_bounds(n, sq.fp_min, sq.fp_max)
        lx[ns:, 0] = ux[ns:, 0] = q0  # q(0) from the IK branch of the home posture (29c)
        umax = constraints.jerk.limits(m, n)
        n_c = mode.n_const
        self._lbw = np.concatenate([[0.05], lx.ravel(order="F"), (-umax).ravel(order="F"), np.full(n_c, sq.fp_min)])
        self._ubw = np.concatenate([[120.0], ux.ravel(order="F"), umax.ravel(order="F"), np.full(n_c, sq.fp_max)])
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._q0, self._nx = q0, nx
        opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.max_iter": setup.max_iter,
                "ipopt.tol": setup.tol, "ipopt.linear_solver": "mumps"}  # fmt: skip
        self._solver = ca.nlpsol("plain", "ipopt", {"x": w, "f": cost, "g": ca.vertcat(*g)}, opts)
        self.build_time_s = time.perf_counter() - t0

    def solve(self) -> OcpResult:
        """Cold-started IPOPT solve (the paper's practice)."""
        st = self.setup
        mode, n = st.fp, st.intervals
        m = mode.m
        guess = cold_start(st, self.constraints.squeeze)
        x = np.hstack([guess.x, np.tile(self._q0, (n + 1, 1))]).T
        parts = [[guess.t_e], x.ravel(order="F"), guess.u.T.ravel(order="F"), np.full(mode.n_const, guess.f_p)]
        x0 = np.clip(np.concatenate(parts), self._lbw, self._ubw)
        t0 = time.perf_counter()
        sol = self._solver(x0=x0, lbx=self._lbw, ubx=self._ubw, lbg=self._lbg, ubg=self._ubg)
        wall = time.perf_counter() - t0
        stats = self._solver.stats()
        w = np.asarray(sol["x"]).ravel()
        xs = w[1 : 1 + self._nx * (n + 1)].reshape((self._nx, n + 1), order="F")
        us = w[1 + self._nx * (n + 1) : 1 + self._nx * (n + 1) + m * n].reshape((m, n), order="F")
        fp = w[w.size - mode.n_const :]
        return OcpResult(
            profile=mode.profile(np.full(n, float(w[0]) / n), xs[: mode.nx, 0], us, fp),
            objective=float(sol["f"]),
            status=str(stats["return_status"]),
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            wall_time_s=wall,
        )
