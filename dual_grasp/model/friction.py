"""Friction models of a flat disc contact (eqs 12, 15): one registry for planner, bound, checks and simulator.

A model is a set of second-order cones on x = [f_Tx, f_Ty, t_N] against the pushing normal force f_N:
``‖w_k ∘ x‖ ≤ f_N`` for every row w_k of its cone weights. The weights are built from a sliding
coefficient μ and a torsional coefficient μ_t, so the same model serves the planner (μ*, μ_t*: the
safety factor applied) and ground-truth checks (the true μ of the simulator). This module needs numpy
only; ``grasp.friction_ratio`` applies it to the grasp model's contact forces.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from dual_grasp.errors import ConfigError


def torsional_mu(mu: float, radius: float) -> float:
    """μ_t = (2/3)·μ·R: torsional friction per newton of normal force of a disc of radius R, m (eq 15)."""
    return 2.0 / 3.0 * mu * radius


@dataclasses.dataclass(frozen=True)
class FrictionModel:
    """A no-slip condition as second-order cones: ‖w_k ∘ [f_Tx, f_Ty, t_N]‖ ≤ f_N for every row w_k.

    Attributes
    ----------
    name : registry key.
    description : one line for ``--help`` texts.
    cone_weights : (μ, μ_t) -> (k, 3) weights w_k (1/N, 1/N, 1/(N m)); each row is one cone (eqs 12c, 15).
    """

    name: str
    description: str
    cone_weights: Callable[[float, float], np.ndarray]

    def ratio(self, x: ArrayLike, f_n: ArrayLike, mu: float, mu_t: float) -> np.ndarray:
        """Friction utilisation max_k ‖w_k ∘ x‖ / f_N, (...); ≤ 1 means no slip, +inf where f_N ≤ 0.

        Parameters
        ----------
        x : (..., 3) [f_Tx, f_Ty, t_N] (N, N, N m) in the contact frame.
        f_n : (...) pushing normal force, N.
        mu, mu_t : sliding (1) and torsional (m) friction coefficients.
        """
        return cone_ratio(x, f_n, self.cone_weights(mu, mu_t))


def cone_ratio(x: ArrayLike, f_n: ArrayLike, weights: ArrayLike) -> np.ndarray:
    """max_k ‖w_k ∘ x‖ / f_N over the cones ``weights`` (k, 3), (...); +inf where f_N ≤ 0 (eqs 12a-b)."""
    if np.ndim(x) == 1 and np.ndim(f_n) == 0:  # one contact (the 500 Hz controller and closed loop): plain floats
        fn = float(f_n)
        if not fn > 0:
            return np.float64(np.inf)
        x0, x1, x2 = (float(v) for v in x)
        return np.float64(max(math.sqrt((w0 * x0) ** 2 + (w1 * x1) ** 2 + (w2 * x2) ** 2)
                              for w0, w1, w2 in np.asarray(weights, dtype=float).tolist()) / fn)
    x = np.asarray(x, dtype=float)
    f_n = np.asarray(f_n, dtype=float)
    load = np.sqrt(np.einsum("...j,kj->...k", x * x, np.asarray(weights, dtype=float) ** 2)).max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = load / f_n
    return np.where(f_n > 0, ratio, np.inf)


def sliding_weights(mu: float) -> np.ndarray:
    """The sliding cone alone, f_T ≤ μ·f_N (eq 12c): (1, 3)."""
    return np.array([[1 / mu, 1 / mu, 0.0]])


def torsion_weights(mu_t: float) -> np.ndarray:
    """The torsion bound alone, |t_N| ≤ μ_t·f_N (eq 15): (1, 3)."""
    return np.array([[0.0, 0.0, 1 / mu_t]])


def _paper_cones(mu: float, mu_t: float) -> np.ndarray:
    return np.vstack([sliding_weights(mu), torsion_weights(mu_t)])


def _limit_surface_cones(mu: float, mu_t: float) -> np.ndarray:
    return np.array([[1 / mu, 1 / mu, 1 / mu_t]])


FRICTION_MODELS: dict[str, FrictionModel] = {
    m.name: m for m in (
        FrictionModel("paper", "separate sliding cone (eq 12c) and torsion bound (eq 15), as in the paper",
                      _paper_cones),
        FrictionModel("limit_surface", "ellipsoidal limit surface (f_T/mu*)^2 + (t_N/mu_t*)^2 <= f_N^2 "
                      "(Howe & Cutkosky 1996; MuJoCo elliptic condim 4)", _limit_surface_cones),
    )
}


def friction_model(name: str) -> FrictionModel:
    """The registered friction model ``name`` (eqs 12, 15); a ConfigError lists the known ones."""
    try:
        return FRICTION_MODELS[name]
    except KeyError:
        raise ConfigError("friction_model", f"unknown model {name!r}; use one of "
                                            f"{', '.join(sorted(FRICTION_MODELS))}") from None
