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
    """Piecewise-constant jerk on N intervals of given durations.

    Attributes
    ----------
    durations : (N,) interval lengths (s); t_e is their sum.
    x0 : (3, m) initial [σ, σ̇, σ̈] of the m channels.
    u : (N, m) jerk per interval.
    """

    durations: np.ndarray
    x0: np.ndarray
    u: np.ndarray

    @classmethod
    def uniform(cls, t_e: float, x0: np.ndarray, u: np.ndarray) -> JerkProfile:
        """N = len(u) equal intervals over [0, t_e]."""
        return cls(np.full(u.shape[0], t_e / u.shape[0]), x0, u)

    @property
    def t_e(self) -> float:
        """Final time (s)."""
        return float(np.sum(self.durations))

    @property
    def starts(self) -> np.ndarray:
        """(N,) start time of each interval (s)."""
        return np.r_[0.0, np.cumsum(self.durations)[:-1]]

    def nodes(self) -> np.ndarray:
        """(N+1, 3, m) states at the interval boundaries, integrated exactly."""
        xs = [self.x0]
        for uk, hk in zip(self.u, self.durations, strict=True):
            xs.append(step(xs[-1], uk, hk))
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
        starts = self.starts
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, self.u.shape[0] - 1)
        xn = self.nodes()
        return step(xn[k], self.u[k], t - starts[k]), self.u[k]


def uniform_grid(t_e: float, max_dt: float = 0.004) -> np.ndarray:
    """(n,) uniform times from 0 to t_e inclusive with a period of at most max_dt (s)."""
    n = int(np.ceil(t_e / max_dt - 1e-9))
    return np.linspace(0.0, t_e, n + 1)
