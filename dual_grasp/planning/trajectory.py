"""Exact integration of the jerk-controlled triple integrator (eq 30a).

With the control u = σ⃛ held constant on each shooting interval, σ(t) is a cubic on that
interval, so the optimal controls can be sampled exactly on any grid: what is written to
plan.json is what the controls produce, not an interpolation of node values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def step(x: np.ndarray, u: np.ndarray, h: float | np.ndarray) -> np.ndarray:
    """Advance [σ, σ̇, σ̈] by h under constant jerk u (eq 30a, closed form).

    Parameters
    ----------
    x : (..., 3, m) array — rows σ, σ̇, σ̈ for m channels (s and f_p).
    u : (..., m) array — jerk.
    h : time step (s), scalar or broadcastable to (...).
    """
    h = np.asarray(h, dtype=float)[..., None]
    p, v, a = x[..., 0, :], x[..., 1, :], x[..., 2, :]
    return np.stack(
        [p + v * h + a * h**2 / 2 + u * h**3 / 6, v + a * h + u * h**2 / 2, a + u * h],
        axis=-2,
    )


@dataclass(frozen=True)
class JerkProfile:
    """Piecewise-constant jerk on a uniform grid of N intervals over [0, t_e].

    Attributes
    ----------
    t_e : final time (s).
    x0 : (3, m) initial [σ, σ̇, σ̈] of the m channels.
    u : (N, m) jerk per interval.
    """

    t_e: float
    x0: np.ndarray
    u: np.ndarray

    @property
    def h(self) -> float:
        """Interval length (s)."""
        return self.t_e / self.u.shape[0]

    def nodes(self) -> np.ndarray:
        """(N+1, 3, m) states at the interval boundaries, integrated exactly."""
        xs = [self.x0]
        for uk in self.u:
            xs.append(step(xs[-1], uk, self.h))
        return np.stack(xs)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and jerks at times t.

        Parameters
        ----------
        t : (n,) times in [0, t_e].

        Returns
        -------
        x : (n, 3, m) [σ, σ̇, σ̈] at t.
        u : (n, m) jerk active at t (that of the interval t lies in).
        """
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.t_e)
        n_int = self.u.shape[0]
        k = np.minimum((t / self.h).astype(int), n_int - 1)
        xn = self.nodes()
        return step(xn[k], self.u[k], t - k * self.h), self.u[k]


def uniform_grid(t_e: float, max_dt: float = 0.004) -> np.ndarray:
    """(n,) uniform times from 0 to t_e inclusive with a period of at most max_dt (s)."""
    n = int(np.ceil(t_e / max_dt - 1e-9))
    return np.linspace(0.0, t_e, n + 1)
