"""Which variables the OCP has for an f_p mode, and where they sit in the decision vector.

State x = [σ, σ̇, σ̈] with σ = [s] or [s, f_p] (eqs 26-28), control u = σ⃛ (eq 27). In
'variable' mode f_p is jerk-controlled like s; in 'constant' mode it is one decision variable
for the whole motion. :class:`FpMode` is the only place that knows the difference; everything
else asks it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from dual_grasp.planning.trajectory import JerkProfile


@dataclass(frozen=True)
class FpMode:
    """The variables of one f_p mode.

    Attributes
    ----------
    name : 'constant' or 'variable'.
    m : jerk-controlled channels (1: s; 2: s and f_p); the state has 3m rows, the control m.
    n_const : constant decision variables after the controls (1: the constant f_p; 0).
    """

    name: str
    m: int
    n_const: int

    @property
    def nx(self) -> int:
        """State rows 3m: [σ; σ̇; σ̈]."""
        return 3 * self.m

    @property
    def fp_is_state(self) -> bool:
        """f_p is the second jerk-controlled channel (else the constant variable)."""
        return self.m == 2

    @property
    def fp_slot(self) -> int:
        """Index of f_p in (x[, constant f_p]): its state row, or the constant after the 3m state rows."""
        return 1 if self.fp_is_state else self.nx

    def place(self, x: Any, fp_const: Any) -> tuple[Any, Any, Any, Any]:
        """(s, ṡ, s̈, f_p) rows of the states ``x`` (3m, cols); ``fp_const`` (1, cols) is f_p in constant mode."""
        m = self.m
        return x[0, :], x[m, :], x[2 * m, :], x[1, :] if self.fp_is_state else fp_const

    def step(self, x: Any, u: Any, h: Any) -> Any:
        """Closed-form constant-jerk step of eq 30a for x = [σ; σ̇; σ̈] (3m,), u (m,), h (CasADi)."""
        m = self.m
        p, v, a = x[0:m], x[m : 2 * m], x[2 * m : 3 * m]
        return ca.vertcat(p + v * h + a * h**2 / 2 + u * h**3 / 6, v + a * h + u * h**2 / 2, a + u * h)

    def squeeze_integral(self, h: Any, x: Any, u: Any, fp_const: Any) -> Any:
        """∫ f_p dt over each interval, exactly: (1, N) for h (1, N), x (3m, N), u (m, N)."""
        if self.fp_is_state:
            fp, fpd, fpdd, jf = x[1, :], x[3, :], x[5, :], u[1, :]
            return h * fp + h**2 / 2 * fpd + h**3 / 6 * fpdd + h**4 / 24 * jf
        return h * fp_const

    def states(self, s_rows: tuple[np.ndarray, ...], fp_rows: tuple[np.ndarray, ...]) -> np.ndarray:
        """(n, 3m) state columns from (s, ṡ, s̈) and (f_p, ḟ_p, f̈_p), each (n,); f_p rows unused if constant."""
        channels = (s_rows, fp_rows)[: self.m]
        return np.column_stack([ch[j] for j in range(3) for ch in channels])

    def controls(self, u_s: np.ndarray, u_f: np.ndarray) -> np.ndarray:
        """(N, m) controls from the jerks of s and f_p, each (N,)."""
        return np.column_stack((u_s, u_f)[: self.m])

    def start_rows(self, start: np.ndarray) -> np.ndarray:
        """(3m,) node-0 state of a start [σ, σ̇, σ̈] of s and f_p ((3, 2), rows σ, σ̇, σ̈)."""
        return np.asarray(start, dtype=float)[:, : self.m].ravel()

    def state_bounds(self, n: int, fp_min: float, fp_max: float, start: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """(3m, N+1) lower and upper bounds of the node states, with the boundary conditions (29c-d).

        s ∈ [0, 1] going 0 → 1, ṡ ≥ 0 (the path is followed forwards), rest at both ends, a
        state f_p within (29f) and free but steady at the ends. With ``start`` ((3, 2) [σ, σ̇, σ̈]
        of s and f_p, a re-plan) node 0 is fixed to that state instead of rest at s = 0.
        """
        m, nx = self.m, self.nx
        lx = np.full((nx, n + 1), -np.inf)
        ux = np.full((nx, n + 1), np.inf)
        lx[0], ux[0] = 0.0, 1.0
        lx[m] = 0.0
        if self.fp_is_state:
            lx[1], ux[1] = fp_min, fp_max
        for k, s_end in ((0, 0.0), (n, 1.0)):
            lx[0, k] = ux[0, k] = s_end
            lx[m:nx, k] = ux[m:nx, k] = 0.0
        if start is not None:
            lx[:, 0] = ux[:, 0] = self.start_rows(start)
        return lx, ux

    def profile(self, durations: np.ndarray, x0: np.ndarray, u: np.ndarray, fp_const: np.ndarray) -> JerkProfile:
        """The jerk profile of [s, f_p] from node state x0 (3m,), controls u (m, N), constant f_p (n_const,)."""
        n = u.shape[1]
        if self.fp_is_state:
            return JerkProfile(durations, x0.reshape(3, 2), u.T)
        start = np.column_stack([x0, [fp_const[0], 0.0, 0.0]])
        return JerkProfile(durations, start, np.column_stack([u[0], np.zeros(n)]))


FP_MODE = {"constant": FpMode("constant", m=1, n_const=1), "variable": FpMode("variable", m=2, n_const=0)}


@dataclass(frozen=True)
class DecisionVector:
    """w = [h (N), x (3m × N+1, node by node), u (m × N), constant f_p (n_const)] of the reduced OCP.

    h are the interval durations (t_e = Σh). z_k = (h_k, x_k, u_k[, f_p]) is everything interval k
    depends on.
    """

    mode: FpMode
    n: int

    @property
    def ix(self) -> int:
        """Index of x_0 in w."""
        return self.n

    @property
    def iu(self) -> int:
        """Index of u_0 in w."""
        return self.ix + self.mode.nx * (self.n + 1)

    @property
    def size(self) -> int:
        """Length of w."""
        return self.iu + self.mode.m * self.n + self.mode.n_const

    def split(self, w: Any) -> tuple[Any, Any, Any, Any]:
        """Symbolic or numeric views of w: h (1, N), x (3m, N+1), u (m, N), constant f_p (n_const,)."""
        n, mode = self.n, self.mode
        ends = (self.ix, self.iu, self.iu + mode.m * n, self.size)
        if isinstance(w, np.ndarray):
            return (w[:n][None], w[ends[0] : ends[1]].reshape((mode.nx, n + 1), order="F"),
                    w[ends[1] : ends[2]].reshape((mode.m, n), order="F"), w[ends[2] : ends[3]])  # fmt: skip
        return (w[:n].T, ca.reshape(w[ends[0] : ends[1]], mode.nx, n + 1), ca.reshape(w[ends[1] : ends[2]], mode.m, n),
                w[ends[2] : ends[3]])  # fmt: skip

    def z_index(self) -> np.ndarray:
        """(nz, N) w-index of z_k for every interval k."""
        n, nx, m = self.n, self.mode.nx, self.mode.m
        k = np.arange(n)[None]
        return np.vstack([k, self.ix + nx * k + np.arange(nx)[:, None], self.iu + m * k + np.arange(m)[:, None],
                          np.full((self.mode.n_const, n), self.size - 1)])  # fmt: skip

    def end_index(self) -> np.ndarray:
        """w-index of (x_N[, f_p]), what the last node depends on."""
        nx = self.mode.nx
        return np.r_[self.ix + nx * self.n + np.arange(nx), np.full(self.mode.n_const, self.size - 1)].astype(int)

    def block_inputs(self, w: ca.MX) -> ca.MX:
        """(nz, N) the z_k of every interval, from the decision vector."""
        h, x, u, fp = self.split(w)
        return ca.vertcat(h, x[:, :-1], u, ca.repmat(fp, 1, self.n))

    def bounds(self, fp_min: float, fp_max: float, u_max: np.ndarray, start: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Bounds of w on the uniform grid: durations, states (with boundary conditions), jerks (m, N), f_p.

        ``start`` ((3, 2) or None) fixes node 0 (:meth:`FpMode.state_bounds`), and in constant mode
        the squeeze to its f_p: a re-plan continues the old plan's f_p without a jump.
        """
        n, nc = self.n, self.mode.n_const
        lx, ux = self.mode.state_bounds(n, fp_min, fp_max, start)
        fp_lo, fp_hi = (fp_min, fp_max) if start is None else (start[0][1], start[0][1])
        lo = [np.full(n, 1e-3), lx.ravel(order="F"), (-u_max).ravel(order="F"), np.full(nc, fp_lo)]
        hi = [np.full(n, 120.0 / n), ux.ravel(order="F"), u_max.ravel(order="F"), np.full(nc, fp_hi)]
        return np.concatenate(lo), np.concatenate(hi)

    def pack(self, t_e: float, x: np.ndarray, u: np.ndarray, f_p: float, shape: np.ndarray) -> np.ndarray:
        """w over t_e from node states x (N+1, ≥ 3m), controls u (N, ≥ m), constant f_p.

        ``shape`` (N,) are the relative interval durations, summing to N (ones: uniform grid).
        """
        nx, m = self.mode.nx, self.mode.m
        parts = [t_e / self.n * shape, x[:, :nx].T.ravel(order="F"), u[:, :m].T.ravel(order="F")]
        return np.concatenate(parts + [np.full(self.mode.n_const, f_p)])

    def profile(self, w: np.ndarray) -> JerkProfile:
        """The jerk profile of [s, f_p] that w describes."""
        h, x, u, fp = self.split(w)
        return self.mode.profile(h[0], x[:, 0], u, fp)
