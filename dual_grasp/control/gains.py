"""Admittance gains and phase timings of one controller, loaded from ``config/admittance.yaml``.

Each gain is declared once in :data:`GAINS` (YAML key, attribute, type, shipped value, unit, range,
meaning); the loader, the checks of :class:`AdmittanceGains` and their error texts all read it, so an
error names the key as written in the YAML file and says what value is allowed.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model.palms import TOOL_MASS
from dual_grasp.resources import config_path, read_yaml

Kind = Literal["number", "diagonal", "pair"]
"""How a gain is written and stored: a number (float); the diagonal of a 3×3 matrix in the palm frame,
3 numbers (read-only (3,) array); 2 numbers (tuple)."""

_LENGTH = {"number": 0, "diagonal": 3, "pair": 2}
_TYPE_TEXT = {"number": "a finite number {range}", "diagonal": "a list of 3 finite numbers [x, y, z], each {range}",
              "pair": "a list of 2 finite numbers, each {range}"}


@dataclass(frozen=True)
class Gain:
    """Declaration of one gain.

    Attributes
    ----------
    key : YAML key, dotted inside a section (``translational.M``).
    attr : attribute of :class:`AdmittanceGains`.
    kind : how it is written and stored (:data:`Kind`).
    default : shipped value (number, or a tuple of 3 or 2 numbers).
    unit : SI unit(s), as the YAML comments write them.
    minimum : every number must be above it (``strict``) or at least it.
    strict : True: > minimum; False: ≥ minimum.
    description : what it does.
    """

    key: str
    attr: str
    kind: Kind
    default: float | tuple[float, ...]
    unit: str
    minimum: float
    strict: bool
    description: str

    @property
    def range_text(self) -> str:
        """The allowed range, e.g. ``"> 0"``."""
        return f"{'>' if self.strict else '>='} {self.minimum:g}"

    def error(self, problem: str) -> ConfigError:
        """A ConfigError naming :attr:`key`: ``problem``, then what the value must be."""
        shipped = list(self.default) if isinstance(self.default, tuple) else self.default
        must = _TYPE_TEXT[self.kind].format(range=self.range_text)
        unit = "" if self.unit == "1" else f" in {self.unit}"
        return ConfigError(self.key, f"{problem}; must be {must}{unit} ({self.description}); "
                                     f"shipped value: {shipped}")

    def convert(self, value: Any) -> float | np.ndarray | tuple[float, ...]:
        """``value`` checked and stored as :attr:`kind` says; ConfigError naming :attr:`key` if it is not valid."""
        n = _LENGTH[self.kind]
        if n == 0:
            if not _is_number(value):
                raise self.error(f"got {value!r}")
            items = [value]
        else:
            if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray) or len(value) != n:
                raise self.error(f"got {value!r}")
            items = list(value)
            if not all(_is_number(x) for x in items):
                raise self.error(f"got {value!r}")
        vals = [float(x) for x in items]
        if not all(math.isfinite(x) and (x > self.minimum if self.strict else x >= self.minimum) for x in vals):
            raise self.error(f"got {value!r}")
        if self.kind == "number":
            return vals[0]
        if self.kind == "pair":
            return tuple(vals)
        a = np.array(vals)
        a.setflags(write=False)
        return a


def _is_number(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


GAINS: tuple[Gain, ...] = (
    Gain("translational.M", "M_t", "diagonal", (200.0, 200.0, 50.0), "kg", 0.0, True,
         "virtual mass of eq 31a (eq 33a), palm frame: x, y tangential, z = palm normal"),
    Gain("translational.D", "D_t", "diagonal", (2400.0, 2400.0, 3600.0), "N s/m", 0.0, False,
         "virtual damping of eq 31a (eq 33c)"),
    Gain("translational.K", "K_t", "diagonal", (500.0, 500.0, 100.0), "N/m", 0.0, False,
         "virtual stiffness of eq 31a (eq 33e)"),
    Gain("rotational.M", "M_r", "diagonal", (15.0, 15.0, 15.0), "kg m^2", 0.0, True,
         "virtual inertia of eq 31b (eq 33b)"),
    Gain("rotational.D", "D_r", "diagonal", (1200.0, 1200.0, 1200.0), "N m s/rad", 0.0, False,
         "virtual damping of eq 31b (eq 33d)"),
    Gain("rotational.K", "K_r", "diagonal", (400.0, 400.0, 400.0), "N m/rad", 0.0, False,
         "virtual stiffness of the quaternion term of eq 32 (eq 33f)"),
    Gain("pose_feedback", "k_pose", "number", 20.0, "1/s", 0.0, True,
         "gain on the commanded-minus-measured palm pose added to the commanded twist"),
    Gain("presqueeze_time", "presqueeze_time", "number", 3.0, "s", 0.0, True,
         "pre-squeeze phase before s = 0: ramp, then settle"),
    Gain("squeeze_ramp_time", "squeeze_ramp_time", "number", 2.0, "s", 0.0, True,
         "ramp of the internal force 0 -> f_p(0) at the start of the pre-squeeze, at most presqueeze_time"),
    Gain("release_time", "release_time", "number", 1.0, "s", 0.0, True,
         "ramp of the internal force to 0 on release"),
    Gain("stale_timeout", "stale_timeout", "number", 0.020, "s", 0.0, True,
         "a joint-state or wrench input older than this is a fault"),
    Gain("start_tolerance", "start_tolerance", "pair", (0.005, 0.05), "m, rad", 0.0, True,
         "palm pose error allowed when the pre-squeeze starts"),
    Gain("slip_ratio", "slip_ratio", "number", 1.0, "1", 0.0, True,
         "measured |f_T| / (mu f_N) above which a palm counts as slipping"),
    Gain("detect_time", "detect_time", "number", 0.05, "s", 0.0, True,
         "how long slip or crushing must last before the controller reacts"),
    Gain("crush_margin", "crush_margin", "number", 5.0, "N", 0.0, True,
         "estimated internal force above the plan's fp_max by more than this is crushing"),
    Gain("ft_cutoff", "ft_cutoff", "number", 40.0, "Hz", 0.0, True,
         "corner of the first-order low-pass on both F/T readings (delay 1/(2 pi this) at low frequency)"),
    Gain("tool_mass", "tool_mass", "number", TOOL_MASS, "kg", 0.0, False,
         "mass below each F/T sensor (palm + pad): its inertia times the planned palm acceleration is added "
         "back to the readings (0: no compensation)"),
    Gain("halt_time", "halt_time", "number", 0.3, "s", 0.0, True,
         "fail-safe stop: the plan clock (or the last joint command) ramps linearly to rest in this"),
    Gain("partner_timeout", "partner_timeout", "number", 0.02, "s", 0.0, True,
         "the other controller silent (no command, no state) this long during a grasp is a fault"),
    Gain("handback_delay", "handback_delay", "number", 0.02, "s", 0.0, False,
         "the right controller stops a silent left arm this much later than partner_timeout, so that two "
         "controllers stalled together do not stop each other's arms"),
    Gain("tare_tolerance", "tare_tolerance", "number", 1.0, "N", 0.0, True,
         "F/T force at rest farther than this from the expected palm load is tared in software"),
    Gain("rest_limit", "rest_limit", "number", 12.0, "N", 0.0, True,
         "F/T force at rest farther than this from the expected palm load refuses the pre-squeeze"),
    Gain("sign_force", "sign_force", "number", 2.0, "N", 0.0, True,
         "pre-squeeze: a palm reading a normal force below -this while more is commanded is a sign fault"),
)
"""Every gain of ``admittance.yaml``, in file order."""

_BY_ATTR = {g.attr: g for g in GAINS}


def _shipped(attr: str) -> Any:
    return _BY_ATTR[attr].default


@dataclass(frozen=True)
class AdmittanceGains:
    """Gains of eq 31 (the paper's values are eq 33) and the controller's timings (declared in :data:`GAINS`).

    Defaults are the shipped values; every value is checked on construction (also by
    ``dataclasses.replace``), a ConfigError naming its YAML key.

    Attributes
    ----------
    M_t, D_t, K_t : (3,) kg, N s/m, N/m — translational admittance, palm frame (eq 31a).
    M_r, D_r, K_r : (3,) kg m², N m s/rad, N m/rad — rotational admittance, palm frame (eq 31b).
    k_pose : 1/s, feedback gain of the commanded-minus-measured palm pose into the commanded twist
        (YAML ``pose_feedback``).
    presqueeze_time : s, pre-squeeze duration before s = 0.
    squeeze_ramp_time : s, duration of the 0 → f_p(0) ramp at the start of the pre-squeeze.
    release_time : s, duration of the f_p → 0 ramp on release.
    stale_timeout : s, age above which a joint-state or wrench input is a fault.
    start_tolerance : (2,) [m, rad], palm pose error allowed when the pre-squeeze starts.
    slip_ratio : 1, measured |f_T|/(μ|f_N|) above which a palm counts as slipping.
    detect_time : s, how long slipping or crushing must last before the controller reacts.
    crush_margin : N, measured internal force above the plan's fp_max by more than this is crushing.
    ft_cutoff : Hz, corner frequency of the F/T low-pass (:mod:`~dual_grasp.control.filter`).
    tool_mass : kg, mass below each F/T sensor (palm + pad), whose inertia the readings carry
        (:func:`~dual_grasp.model.palms.tool_inertia`).
    halt_time : s, duration of a fail-safe stop (the UR protective stop's ``stop_time``).
    partner_timeout : s, silence of the other controller's state that is a fault.
    handback_delay : s, the right controller waits this much longer than ``partner_timeout`` before it stops a
        silent left arm through its driver (the left controller stops a silent right arm at once): when both were
        stalled together, the left one's stop (or its messages) reaches the right one first, and only one arm is
        stopped; two arms braking on their own would let the box fall (docs/robustness.md row 13).
    tare_tolerance, rest_limit : N, F/T force at rest off the expected load: tared above the first,
        the start refused above the second.
    sign_force : N, a normal force this far the wrong way during the pre-squeeze is a sign fault.
    """

    M_t: np.ndarray = _shipped("M_t")
    D_t: np.ndarray = _shipped("D_t")
    K_t: np.ndarray = _shipped("K_t")
    M_r: np.ndarray = _shipped("M_r")
    D_r: np.ndarray = _shipped("D_r")
    K_r: np.ndarray = _shipped("K_r")
    k_pose: float = _shipped("k_pose")
    presqueeze_time: float = _shipped("presqueeze_time")
    squeeze_ramp_time: float = _shipped("squeeze_ramp_time")
    release_time: float = _shipped("release_time")
    stale_timeout: float = _shipped("stale_timeout")
    start_tolerance: tuple[float, float] = _shipped("start_tolerance")
    slip_ratio: float = _shipped("slip_ratio")
    detect_time: float = _shipped("detect_time")
    crush_margin: float = _shipped("crush_margin")
    ft_cutoff: float = _shipped("ft_cutoff")
    tool_mass: float = _shipped("tool_mass")
    halt_time: float = _shipped("halt_time")
    partner_timeout: float = _shipped("partner_timeout")
    handback_delay: float = _shipped("handback_delay")
    tare_tolerance: float = _shipped("tare_tolerance")
    rest_limit: float = _shipped("rest_limit")
    sign_force: float = _shipped("sign_force")

    def __post_init__(self) -> None:
        for g in GAINS:
            object.__setattr__(self, g.attr, g.convert(getattr(self, g.attr)))
        if self.squeeze_ramp_time > self.presqueeze_time:
            raise ConfigError("squeeze_ramp_time", f"must not exceed presqueeze_time = {self.presqueeze_time} s; "
                                                   f"lower squeeze_ramp_time or raise presqueeze_time")


def gains_from_dict(d: Any) -> AdmittanceGains:
    """Validate the YAML structure of ``admittance.yaml`` into gains; ConfigError names the bad key.

    Every key of :data:`GAINS` is required (``translational.M`` is key ``M`` of the mapping
    ``translational``); unknown keys are errors.
    """
    sections: dict[str, list[str]] = {}
    for g in GAINS:
        if "." in g.key:
            part, sub = g.key.split(".")
            sections.setdefault(part, []).append(sub)
    top = [g.key.split(".")[0] for g in GAINS]
    allowed = ", ".join(dict.fromkeys(top))
    if not isinstance(d, dict):
        raise ConfigError("<root>", f"must be a mapping with the keys {allowed}")
    for key in d:
        if key not in top:
            raise ConfigError(str(key), f"unknown key; allowed: {allowed}")
    for part, subs in sections.items():
        sec = d.get(part)
        if not isinstance(sec, dict):
            raise ConfigError(part, f"missing or not a mapping; must have the keys {', '.join(subs)}")
        for sub in sec:
            if sub not in subs:
                raise ConfigError(f"{part}.{sub}", f"unknown key; allowed in {part}: {', '.join(subs)}")
    values = {}
    for g in GAINS:
        part, _, sub = g.key.rpartition(".")
        sec = d[part] if part else d
        if sub not in sec:
            raise g.error("missing key")
        values[g.attr] = sec[sub]
    return AdmittanceGains(**values)


def load_gains(path: str | os.PathLike[str] | None = None) -> AdmittanceGains:
    """Load ``admittance.yaml`` (``None``: the shipped ``config/admittance.yaml``)."""
    file = config_path("admittance.yaml") if path is None else path
    return gains_from_dict(read_yaml(file, "gains"))
