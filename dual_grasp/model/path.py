"""The object path: B-spline COM position and XYZ Euler angles along s ∈ [0, 1] (eqs 17-22).

One ``Path`` class answers every consumer (planner, controller, plots): ``r(s, order)``,
``theta(s, order)`` and ``motion(s, sd, sdd, sddd)`` for the time derivatives through the chain
rule. Rotation helpers implement R = Rx(θx)·Ry(θy)·Rz(θz) and ω = A(θ)·θ̇ in F_0 (eq 22).
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline

from dual_grasp.errors import ConfigError
from dual_grasp.resources import config_path, read_yaml

_KEYS: dict[str, bool] = {  # key -> required
    "name": True,
    "degree": True,
    "position_control_points": True,
    "angle_control_points": True,
    "knots": False,
}


# ===================================================================== rotation helpers
def _mat3(rows: tuple[tuple[np.ndarray | float, ...], ...], shape: tuple[int, ...]) -> np.ndarray:
    """(…, 3, 3) array from 3×3 nested entries (arrays of ``shape`` or scalars), e.g. eq 22's A; one allocation."""
    out = np.empty(shape + (3, 3))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            out[..., i, j] = v
    return out


def rot_xyz(theta: ArrayLike) -> np.ndarray:
    """Rotation matrices R = Rx(θx)·Ry(θy)·Rz(θz) of F_b in F_0 (eq 17b's orientation).

    Parameters
    ----------
    theta : (..., 3) XYZ Euler angles, rad.

    Returns
    -------
    (..., 3, 3) rotation matrices.
    """
    t = np.asarray(theta, dtype=float)
    ca, cb, cc = np.cos(t[..., 0]), np.cos(t[..., 1]), np.cos(t[..., 2])
    sa, sb, sc = np.sin(t[..., 0]), np.sin(t[..., 1]), np.sin(t[..., 2])
    return _mat3(((cb * cc, -cb * sc, sb),
                  (ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb),
                  (sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb)), t.shape[:-1])


def A_matrix(theta: ArrayLike) -> np.ndarray:
    """A(θ) of eq 22: ω = A·θ̇ in F_0 for XYZ Euler angles.

    Parameters
    ----------
    theta : (..., 3) rad.

    Returns
    -------
    (..., 3, 3).
    """
    t = np.asarray(theta, dtype=float)
    ca, sa = np.cos(t[..., 0]), np.sin(t[..., 0])
    cb, sb = np.cos(t[..., 1]), np.sin(t[..., 1])
    return _mat3(((1.0, 0.0, sb), (0.0, ca, -sa * cb), (0.0, sa, ca * cb)), t.shape[:-1])


def A_dot(theta: ArrayLike, theta_dot: ArrayLike) -> np.ndarray:
    """Time derivative Ȧ(θ, θ̇) of eq 22's A, so that ω̇ = A·θ̈ + Ȧ·θ̇ (eq 21b).

    Parameters
    ----------
    theta, theta_dot : (..., 3) rad, rad/s.

    Returns
    -------
    (..., 3, 3).
    """
    t, td = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    ca, sa = np.cos(t[..., 0]), np.sin(t[..., 0])
    cb, sb = np.cos(t[..., 1]), np.sin(t[..., 1])
    da, db = td[..., 0], td[..., 1]
    return _mat3(((0.0, 0.0, cb * db),
                  (0.0, -sa * da, -ca * cb * da + sa * sb * db),
                  (0.0, ca * da, -sa * cb * da - ca * sb * db)), np.broadcast_shapes(t.shape, td.shape)[:-1])


def A_ddot(theta: ArrayLike, theta_dot: ArrayLike, theta_ddot: ArrayLike) -> np.ndarray:
    """Second time derivative Ä of eq 22's A, so that ω̈ = A·θ⃛ + 2·Ȧ·θ̈ + Ä·θ̇.

    Parameters
    ----------
    theta, theta_dot, theta_ddot : (..., 3) rad, rad/s, rad/s².

    Returns
    -------
    (..., 3, 3).
    """
    t = np.asarray(theta, dtype=float)
    td, tdd = np.asarray(theta_dot, dtype=float), np.asarray(theta_ddot, dtype=float)
    ca, sa = np.cos(t[..., 0]), np.sin(t[..., 0])
    cb, sb = np.cos(t[..., 1]), np.sin(t[..., 1])
    da, db, dda, ddb = td[..., 0], td[..., 1], tdd[..., 0], tdd[..., 1]
    sq = da * da + db * db
    return _mat3(((0.0, 0.0, -sb * db * db + cb * ddb),
                  (0.0, -ca * da * da - sa * dda,
                   sa * cb * sq + 2 * ca * sb * da * db - ca * cb * dda + sa * sb * ddb),
                  (0.0, -sa * da * da + ca * dda,
                   -ca * cb * sq + 2 * sa * sb * da * db - sa * cb * dda - ca * sb * ddb)),
                 np.broadcast_shapes(t.shape, td.shape, tdd.shape)[:-1])


# ===================================================================== motion
@dataclasses.dataclass(frozen=True, eq=False)
class ObjectMotion:
    """Object COM and orientation state at n samples, all in F_0 (eqs 19-21).

    Attributes
    ----------
    s : (n,) path parameter.
    r, rd, rdd, rddd : (n, 3) COM position (m), velocity, acceleration, jerk.
    theta : (n, 3) XYZ Euler angles, rad.
    R : (n, 3, 3) orientation of F_b in F_0.
    omega, omegad, omegadd : (n, 3) angular velocity (rad/s), acceleration, and its derivative.
    """

    s: np.ndarray
    r: np.ndarray
    rd: np.ndarray
    rdd: np.ndarray
    rddd: np.ndarray
    theta: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    omegad: np.ndarray
    omegadd: np.ndarray

    @property
    def n(self) -> int:
        """Number of samples of the motion (eqs 19-21)."""
        return int(self.r.shape[0])

    @classmethod
    def at_rest(cls, r: ArrayLike, theta: ArrayLike, s: ArrayLike | None = None) -> ObjectMotion:
        """The object held still at poses (r (n,3), θ (n,3)): all derivatives zero (eq 1 at rest)."""
        r_ = np.atleast_2d(np.asarray(r, dtype=float))
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        r_, th = np.broadcast_arrays(r_, th)
        z = np.zeros_like(r_)
        s_ = np.zeros(r_.shape[0]) if s is None else np.broadcast_to(np.asarray(s, dtype=float), r_.shape[:1])
        return cls(s=s_, r=r_, rd=z, rdd=z, rddd=z, theta=th, R=rot_xyz(th), omega=z, omegad=z, omegadd=z)


# ===================================================================== path
def _clamped_uniform_knots(count: int, degree: int) -> np.ndarray:
    inner = np.linspace(0.0, 1.0, count - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def _points(v: Any, where: str) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or not v:
        raise ConfigError(where, "must be a non-empty list of [x, y, z] triples")
    for i, p in enumerate(v):
        if not isinstance(p, (list, tuple)) or len(p) != 3:
            raise ConfigError(f"{where}[{i}]", f"must be a list of 3 numbers, got {p!r}")
        for x in p:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise ConfigError(f"{where}[{i}]", f"must hold numbers, got {type(x).__name__} {x!r}")
            if not (-sys.float_info.max <= x <= sys.float_info.max):  # NaN, inf, or an int beyond float range
                raise ConfigError(f"{where}[{i}]", f"must be finite, got {x!r:.40}")
    return np.array(v, dtype=float)


class Path:
    """B-spline path of the object COM r(s) and Euler angles θ(s), s ∈ [0, 1] (eq 18).

    ``s`` outside [0, 1] is clipped: past its ends the path holds its end pose and the
    end derivatives, which is what a controller running beyond t_e needs.

    Parameters
    ----------
    position_control_points : (m+1, 3) p_j, m, in F_0.
    angle_control_points : (m+1, 3) o_j, rad.
    degree : d ≥ 1, d < m+1.
    knots : (m+d+2,) non-decreasing, clamped to [0, 1]; None = clamped uniform.
    name : label of the motion (e.g. "6d1").
    source : where it came from, for error messages.

    Raises
    ------
    ConfigError
        Naming the key that is inconsistent (counts, degree, knots, finiteness).
    """

    def __init__(self, position_control_points: ArrayLike, angle_control_points: ArrayLike, degree: int = 4,
                 knots: ArrayLike | None = None, name: str = "path", source: str = "<dict>") -> None:
        p = np.array(position_control_points, dtype=float)
        o = np.array(angle_control_points, dtype=float)
        where = "" if source == "<dict>" else f"{source}: "
        for key, arr in (("position_control_points", p), ("angle_control_points", o)):
            if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
                raise ConfigError(key, f"{where}must be a non-empty list of [x, y, z] triples")
            if not np.all(np.isfinite(arr)):
                raise ConfigError(key, f"{where}must be finite (no NaN/inf)")
        if o.shape[0] != p.shape[0]:
            raise ConfigError("angle_control_points", f"{where}has {o.shape[0]} points but "
                              f"position_control_points has {p.shape[0]}; give the same count")
        count = p.shape[0]
        if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)):
            raise ConfigError("degree", f"{where}must be an integer, got {type(degree).__name__} {degree!r}")
        if not 1 <= degree < count:
            raise ConfigError("degree", f"{where}must satisfy 1 <= degree < number of control points ({count}), "
                              f"got {degree}; lower the degree or add control points")
        degree = int(degree)
        if knots is None:
            t = _clamped_uniform_knots(count, degree)
        else:
            try:
                t = np.array(knots, dtype=float)
            except (OverflowError, TypeError, ValueError):
                raise ConfigError("knots", f"{where}must be a list of finite numbers or null") from None
            if t.ndim != 1 or t.size != count + degree + 1:
                raise ConfigError("knots", f"{where}must have {count + degree + 1} entries "
                                  f"(control points + degree + 1), got {t.size}; or give null for clamped uniform")
            if not np.all(np.isfinite(t)):
                raise ConfigError("knots", f"{where}must be finite")
            if np.any(np.diff(t) < 0):
                raise ConfigError("knots", f"{where}must be non-decreasing; sort them, or give null (clamped uniform)")
            if np.any(t[: degree + 1] != 0.0) or np.any(t[-degree - 1:] != 1.0):
                raise ConfigError("knots", f"{where}must be clamped: the first and last {degree + 1} knots "
                                  "must equal 0 and 1")
            if np.any(t[degree + 1: count] >= 1.0) or np.any(t[degree + 1: count] <= 0.0):
                raise ConfigError("knots", f"{where}interior knots must lie strictly inside (0, 1)")
            most = max(1, degree - 2)  # BSpline derivative k exists iff multiplicity <= degree - k + 1, k <= 3
            _, mult = np.unique(t[degree + 1: count], return_counts=True)
            if mult.size and mult.max() > most:
                raise ConfigError("knots", f"{where}an interior knot repeated {mult.max()} times leaves the path's "
                                  f"derivatives up to order {min(degree, 3)} undefined; repeat each at most {most} "
                                  "time(s)")
        self.name = str(name)
        self.source = source
        self.degree = degree
        self.knots = t
        self.position_control_points = p
        self.angle_control_points = o
        # One 6-column spline: r and θ share the basis, so each derivative order is one evaluation.
        spline = BSpline(t, np.hstack([p, o]), degree, extrapolate=False)
        self._splines = [spline] + [spline.derivative(k) for k in range(1, min(degree, 3) + 1)]

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "<dict>") -> Path:
        """Build from the path YAML structure (eq 18's control points and knots)."""
        if not isinstance(d, Mapping):
            raise ConfigError(source, "a path file must be a mapping with keys " + ", ".join(_KEYS))
        for key in d:
            if key not in _KEYS:
                raise ConfigError(key, f"unknown key in {source}; allowed: {', '.join(_KEYS)}")
        for key, required in _KEYS.items():
            if required and key not in d:
                raise ConfigError(key, f"missing key in {source}; add it (config/paths/*.yaml show the format)")
        if not isinstance(d["name"], str):
            raise ConfigError("name", f"must be a string, got {type(d['name']).__name__}")
        p = _points(d["position_control_points"], "position_control_points")
        o = _points(d["angle_control_points"], "angle_control_points")
        knots = d.get("knots")
        if knots is not None and (not isinstance(knots, (list, tuple)) or any(
                isinstance(k, bool) or not isinstance(k, (int, float)) for k in knots)):
            raise ConfigError("knots", "must be a list of numbers or null")
        return cls(p, o, degree=d["degree"], knots=knots, name=d["name"], source=source)

    @classmethod
    def from_yaml(cls, file: str | os.PathLike) -> Path:
        """Load a path YAML file (eq 18)."""
        return cls.from_dict(read_yaml(file, "path"), source=os.fspath(file))

    def to_dict(self) -> dict[str, Any]:
        """The path YAML structure with explicit knots (round-trips through ``from_dict``; eq 18)."""
        return {
            "name": self.name,
            "degree": self.degree,
            "position_control_points": self.position_control_points.tolist(),
            "angle_control_points": self.angle_control_points.tolist(),
            "knots": self.knots.tolist(),
        }

    # ----------------------------------------------------------------- evaluation
    def _eval(self, s: ArrayLike, order: int) -> np.ndarray:
        if order not in (0, 1, 2, 3):
            raise ValueError(f"derivative order must be 0..3, got {order}")
        ss = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, 1.0)
        if order >= len(self._splines):
            return np.zeros((ss.size, 6))
        return self._splines[order](ss.ravel())

    def r(self, s: ArrayLike, order: int = 0) -> np.ndarray:
        """COM position r(s) or its ``order``-th s-derivative, (n, 3), m, in F_0 (eq 18a)."""
        return self._eval(s, order)[:, :3]

    def theta(self, s: ArrayLike, order: int = 0) -> np.ndarray:
        """Euler angles θ(s) or their ``order``-th s-derivative, (n, 3), rad (eq 18b)."""
        return self._eval(s, order)[:, 3:]

    def length(self, samples: int = 2001) -> float:
        """Arc length of r(s) over [0, 1], m (trapezoidal on ``samples`` points; eq 18a)."""
        s = np.linspace(0.0, 1.0, samples)
        speed = np.linalg.norm(self.r(s, 1), axis=1)
        return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(s)))

    def motion(self, s: ArrayLike, sd: ArrayLike, sdd: ArrayLike, sddd: ArrayLike | None = None) -> ObjectMotion:
        """Object motion for the motion law (s, ṡ, s̈, s⃛) by the chain rule (eqs 19-21).

        r⃛ = r'''ṡ³ + 3r''ṡs̈ + r's⃛ and ω̈ = A·θ⃛ + 2Ȧ·θ̈ + Ä·θ̇ extend eqs 19-21 to third order;
        ``sddd=None`` means s⃛ = 0. ``sd``/``sdd``/``sddd`` broadcast against ``s`` (n,).

        Returns
        -------
        ObjectMotion with n samples.
        """
        ss = np.atleast_1d(np.asarray(s, dtype=float)).ravel()
        n = ss.size
        v1 = np.broadcast_to(np.asarray(sd, dtype=float), (n,))[:, None]
        v2 = np.broadcast_to(np.asarray(sdd, dtype=float), (n,))[:, None]
        v3 = np.zeros((n, 1)) if sddd is None else np.broadcast_to(np.asarray(sddd, dtype=float), (n,))[:, None]
        x0, x1, x2, x3 = (self._eval(ss, k) for k in range(4))
        xd = x1 * v1
        xdd = x2 * v1 ** 2 + x1 * v2
        xddd = x3 * v1 ** 3 + 3.0 * x2 * v1 * v2 + x1 * v3
        th, thd, thdd, thddd = x0[:, 3:], xd[:, 3:], xdd[:, 3:], xddd[:, 3:]
        a = A_matrix(th)
        ad = A_dot(th, thd)
        add = A_ddot(th, thd, thdd)
        omega = np.einsum("nij,nj->ni", a, thd)
        omegad = np.einsum("nij,nj->ni", a, thdd) + np.einsum("nij,nj->ni", ad, thd)
        omegadd = (np.einsum("nij,nj->ni", a, thddd) + 2.0 * np.einsum("nij,nj->ni", ad, thdd)
                   + np.einsum("nij,nj->ni", add, thd))
        return ObjectMotion(s=ss, r=x0[:, :3], rd=xd[:, :3], rdd=xdd[:, :3], rddd=xddd[:, :3], theta=th,
                            R=rot_xyz(th), omega=omega, omegad=omegad, omegadd=omegadd)

    def __repr__(self) -> str:
        return (f"Path(name={self.name!r}, degree={self.degree}, "
                f"control_points={self.position_control_points.shape[0]}, source={self.source!r})")


def load_path(file: str | os.PathLike) -> Path:
    """Load a path YAML file (eq 18); same as ``Path.from_yaml``."""
    return Path.from_yaml(file)


def available_motions() -> list[str]:
    """Names of the shipped paths in config/paths (eq 18 control points)."""
    return sorted(p.stem for p in config_path("paths").glob("*.yaml"))


def motion_path(name: str) -> Path:
    """The shipped path ``config/paths/<name>.yaml`` (eq 18), e.g. ``motion_path("6d1")``.

    Raises
    ------
    ConfigError
        When no such path is shipped; the message lists the available ones.
    """
    names = available_motions()
    if name not in names:
        raise ConfigError("motion", f"unknown motion {name!r}; available: {', '.join(names) or '(none)'}")
    return Path.from_yaml(config_path("paths", f"{name}.yaml"))
