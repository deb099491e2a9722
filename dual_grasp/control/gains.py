"""Admittance gains and phase timings of one controller, loaded from ``config/admittance.yaml``."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from dual_grasp.errors import ConfigError
from dual_grasp.resources import config_path


@dataclass(frozen=True)
class AdmittanceGains:
    """Gains of eq 31 (the paper's values are eq 33) and the controller's timings.

    Attributes
    ----------
    M_t, D_t, K_t : (3,) kg, N s/m, N/m — translational admittance, palm frame (eq 31a).
    M_r, D_r, K_r : (3,) kg m², N m s/rad, N m/rad — rotational admittance, palm frame (eq 31b).
    k_pose : 1/s, feedback gain of the commanded-minus-measured palm pose into the commanded twist.
    presqueeze_time : s, pre-squeeze duration before s = 0.
    squeeze_ramp_time : s, duration of the 0 → f_p(0) ramp at the start of the pre-squeeze.
    release_time : s, duration of the f_p → 0 ramp on release.
    stale_timeout : s, age above which a joint-state or wrench input is a fault.
    start_tolerance : (2,) [m, rad], palm pose error allowed when the pre-squeeze starts.
    slip_ratio : 1, measured |f_T|/(μ|f_N|) above which a palm counts as slipping.
    detect_time : s, how long slipping or crushing must last before the controller reacts.
    crush_margin : N, measured internal force above the plan's fp_max by more than this is crushing.
    """

    M_t: np.ndarray
    D_t: np.ndarray
    K_t: np.ndarray
    M_r: np.ndarray
    D_r: np.ndarray
    K_r: np.ndarray
    k_pose: float = 20.0
    presqueeze_time: float = 3.0
    squeeze_ramp_time: float = 2.0
    release_time: float = 1.0
    stale_timeout: float = 0.020
    start_tolerance: tuple[float, float] = (0.005, 0.05)
    slip_ratio: float = 1.0
    detect_time: float = 0.05
    crush_margin: float = 5.0

    def __post_init__(self) -> None:
        for name in ("M_t", "D_t", "K_t", "M_r", "D_r", "K_r"):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise ConfigError(_KEY[name], "must be 3 finite numbers")
            if np.any(a < 0) or (name[0] == "M" and np.any(a <= 0)):
                raise ConfigError(_KEY[name], "masses must be > 0, damping and stiffness >= 0")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        for name in ("k_pose", "presqueeze_time", "squeeze_ramp_time", "release_time", "stale_timeout",
                     "slip_ratio", "detect_time", "crush_margin"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise ConfigError(name, f"must be a finite number > 0, got {v}")
        if self.squeeze_ramp_time > self.presqueeze_time:
            raise ConfigError("squeeze_ramp_time", f"must not exceed presqueeze_time = {self.presqueeze_time} s")


_KEY = {"M_t": "translational.M", "D_t": "translational.D", "K_t": "translational.K",
        "M_r": "rotational.M", "D_r": "rotational.D", "K_r": "rotational.K"}
_SCALARS = ("pose_feedback", "presqueeze_time", "squeeze_ramp_time", "release_time", "stale_timeout",
            "slip_ratio", "detect_time", "crush_margin")


def gains_from_dict(d: Any) -> AdmittanceGains:
    """Validate the YAML structure of ``admittance.yaml`` into gains; ConfigError names the bad key."""
    expected = {"translational", "rotational", "start_tolerance", *_SCALARS}
    if not isinstance(d, dict):
        raise ConfigError("<root>", f"must be a mapping with keys {', '.join(sorted(expected))}")
    for key in d:
        if key not in expected:
            raise ConfigError(key, f"unknown key; allowed: {', '.join(sorted(expected))}")
    for key in expected:
        if key not in d:
            raise ConfigError(key, "missing key")
    mats = {}
    for part, suffix in (("translational", "t"), ("rotational", "r")):
        sec = d[part]
        if not isinstance(sec, dict) or set(sec) != {"M", "D", "K"}:
            raise ConfigError(part, "must have exactly the keys M, D, K (3 numbers each)")
        for k in "MDK":
            mats[f"{k}_{suffix}"] = _numbers(sec[k], f"{part}.{k}", 3)
    scal = {k: _numbers(d[k], k, None) for k in _SCALARS}
    tol = _numbers(d["start_tolerance"], "start_tolerance", 2)
    return AdmittanceGains(**mats, k_pose=scal["pose_feedback"], presqueeze_time=scal["presqueeze_time"],
                           squeeze_ramp_time=scal["squeeze_ramp_time"], release_time=scal["release_time"],
                           stale_timeout=scal["stale_timeout"], detect_time=scal["detect_time"],
                           crush_margin=scal["crush_margin"],
                           start_tolerance=(float(tol[0]), float(tol[1])), slip_ratio=scal["slip_ratio"])


def load_gains(path: str | os.PathLike[str] | None = None) -> AdmittanceGains:
    """Load ``admittance.yaml`` (``None``: the shipped ``config/admittance.yaml``)."""
    file = config_path("admittance.yaml") if path is None else path
    try:
        with open(file, encoding="utf-8") as fh:
            d = yaml.safe_load(fh)
    except OSError as exc:
        raise ConfigError(os.fspath(file), f"cannot read gains file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(os.fspath(file), f"not valid YAML ({str(exc).splitlines()[0]})") from None
    return gains_from_dict(d)


def _numbers(v: Any, key: str, n: int | None) -> Any:
    vals = v if n is not None else [v]
    if not isinstance(vals, list) or (n is not None and len(vals) != n):
        raise ConfigError(key, f"must be a list of {n} numbers")
    for x in vals:
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ConfigError(key, f"must be finite numbers, got {x!r}")
    return [float(x) for x in vals] if n is not None else float(v)
