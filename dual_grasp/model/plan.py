"""The plan: one result type, one JSON writer (schema ``dual_grasp.plan/1``, docs/design.md).

A :class:`Plan` is what the planner returns and what the controllers execute: the optimal
motion law and squeeze sampled on a uniform time grid (at most 4 ms), with everything a
controller or an analysis needs to use it without the scene or path files.

A robust plan records ``extras.robust = true``, the set it holds (``extras.uncertainty``, as
:meth:`UncertaintySet.to_dict`) and its re-check (``extras.robust_check``); extras travel in the
GraspPlan message's ``extras_json``, and plans without them (older ones) read as not robust.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import FRICTION_MODELS
from dual_grasp.model.uncertainty_set import RANGES, UncertaintySet

SCHEMA = "dual_grasp.plan/1"
FP_MODES = ("constant", "variable")
SIDES = ("left", "right")
_FLOAT_MAX = sys.float_info.max


@dataclass(frozen=True)
class SolverStats:
    """What the optimiser did: name, status, iterations, wall time, resolution."""

    name: str
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    intervals: int
    build_time_s: float = 0.0
    t_lb: float | None = None  # jerk-free lower bound on t_e (k1 = 0), when computed


@dataclass(frozen=True)
class PlanParams:
    """The scene parameters the plan was made with (``params`` in plan.json)."""

    mass: float
    inertia: np.ndarray  # (3, 3) kg m^2 about B in F_b
    mu: float
    mu_star: float
    contact_radius: float
    width: float
    e_x: float
    e_y: float
    R_bl: np.ndarray  # (3, 3) columns = F_l axes in F_b
    fp_min: float
    fp_max: float
    qd_max: np.ndarray  # (6,) rad/s
    u_max: np.ndarray  # (2,) [s^-3, N s^-3]
    k1: float
    k2: float
    g: float
    friction_model: str


@dataclass(frozen=True)
class RobotFrames:
    """Base pose in F_0 and flange→palm transform of one robot, both (4, 4)."""

    base: np.ndarray
    tool: np.ndarray


# Sample arrays, in plan.json order, with their trailing shape: () per-sample scalar, (k,) vector.
SAMPLE_FIELDS: dict[str, tuple[int, ...]] = {
    "t": (), "s": (), "sd": (), "sdd": (), "sddd": (),
    "f_p": (), "fpd": (), "fpdd": (),
    "r": (3,), "rd": (3,), "rdd": (3,), "theta": (3,), "omega": (3,), "omegad": (3,),
    "q_left": (6,), "q_right": (6,), "qd_left": (6,), "qd_right": (6,),
    "f_left": (3,), "f_right": (3,), "t_left_N": (), "t_right_N": (),
}  # fmt: skip


@dataclass(frozen=True)
class PlanSamples:
    """The plan on a uniform time grid; every array has n rows (shapes in SAMPLE_FIELDS).

    ``f_left``/``f_right`` are the contact forces projected on F_l (eq 11), ``t_*_N`` the
    torsions about the contact normals; ``q``/``qd`` the joint trajectories of both robots.
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    sddd: np.ndarray
    f_p: np.ndarray
    fpd: np.ndarray
    fpdd: np.ndarray
    r: np.ndarray
    rd: np.ndarray
    rdd: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    omegad: np.ndarray
    q_left: np.ndarray
    q_right: np.ndarray
    qd_left: np.ndarray
    qd_right: np.ndarray
    f_left: np.ndarray
    f_right: np.ndarray
    t_left_N: np.ndarray
    t_right_N: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass(frozen=True)
class Plan:
    """A time- and force-optimal grasp plan (the result of ``plan_grasp``)."""

    motion: str
    fp_mode: str
    t_e: float
    objective: float
    solver: SolverStats
    params: PlanParams
    robots: dict[str, RobotFrames]
    path: dict[str, Any]
    samples: PlanSamples
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def robust(self) -> bool:
        """True when the plan holds every box of :attr:`uncertainty` (``extras.robust``)."""
        return bool(self.extras.get("robust", False))

    @property
    def uncertainty(self) -> UncertaintySet | None:
        """The set a robust plan holds (``extras.uncertainty``), None for a plan of one box."""
        u = self.extras.get("uncertainty")
        return None if u is None else UncertaintySet.from_dict(u)

    @property
    def dt(self) -> float:
        """Sample period (s) of the uniform grid."""
        t = self.samples.t
        return float(t[1] - t[0]) if len(t) > 1 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of schema ``dual_grasp.plan/1``."""
        return {
            "schema": SCHEMA,
            "motion": self.motion,
            "fp_mode": self.fp_mode,
            "t_e": self.t_e,
            "objective": self.objective,
            "solver": dataclasses.asdict(self.solver),
            "params": plain_data(dataclasses.asdict(self.params)),
            "robots": {k: {"base": v.base.tolist(), "tool": v.tool.tolist()} for k, v in self.robots.items()},
            "path": plain_data(self.path),
            "samples": {k: getattr(self.samples, k).tolist() for k in SAMPLE_FIELDS},
            "extras": plain_data(self.extras),
        }

    def write_json(self, file: str | os.PathLike[str]) -> None:
        """Write plan.json atomically (a half-written plan is never left behind)."""
        tmp = f"{os.fspath(file)}.tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, separators=(",", ":"))
        os.replace(tmp, file)

    @classmethod
    def from_dict(cls, d: Any, source: str = "<plan>") -> Plan:
        """Parse and validate a plan dict; raises ConfigError naming the offending key."""
        if not isinstance(d, dict):
            raise ConfigError(source, "a plan must be a JSON object")
        if d.get("schema") != SCHEMA:
            raise ConfigError("schema", f"expected {SCHEMA!r}, got {d.get('schema')!r}")
        fp_mode = _get(d, "fp_mode", str)
        if fp_mode not in FP_MODES:
            raise ConfigError("fp_mode", f"must be one of {FP_MODES}, got {fp_mode!r}")
        solver = _get(d, "solver", dict)
        try:
            stats = SolverStats(**solver)
        except TypeError as exc:
            raise ConfigError("solver", f"bad solver record ({exc})") from None
        p = _get(d, "params", dict)
        params = PlanParams(**{f.name: _param(p, f.name) for f in dataclasses.fields(PlanParams)})
        if params.friction_model not in FRICTION_MODELS:
            raise ConfigError("params.friction_model", f"must be one of {', '.join(FRICTION_MODELS)}")
        robots_d = _get(d, "robots", dict)
        robots = {}
        for side in SIDES:
            r = robots_d.get(side)
            if not isinstance(r, dict):
                raise ConfigError(f"robots.{side}", "missing robot record with 'base' and 'tool'")
            robots[side] = RobotFrames(
                base=_array(r.get("base"), (4, 4), f"robots.{side}.base"),
                tool=_array(r.get("tool"), (4, 4), f"robots.{side}.tool"),
            )
        samples = parse_samples(_get(d, "samples", dict))
        t_e = _finite(d.get("t_e"), "t_e")
        extras = d.get("extras") or {}
        if not isinstance(extras, dict):
            raise ConfigError("extras", f"must be an object, got {type(extras).__name__}")
        _check_robust(extras)
        return cls(
            motion=_get(d, "motion", str),
            fp_mode=fp_mode,
            t_e=t_e,
            objective=_finite(d.get("objective"), "objective"),
            solver=stats,
            params=params,
            robots=robots,
            path=_get(d, "path", dict),
            samples=samples,
            extras=extras,
        )

    @classmethod
    def read_json(cls, file: str | os.PathLike[str]) -> Plan:
        """Read plan.json written by :meth:`write_json`."""
        try:
            with open(file, encoding="utf-8") as fh:
                d = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(os.fspath(file), f"cannot read plan ({exc})") from None
        return cls.from_dict(d, os.fspath(file))


def parse_samples(d: dict[str, Any]) -> PlanSamples:
    """Validate sample arrays: all present, finite, equal length, t uniform and increasing."""
    arrays: dict[str, np.ndarray] = {}
    n = None
    for name, tail in SAMPLE_FIELDS.items():
        if name not in d:
            raise ConfigError(f"samples.{name}", "missing sample array")
        a = np.asarray(d[name], dtype=float) if _is_numeric_list(d[name]) else None
        if a is None or a.ndim != 1 + len(tail) or a.shape[1:] != tail:
            raise ConfigError(f"samples.{name}", f"must be an array of shape (n{''.join(f', {k}' for k in tail)})")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"samples.{name}", "contains NaN or inf")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise ConfigError(f"samples.{name}", f"has {a.shape[0]} rows, samples.t has {n}")
        arrays[name] = a
    t = arrays["t"]
    if n is None or n < 2:
        raise ConfigError("samples.t", "a plan needs at least 2 samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ConfigError("samples.t", "time must be strictly increasing")
    if np.ptp(dt) > 1e-6 * max(1.0, float(dt.mean())):
        raise ConfigError("samples.t", "time grid must be uniform")
    if dt.mean() > 0.004 + 1e-9:
        raise ConfigError("samples.t", f"sample period {dt.mean() * 1e3:.2f} ms exceeds 4 ms")
    return PlanSamples(**arrays)


def _is_numeric_list(x: Any) -> bool:
    try:
        np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return False
    return isinstance(x, list | tuple | np.ndarray)


def _get(d: dict[str, Any], key: str, typ: type) -> Any:
    if key not in d:
        raise ConfigError(key, "missing")
    v = d[key]
    if not isinstance(v, typ):
        raise ConfigError(key, f"must be {typ.__name__}, got {type(v).__name__}")
    return v


def _finite(v: Any, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not -_FLOAT_MAX <= v <= _FLOAT_MAX:
        raise ConfigError(key, f"must be a finite number, got {v!r:.40}")
    return float(v)


def _array(v: Any, shape: tuple[int, ...], key: str) -> np.ndarray:
    if not _is_numeric_list(v):
        raise ConfigError(key, f"must be a numeric array of shape {shape}")
    a = np.asarray(v, dtype=float)
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ConfigError(key, f"must be a finite array of shape {shape}")
    return a


def _check_robust(extras: dict[str, Any]) -> None:
    """``extras.robust`` a bool and ``extras.uncertainty`` a set of finite [lo, hi] ranges, when present."""
    if not isinstance(extras.get("robust", False), bool):
        raise ConfigError("extras.robust", f"must be true or false, got {extras['robust']!r:.40}")
    u = extras.get("uncertainty")
    if u is None:
        return
    if not isinstance(u, dict):
        raise ConfigError("extras.uncertainty", "must be an object with the set's ranges")
    for key in RANGES:
        lo, hi = _array(u.get(key), (2,), f"extras.uncertainty.{key}")
        if lo > hi:
            raise ConfigError(f"extras.uncertainty.{key}", f"the range [{lo:g}, {hi:g}] is inverted")
    _finite(u.get("tracking_error"), "extras.uncertainty.tracking_error")


_PARAM_SHAPES = {"inertia": (3, 3), "R_bl": (3, 3), "qd_max": (6,), "u_max": (2,)}


def _param(p: dict[str, Any], name: str) -> Any:
    key = f"params.{name}"
    if name not in p:
        raise ConfigError(key, "missing")
    if name == "friction_model":
        return _get(p, name, str)
    if name in _PARAM_SHAPES:
        return _array(p[name], _PARAM_SHAPES[name], key)
    return _finite(p[name], key)


def plain_data(x: Any) -> Any:
    """``x`` with numpy arrays/scalars replaced by lists/floats (for JSON and YAML)."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, dict):
        return {k: plain_data(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain_data(v) for v in x]
    return x
