"""The scene: box, palms, friction, limits, weights and robot bases, loaded from one YAML file.

Every value of docs/design.md's "Conventions" lives here once. Each parameter is declared once, as a
:class:`Param` in the metadata of its ``Scene`` field (YAML key, shape, unit, meaning, valid range
and why); that declaration drives the YAML loader, the validation and the error texts.
``load_scene`` is the only reader; ``Scene.with_overrides`` is the only way to change a value
afterwards, and both run the same validation, so a ``Scene`` that exists is physically meaningful.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import FRICTION_MODELS, torsional_mu
from dual_grasp.model.uncertainty_set import RANGES, UncertaintySet
from dual_grasp.resources import config_path, read_yaml

SIDES: tuple[str, str] = ("left", "right")

# The paper's right palm faces the left one: same x axis, z (and so y) reversed.
_FLIP_RIGHT = np.diag([1.0, -1.0, -1.0])

_FLOAT_MAX = sys.float_info.max


@dataclasses.dataclass(frozen=True)
class Param:
    """The one declaration of a scene parameter: drives the YAML loader, the validation and the error text.

    Every key is required in the YAML file (a scene is measured, not defaulted); ``null`` is
    accepted only where ``null`` says what it means.

    Attributes
    ----------
    key : dotted YAML key, e.g. ``"box.mass"``; every ``ConfigError`` about the value names it.
    shape : () for a number, (n,) or (n, m) for an array, None for a string.
    unit : SI unit as config/scene.yaml writes it ("1" when dimensionless, "" for a string).
    doc : what the value is (paper symbol and equation).
    gt, ge, le : valid range, value > gt, >= ge, <= le (each entry of an array); None = unbounded.
    why : why the range holds and what to give instead, appended to a range error.
    index : position in the YAML vector ``key`` when several fields share it (box.com_offset = [e_x, e_y]).
    null : what a YAML ``null`` means; None when ``null`` is an error.
    choices : the allowed strings (a registry, looked up live).
    """

    key: str
    shape: tuple[int, ...] | None
    unit: str
    doc: str
    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    why: str = ""
    index: int | None = None
    null: str | None = None
    choices: Mapping[str, Any] | None = None

    def range_text(self) -> str | None:
        """The valid range as the error text writes it ("> 0", ">= 0", "in (0, 1]"), None if unbounded."""
        if self.le is not None and (self.gt is not None or self.ge is not None):
            low = f"({self.gt:g}" if self.gt is not None else f"[{self.ge:g}"
            return f"in {low}, {self.le:g}]"
        if self.gt is not None:
            return f"> {self.gt:g}"
        if self.ge is not None:
            return f">= {self.ge:g}"
        return None if self.le is None else f"<= {self.le:g}"

    def in_range(self, value: np.ndarray | float) -> bool:
        """True when ``value`` (every entry of an array) lies in the declared range."""
        v = np.asarray(value)
        above = self.gt is None or bool(np.all(v > self.gt))
        at_or_above = self.ge is None or bool(np.all(v >= self.ge))
        at_or_below = self.le is None or bool(np.all(v <= self.le))
        return above and at_or_above and at_or_below

    def check(self, value: Any) -> None:
        """Raise ``ConfigError(key, ...)`` unless ``value`` is finite, in range and one of ``choices``."""
        if self.shape is None:
            if self.choices is not None and value not in self.choices:
                raise ConfigError(self.key, f"unknown value {value!r}; use one of {', '.join(sorted(self.choices))}"
                                            f"{': ' + self.why if self.why else ''}")
            return
        if not np.all(np.isfinite(value)):
            raise ConfigError(self.key, "must be finite (no NaN/inf)")
        if self.in_range(value):
            return
        unit = "" if self.unit == "1" else f" {self.unit}"
        got = value.tolist() if self.shape else value
        what = "every entry must be" if self.shape else "must be"
        raise ConfigError(self.key, f"{what} {self.range_text()}, got {got}{unit}{': ' + self.why if self.why else ''}")


def param(key: str, shape: tuple[int, ...] | None, unit: str, doc: str, **limits: Any) -> Any:
    """A required dataclass field carrying its :class:`Param` declaration (keywords as ``Param``)."""
    return dataclasses.field(metadata={"param": Param(key, shape, unit, doc, **limits)})


def _frozen(a: Any, shape: tuple[int, ...], key: str) -> np.ndarray:
    """A read-only float copy of ``a`` (so frozen dataclasses really are immutable); errors name ``key``."""
    try:
        arr = np.array(a, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(key, f"must be {'a number' if shape == () else 'numbers'}, got {type(a).__name__} "
                               f"{a!r:.40}") from None
    if arr.shape != shape:
        raise ConfigError(key, f"expected shape {shape}, got {arr.shape}; give a {'x'.join(map(str, shape))} array")
    arr.setflags(write=False)
    return arr


def translation_z(dz: float) -> np.ndarray:
    """Homogeneous transform translating by ``dz`` along z: the flange→palm tool placing E_j (eq 16).

    Returns
    -------
    (4, 4) array.
    """
    t = np.eye(4)
    t[2, 3] = dz
    return t


def is_rotation(r: np.ndarray, tol: float = 1e-6) -> bool:
    """True when ``r`` (3, 3) is orthonormal with determinant +1 (within ``tol``), as R_bl of eq 16 must be."""
    return r.shape == (3, 3) and np.allclose(r.T @ r, np.eye(3), atol=tol) and abs(np.linalg.det(r) - 1.0) < tol


def _check_side(side: str) -> None:
    if side not in SIDES:
        raise ConfigError("side", f"must be 'left' or 'right', got {side!r}")


# The keys of each robots.<side> block, relative to it; RobotSetup assembles base from base_xyz + rotation.
ROBOT_PARAMS: tuple[Param, ...] = (
    Param("base_xyz", (3,), "m", "position of the arm's DH frame 0 (UR base_link) in F_0"),
    Param("rotation", (3, 3), "1", "base axes (columns) in F_0, a rotation matrix"),
    Param("home_q", (6,), "rad", "home posture, UR joint order; the IK branch nearest it is followed"),
)


@dataclasses.dataclass(frozen=True, eq=False)
class RobotSetup:
    """Where one UR10e stands and what it holds (the robot of eq 30b-c).

    Attributes
    ----------
    name : "left" | "right".
    base : (4, 4) pose of the robot's DH frame 0 (UR ``base_link``, z up) in F_0.
    tool : (4, 4) flange (UR ``tool0``, DH frame 6) → palm contact centre E (eq 16's E_j).
    home_q : (6,) rad, the posture whose nearest IK branch is used along paths.
    """

    name: str
    base: np.ndarray
    tool: np.ndarray
    home_q: np.ndarray

    def __post_init__(self) -> None:
        for name, shape in (("base", (4, 4)), ("tool", (4, 4)), ("home_q", (6,))):
            object.__setattr__(self, name, _frozen(getattr(self, name), shape, f"robots.{self.name}.{name}"))


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """Everything the grasp model, planner, controller and simulator share (eqs 1-16 parameters).

    Units are SI (kg, m, s, N, rad). Vectors are numpy arrays, read-only. Each parameter field is
    declared once with its YAML key, unit, meaning and range (``PARAMS[name]``, listed below).

    Attributes
    ----------
    left, right : the two robots.
    source : where the values came from (file path or "<dict>").
    uncertainty : the boxes a robust plan must hold (YAML ``uncertainty:``, optional; docs/planner.md), or None.
    """

    mass: float = param("box.mass", (), "kg", "m_b, the box mass", gt=0.0,
                        why="the palms carry the weight m_b·g of a real box (kg); give its measured mass")
    inertia: np.ndarray = param("box.inertia", (3, 3), "kg m^2", "Θ_B, about the COM B in F_b (eq 1b)",
                                null="a uniform-density box of box.size and box.mass")
    box_size: np.ndarray = param("box.size", (3,), "m", "box extent along x_b, y_b (grasp axis), z_b", gt=0.0)
    mu: float = param("friction.mu", (), "1", "μ, static palm-box friction coefficient (tan 28°)", gt=0.0,
                      why="the palms hold the box by friction alone, and with μ ≤ 0 no squeeze carries any "
                          "tangential load; give the palm-box coefficient (rubber on cardboard ≈ tan 28° = 0.53)")
    safety_factor: float = param("friction.safety_factor", (), "1", "factor on μ in every check, μ* = factor·μ",
                                 gt=0.0, le=1.0, why="μ* may only trust less friction than measured")
    contact_radius: float = param("contact.radius", (), "m", "R, palm contact disc radius (eqs 14-15)", gt=0.0,
                                  why="the disc's torsional friction μ_t* = (2/3)·μ*·R vanishes with R, so "
                                      "nothing resists the torsion e_x·m_b·g/2; give the palm disc radius (m)")
    palm_thickness: float = param("contact.palm_thickness", (), "m", "flange → palm contact centre, along the "
                                  "flange z", ge=0.0)
    e_x: float = param("box.com_offset", (), "m", "e_x, COM misalignment along x_l (eq 16)", index=0)
    e_y: float = param("box.com_offset", (), "m", "e_y, COM misalignment along y_l (eq 16)", index=1)
    R_bl: np.ndarray = param("contact.R_bl", (3, 3), "1", "F_l axes (columns) in F_b (eq 16)")
    g: float = param("gravity", (), "m/s^2", "g; gravity is [0, 0, -g] in F_0", gt=0.0,
                     why="gravity is [0, 0, -g] in F_0 (m/s²); give 9.81")
    friction_model: str = param("friction.model", None, "", "no-slip condition of every check and of the planner",
                                choices=FRICTION_MODELS,
                                why="limit_surface couples sliding and torsion, paper keeps eqs 12c and 15 apart")
    fp_min: float = param("limits.fp_min", (), "N", "lower prestress bound (eq 29f)", ge=0.0)
    fp_max: float = param("limits.fp_max", (), "N", "upper prestress bound (eq 29f)", gt=0.0,
                          why="it bounds the squeeze f_p (N), which must exceed the static minimum "
                              "m_b·g/(2μ*); give the largest squeeze the box survives")
    u_max: np.ndarray = param("limits.u_max", (2,), "[s^-3, N s^-3]", "bounds on the jerks of s and f_p "
                              "(eq 29h)", gt=0.0)
    qd_max: np.ndarray = param("limits.qd_max", (6,), "rad/s", "planner joint-speed limits (eq 29e)", gt=0.0)
    qd_hw_max: np.ndarray = param("limits.qd_hw_max", (6,), "rad/s", "UR10e hardware joint-speed limits", gt=0.0)
    k1: float = param("weights.k1", (), "s/N", "weight of f_p in the cost (eq 29a)", ge=0.0)
    k2: float = param("weights.k2", (), "s/(u unit)^2", "weight of uᵀu in the cost (eq 29a)", ge=0.0)
    left: RobotSetup = dataclasses.field()
    right: RobotSetup = dataclasses.field()
    source: str = "<dict>"
    uncertainty: UncertaintySet | None = None

    def __post_init__(self) -> None:
        for name, p in PARAMS.items():
            value = getattr(self, name)
            if p.shape is None:
                if not isinstance(value, str):
                    raise ConfigError(p.key, f"must be a string, got {type(value).__name__} {value!r}")
                continue
            arr = _frozen(value, p.shape, p.key)
            object.__setattr__(self, name, float(arr) if p.shape == () else arr)
        self._validate()

    # ----------------------------------------------------------------- derived values
    @property
    def width(self) -> float:
        """w_b, the box width between the palms (extent along z_l), m (eq 16)."""
        return float(np.abs(self.R_bl[:, 2]) @ self.box_size)

    @property
    def mu_star(self) -> float:
        """μ* = safety_factor·μ, the coefficient every sliding check uses (eq 12c, §5.2)."""
        return self.safety_factor * self.mu

    @property
    def mu_t_star(self) -> float:
        """μ_t* = (2/3)·μ*·R, torsional friction per newton of normal force, m (eq 15)."""
        return torsional_mu(self.mu_star, self.contact_radius)

    @property
    def g_vec(self) -> np.ndarray:
        """Gravity acceleration {g}_0 = [0, 0, -g] (eq 1a), (3,)."""
        return np.array([0.0, 0.0, -self.g])

    def robot(self, side: str) -> RobotSetup:
        """The ``RobotSetup`` of ``side`` ("left" | "right"), the j = l, r of eq 30b-c."""
        _check_side(side)
        return self.left if side == "left" else self.right

    def r_BE(self, side: str) -> np.ndarray:
        """Contact centre E_j relative to the COM B, in F_b (eq 16), (3,) m."""
        _check_side(side)
        half = -0.5 * self.width if side == "left" else 0.5 * self.width
        return self.R_bl @ np.array([self.e_x, self.e_y, half])

    def R_bE(self, side: str) -> np.ndarray:
        """Palm frame orientation in F_b, (3, 3): left = R_bl (z = n_l), right = R_bl·diag(1,-1,-1) (eq 16)."""
        _check_side(side)
        return self.R_bl if side == "left" else self.R_bl @ _FLIP_RIGHT

    def with_overrides(self, **changes: Any) -> Scene:
        """A copy with some fields replaced, validated like a loaded scene (eq 1-16 parameters).

        Changing ``palm_thickness`` also rebuilds both robots' tool transforms; changing ``mass``
        keeps ``inertia`` unless it is given too.
        """
        if "palm_thickness" in changes:
            tool = translation_z(float(changes["palm_thickness"]))
            for side in SIDES:
                changes.setdefault(side, dataclasses.replace(self.robot(side), tool=tool))
        try:
            return dataclasses.replace(self, **changes)
        except TypeError as exc:
            raise ConfigError("with_overrides", str(exc)) from None

    def plan_params(self) -> dict[str, Any]:
        """The ``params`` block of plan.json (docs/design.md), plain Python types (eqs 1-16 parameters)."""
        return {
            "mass": self.mass, "inertia": self.inertia.tolist(), "mu": self.mu, "mu_star": self.mu_star,
            "contact_radius": self.contact_radius, "width": self.width, "e_x": self.e_x, "e_y": self.e_y,
            "R_bl": self.R_bl.tolist(), "fp_min": self.fp_min, "fp_max": self.fp_max,
            "qd_max": self.qd_max.tolist(), "u_max": self.u_max.tolist(), "k1": self.k1, "k2": self.k2,
            "g": self.g, "friction_model": self.friction_model,
        }

    def robots_params(self) -> dict[str, dict[str, list[list[float]]]]:
        """The ``robots`` block of plan.json: base and flange→palm tool of each side."""
        return {side: {"base": self.robot(side).base.tolist(), "tool": self.robot(side).tool.tolist()}
                for side in SIDES}

    # ----------------------------------------------------------------- validation
    def _validate(self) -> None:
        """Each field against its declaration, then the checks that couple fields."""
        for name, p in PARAMS.items():
            p.check(getattr(self, name))
        if self.fp_min >= self.fp_max:
            raise ConfigError(_key("fp_min"), f"must be below {_key('fp_max')} = {self.fp_max} N, got {self.fp_min}")
        if np.any(self.qd_max > self.qd_hw_max + 1e-12):
            raise ConfigError(_key("qd_max"), f"must not exceed {_key('qd_hw_max')} = {self.qd_hw_max.tolist()} "
                                              "rad/s")
        inertia = self.inertia
        if not np.allclose(inertia, inertia.T, atol=1e-12) or np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise ConfigError(_key("inertia"), "must be symmetric positive definite (kg m^2, about B in F_b)")
        eig = np.sort(np.linalg.eigvalsh(inertia))
        if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
            raise ConfigError(_key("inertia"), "violates the triangle inequality of a rigid body's principal moments")
        if not is_rotation(self.R_bl):
            raise ConfigError(_key("R_bl"), "must be a rotation matrix (orthonormal, det +1)")
        grasp_axis = np.flatnonzero(np.abs(self.R_bl[:, 2]) > 1 - 1e-9)
        if grasp_axis.size != 1:
            raise ConfigError(_key("R_bl"), "its third column (z_l) must be a box axis, e.g. [0, 1, 0] for y_b")
        self._validate_disc_on_face(self.e_x, self.e_y)
        for side in SIDES:
            robot = getattr(self, side)
            if not isinstance(robot, RobotSetup) or robot.name != side:
                raise ConfigError(f"robots.{side}", f"must be a RobotSetup named {side!r}")
            if not (np.all(np.isfinite(robot.base)) and is_rotation(robot.base[:3, :3])
                    and np.allclose(robot.base[3], [0, 0, 0, 1])):
                raise ConfigError(f"robots.{side}.rotation", "the base must be a rigid transform (rotation matrix)")
            if not np.all(np.isfinite(robot.home_q)):
                raise ConfigError(f"robots.{side}.home_q", "must be 6 finite joint angles (rad)")
        if self.uncertainty is not None:
            self._validate_uncertainty(self.uncertainty)

    def _validate_uncertainty(self, u: UncertaintySet) -> None:
        """Each range against its declaration, lo <= hi, and the contact disc on the face at every COM corner."""
        if not isinstance(u, UncertaintySet):
            raise ConfigError("uncertainty", f"must be an UncertaintySet, got {type(u).__name__}")
        for p in UNCERTAINTY_PARAMS:
            value = getattr(u, p.key.split(".")[1])
            p.check(np.asarray(value, dtype=float) if p.shape else value)
            if p.shape and not value[0] <= value[1]:
                raise ConfigError(p.key, f"the range [{value[0]:g}, {value[1]:g}] is empty "
                                                          "(inverted); give [lowest, highest]")
        for e_x in u.e_x:
            for e_y in u.e_y:
                try:
                    self._validate_disc_on_face(e_x, e_y)
                except ConfigError as exc:
                    key = "uncertainty.e_x" if u.e_x[0] != u.e_x[1] else "uncertainty.e_y"
                    raise ConfigError(key, f"at its corner e_x = {e_x:g} m, e_y = {e_y:g} m "
                                           f"{str(exc).split(': ', 1)[1]}") from None

    def _validate_disc_on_face(self, e_x: float, e_y: float) -> None:
        """The contact disc of radius R around E, at COM offsets (e_x, e_y), must stay inside the pressed face."""
        e_b = self.R_bl @ np.array([e_x, e_y, 0.0])
        grasp_axis = int(np.flatnonzero(np.abs(self.R_bl[:, 2]) > 1 - 1e-9)[0])
        for axis in range(3):
            if axis == grasp_axis:
                continue
            half = 0.5 * self.box_size[axis]
            if abs(e_b[axis]) + self.contact_radius > half + 1e-12:
                raise ConfigError(_key("e_x"), f"the {self.contact_radius} m contact disc at offset "
                                  f"{e_b[axis]:+.3f} m leaves the {2 * half:.3f} m face along box axis "
                                  f"{'xyz'[axis]}; keep |offset| + {_key('contact_radius')} <= {half:.3f} m")


# The keys of the optional ``uncertainty:`` section (each a [lo, hi] range, or the squeeze error); a key
# left out is the scene's own value (a range of one point, or no tracking error).
UNCERTAINTY_PARAMS: tuple[Param, ...] = (
    Param("uncertainty.mass", (2,), "kg", "range of m_b; Θ_B scales with the mass", gt=0.0,
          why="every box has a positive mass (kg)"),
    Param("uncertainty.e_x", (2,), "m", "range of the COM offset e_x along x_l (eq 16)"),
    Param("uncertainty.e_y", (2,), "m", "range of the COM offset e_y along y_l (eq 16)"),
    Param("uncertainty.mu", (2,), "1", "range of the friction coefficient μ; each box uses μ* = safety_factor·μ",
          gt=0.0,
          why="the palms hold the box by friction alone; give the worn and the new rubber's coefficients"),
    Param("uncertainty.tracking_error", (), "1", "ε, relative error of the applied squeeze: f_p·(1 ± ε)",
          ge=0.0, le=0.5,
          why="a controller that misses the squeeze by half or more does not track it; give e.g. 0.05"),
)

PARAMS: dict[str, Param] = {f.name: f.metadata["param"] for f in dataclasses.fields(Scene) if "param" in f.metadata}
"""Scene field name → its declaration, in field order."""


def _key(name: str) -> str:
    return PARAMS[name].key


def _attributes_doc() -> str:
    """numpydoc lines for every declared field, so ``help(Scene)`` shows the declarations."""
    lines = []
    for name, p in PARAMS.items():
        shape = "" if not p.shape else f"{p.shape} "
        unit = "" if p.unit in ("", "1") else f", {p.unit}"
        rng = p.range_text()
        extra = f"; {rng}" if rng else ""
        extra += f"; null = {p.null}" if p.null else ""
        lines.append(f"    {name} : {shape}{p.doc}{unit} (YAML {p.key}{extra}).")
    return "\n".join(lines) + "\n"


Scene.__doc__ = (Scene.__doc__ or "").rstrip() + "\n" + _attributes_doc()


# ===================================================================== loader
def _yaml_tree() -> dict[str, Any]:
    """The expected YAML structure: section → key → list of (field name, Param); top-level keys map directly."""
    tree: dict[str, Any] = {}
    for name, p in PARAMS.items():
        *section, leaf = p.key.split(".")
        node = tree.setdefault(section[0], {}) if section else tree
        node.setdefault(leaf, []).append((name, p))
    tree["robots"] = {side: {p.key: p for p in ROBOT_PARAMS} for side in SIDES}
    return tree


def uncertainty_from_dict(d: Any, fields: Mapping[str, Any]) -> UncertaintySet:
    """The ``uncertainty:`` section (every key optional), missing ranges filled from the scene ``fields``.

    An absent or empty (null) section means no set: ``--robust`` then refuses to plan.

    Raises
    ------
    ConfigError
        Naming ``uncertainty.<key>`` for an unknown key or a mistyped value (ranges are checked by the Scene).
    """
    spec = {p.key.split(".")[1]: p for p in UNCERTAINTY_PARAMS}
    if not isinstance(d, Mapping):
        raise ConfigError("uncertainty", f"must be a mapping with optional keys {', '.join(spec)}")
    for key in d:
        if key not in spec:
            raise ConfigError(f"uncertainty.{key}", f"unknown key; allowed here: {', '.join(spec)}")
    values = {k: _parse(d[k], p, p.shape, f"uncertainty.{k}") for k, p in spec.items() if k in d}
    ranges = {k: tuple(float(x) for x in values[k]) if k in values else (fields[k], fields[k]) for k in RANGES}
    return UncertaintySet(**ranges, tracking_error=float(values.get("tracking_error", 0.0)))


def _check_keys(d: Any, expected: Mapping[str, Any], where: str) -> None:
    prefix = f"{where}." if where else ""
    if not isinstance(d, Mapping):
        raise ConfigError(where or "<root>", f"must be a mapping with keys {', '.join(expected)}")
    for key in d:
        if key not in expected:
            raise ConfigError(f"{prefix}{key}", f"unknown key; allowed here: {', '.join(expected)}")
    for key, spec in expected.items():
        if key not in d:
            raise ConfigError(f"{prefix}{key}", f"missing key; add it ({_describe(spec)}config/scene.yaml lists "
                                                "every key with its unit)")


def _describe(spec: Any) -> str:
    """"what, unit; " of a YAML key's declarations for a missing-key message; "" for a section."""
    params = [p for _, p in spec] if isinstance(spec, list) else [spec] if isinstance(spec, Param) else []
    if not params:
        return ""
    unit = "" if params[0].unit in ("", "1") else f", {params[0].unit}"
    return f"{' and '.join(p.doc for p in params)}{unit}; "


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(where, f"must be a number, got {type(v).__name__} {v!r}")
    if not (-_FLOAT_MAX <= v <= _FLOAT_MAX):  # NaN fails too; an int beyond float range would overflow
        raise ConfigError(where, f"must be finite, got {v!r:.40}")
    return float(v)


def _array(v: Any, where: str, shape: tuple[int, ...]) -> np.ndarray:
    want = "x".join(map(str, shape))
    if not isinstance(v, (list, tuple)):
        raise ConfigError(where, f"must be a {want} list of numbers, got {type(v).__name__}")
    if len(shape) == 2:
        if len(v) != shape[0] or not all(isinstance(row, (list, tuple)) for row in v):
            raise ConfigError(where, f"must be a {want} nested list of numbers")
        return np.array([_array(row, f"{where}[{i}]", shape[1:]) for i, row in enumerate(v)])
    if len(v) != shape[0]:
        raise ConfigError(where, f"must have {shape[0]} numbers, got {len(v)}")
    return np.array([_number(x, f"{where}[{i}]") for i, x in enumerate(v)])


def _parse(v: Any, p: Param, shape: tuple[int, ...] | None, where: str) -> Any:
    """The YAML value ``v`` of ``p`` read as ``shape`` (None: a string), type errors naming ``where``."""
    if v is None and p.null is not None:
        return None
    if shape is None:
        if not isinstance(v, str):
            raise ConfigError(where, f"must be a string, got {type(v).__name__} {v!r}")
        return v
    return _number(v, where) if shape == () else _array(v, where, shape)


def uniform_box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    """Inertia (3, 3) of a uniform-density box about its centre, in its own axes (eq 1b's Θ_B)."""
    a, b, c = np.asarray(size, dtype=float) ** 2
    return mass / 12.0 * np.diag([b + c, a + c, a + b])


def scene_from_dict(d: dict, source: str = "<dict>") -> Scene:
    """Build and validate a ``Scene`` from the YAML structure (eqs 1-16 parameters).

    Raises
    ------
    ConfigError
        Naming the dotted key (e.g. ``box.mass``) that is missing, mistyped, unknown or non-physical.
    """
    tree = _yaml_tree()
    uncertainty = None
    if isinstance(d, Mapping) and "uncertainty" in d:  # the one optional section
        d = dict(d)
        uncertainty = d.pop("uncertainty")
    _check_keys(d, tree, "")
    fields: dict[str, Any] = {}

    def read(node: Any, leaf: str, owners: list[tuple[str, Param]], where: str) -> None:
        p = owners[0][1]
        shape = p.shape if p.index is None else (len(owners),)  # fields sharing a key split its vector
        value = _parse(node[leaf], p, shape, where)
        for name, owner in owners:
            fields[name] = value if owner.index is None else value[owner.index]

    for section, spec in tree.items():
        if section == "robots":
            continue
        if isinstance(spec, list):
            read(d, section, spec, section)
            continue
        _check_keys(d[section], spec, section)
        for leaf, owners in spec.items():
            read(d[section], leaf, owners, f"{section}.{leaf}")

    _check_keys(d["robots"], tree["robots"], "robots")
    tool = translation_z(fields["palm_thickness"])
    for side in SIDES:
        where = f"robots.{side}"
        _check_keys(d["robots"][side], tree["robots"][side], where)
        r = {p.key: _parse(d["robots"][side][p.key], p, p.shape, f"{where}.{p.key}") for p in ROBOT_PARAMS}
        base = np.eye(4)
        base[:3, :3] = r["rotation"]
        base[:3, 3] = r["base_xyz"]
        fields[side] = RobotSetup(name=side, base=base, tool=tool, home_q=r["home_q"])
    if fields["inertia"] is None:
        fields["inertia"] = uniform_box_inertia(max(fields["mass"], 0.0), fields["box_size"])
    if uncertainty is not None:
        fields["uncertainty"] = uncertainty_from_dict(uncertainty, fields)
    return Scene(**fields, source=source)


def load_scene(path: str | os.PathLike | None = None) -> Scene:
    """Load and validate a scene YAML file; ``None`` loads the shipped ``config/scene.yaml`` (eqs 1-16 parameters).

    Raises
    ------
    ConfigError
        When the file is missing, is not YAML, or any key is missing/mistyped/non-physical.
    """
    file = config_path("scene.yaml") if path is None else path
    return scene_from_dict(read_yaml(file, "scene"), source=os.fspath(file))
