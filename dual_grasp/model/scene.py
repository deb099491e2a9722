"""The scene: box, palms, friction, limits, weights and robot bases, loaded from one YAML file.

Every value of DESIGN.md's "Conventions" lives here once. ``load_scene`` is the only reader;
``Scene.with_overrides`` is the only way to change a value afterwards, and both run the same
validation, so a ``Scene`` that exists is physically meaningful.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import FRICTION_MODELS, torsional_mu
from dual_grasp.resources import config_path

SIDES: tuple[str, str] = ("left", "right")

# The paper's right palm faces the left one: same x axis, z (and so y) reversed.
_FLIP_RIGHT = np.diag([1.0, -1.0, -1.0])


def _frozen(a: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """A read-only float copy, so frozen dataclasses really are immutable."""
    arr = np.array(a, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"expected shape {shape}, got {arr.shape}")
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
        object.__setattr__(self, "base", _frozen(self.base, (4, 4)))
        object.__setattr__(self, "tool", _frozen(self.tool, (4, 4)))
        object.__setattr__(self, "home_q", _frozen(self.home_q, (6,)))


# Scene attribute -> dotted YAML key, so validation errors name what the user wrote.
_YAML_KEY: dict[str, str] = {
    "mass": "box.mass",
    "inertia": "box.inertia",
    "box_size": "box.size",
    "e_x": "box.com_offset",
    "e_y": "box.com_offset",
    "contact_radius": "contact.radius",
    "palm_thickness": "contact.palm_thickness",
    "R_bl": "contact.R_bl",
    "mu": "friction.mu",
    "safety_factor": "friction.safety_factor",
    "friction_model": "friction.model",
    "g": "gravity",
    "fp_min": "limits.fp_min",
    "fp_max": "limits.fp_max",
    "u_max": "limits.u_max",
    "qd_max": "limits.qd_max",
    "qd_hw_max": "limits.qd_hw_max",
    "k1": "weights.k1",
    "k2": "weights.k2",
}


# Values that must be > 0, with the physics that says so (the error message's explanation).
_POSITIVE: dict[str, str] = {
    "mass": "the palms carry the weight m_b·g of a real box (kg); give its measured mass",
    "mu": "the palms hold the box by friction alone, and with μ ≤ 0 no squeeze carries any tangential "
          "load; give the palm-box coefficient (rubber on cardboard ≈ tan 28° = 0.53)",
    "contact_radius": "the disc's torsional friction μ_t* = (2/3)·μ*·R vanishes with R, so nothing resists "
                      "the torsion e_x·m_b·g/2; give the palm disc radius (m)",
    "g": "gravity is [0, 0, -g] in F_0 (m/s²); give 9.81",
    "fp_max": "it bounds the squeeze f_p (N), which must exceed the static minimum m_b·g/(2μ*); "
              "give the largest squeeze the box survives",
}


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """Everything the grasp model, planner, controller and simulator share (eqs 1-16 parameters).

    Units are SI (kg, m, s, N, rad). Vectors are numpy arrays, read-only.

    Attributes
    ----------
    mass : m_b, kg.
    inertia : (3, 3) Θ_B about B in F_b, kg m².
    box_size : (3,) box extent along x_b, y_b (grasp axis), z_b, m.
    mu : static friction coefficient μ (tan 28°).
    safety_factor : factor on μ used by every friction check (μ* = safety_factor·μ).
    contact_radius : palm disc radius R, m.
    palm_thickness : flange→contact-centre distance along the flange z, m.
    e_x, e_y : COM misalignments of eq 16, m, in F_l.
    R_bl : (3, 3) F_l axes (columns) in F_b.
    g : gravity magnitude, m/s²; gravity is [0, 0, -g] in F_0.
    friction_model : a key of ``dual_grasp.model.friction.FRICTION_MODELS``.
    fp_min, fp_max : prestress bounds (eq 29f), N.
    u_max : (2,) jerk bounds [s⃛ in s⁻³, f⃛_p in N s⁻³] (eq 29h).
    qd_max : (6,) planner joint-speed limits (eq 29e), rad/s.
    qd_hw_max : (6,) UR10e hardware joint-speed limits, rad/s.
    k1, k2 : cost weights of eq 29a.
    left, right : the two robots.
    source : where the values came from (file path or "<dict>").
    """

    mass: float
    inertia: np.ndarray
    box_size: np.ndarray
    mu: float
    safety_factor: float
    contact_radius: float
    palm_thickness: float
    e_x: float
    e_y: float
    R_bl: np.ndarray
    g: float
    friction_model: str
    fp_min: float
    fp_max: float
    u_max: np.ndarray
    qd_max: np.ndarray
    qd_hw_max: np.ndarray
    k1: float
    k2: float
    left: RobotSetup
    right: RobotSetup
    source: str = "<dict>"

    def __post_init__(self) -> None:
        for name, shape in (("inertia", (3, 3)), ("box_size", (3,)), ("R_bl", (3, 3)), ("u_max", (2,)),
                            ("qd_max", (6,)), ("qd_hw_max", (6,))):
            try:
                object.__setattr__(self, name, _frozen(getattr(self, name), shape))
            except ValueError as exc:
                raise ConfigError(_YAML_KEY[name], f"{exc}; give a {'x'.join(map(str, shape))} array") from None
        for name in ("mass", "mu", "safety_factor", "contact_radius", "palm_thickness", "e_x", "e_y", "g",
                     "fp_min", "fp_max", "k1", "k2"):
            object.__setattr__(self, name, float(getattr(self, name)))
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
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        return self.left if side == "left" else self.right

    def r_BE(self, side: str) -> np.ndarray:
        """Contact centre E_j relative to the COM B, in F_b (eq 16), (3,) m."""
        half = -0.5 * self.width if self._side_sign(side) > 0 else 0.5 * self.width
        return self.R_bl @ np.array([self.e_x, self.e_y, half])

    def R_bE(self, side: str) -> np.ndarray:
        """Palm frame orientation in F_b, (3, 3): left = R_bl (z = n_l), right = R_bl·diag(1,-1,-1) (eq 16)."""
        return self.R_bl if self._side_sign(side) > 0 else self.R_bl @ _FLIP_RIGHT

    @staticmethod
    def _side_sign(side: str) -> int:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        return 1 if side == "left" else -1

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
        """The ``params`` block of plan.json (DESIGN.md), plain Python types (eqs 1-16 parameters)."""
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

        for name in ("mass", "mu", "safety_factor", "contact_radius", "palm_thickness", "e_x", "e_y", "g",
                     "fp_min", "fp_max", "k1", "k2", "inertia", "box_size", "R_bl", "u_max", "qd_max", "qd_hw_max"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ConfigError(_YAML_KEY[name], "must be finite (no NaN/inf)")
        for name, why in _POSITIVE.items():
            if getattr(self, name) <= 0:
                raise ConfigError(_YAML_KEY[name], f"must be > 0, got {getattr(self, name)}: {why}")
        if not 0 < self.safety_factor <= 1:
            raise ConfigError("friction.safety_factor", f"must be in (0, 1], got {self.safety_factor}")
        for name in ("palm_thickness", "fp_min", "k1", "k2"):
            if getattr(self, name) < 0:
                raise ConfigError(_YAML_KEY[name], f"must be >= 0, got {getattr(self, name)}")
        if self.fp_min >= self.fp_max:
            raise ConfigError("limits.fp_min", f"must be below limits.fp_max = {self.fp_max} N, got {self.fp_min}")
        for name in ("box_size", "u_max", "qd_max", "qd_hw_max"):
            if np.any(getattr(self, name) <= 0):
                raise ConfigError(_YAML_KEY[name], f"every entry must be > 0, got {getattr(self, name).tolist()}")
        if np.any(self.qd_max > self.qd_hw_max + 1e-12):
            raise ConfigError("limits.qd_max", f"must not exceed limits.qd_hw_max = {self.qd_hw_max.tolist()} rad/s")
        inertia = self.inertia
        if not np.allclose(inertia, inertia.T, atol=1e-12) or np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise ConfigError("box.inertia", "must be symmetric positive definite (kg m^2, about B in F_b)")
        eig = np.sort(np.linalg.eigvalsh(inertia))
        if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
            raise ConfigError("box.inertia", "violates the triangle inequality of a rigid body's principal moments")
        if not is_rotation(self.R_bl):
            raise ConfigError("contact.R_bl", "must be a rotation matrix (orthonormal, det +1)")
        grasp_axis = np.flatnonzero(np.abs(self.R_bl[:, 2]) > 1 - 1e-9)
        if grasp_axis.size != 1:
            raise ConfigError("contact.R_bl", "its third column (z_l) must be a box axis, e.g. [0, 1, 0] for y_b")
        self._validate_disc_on_face(int(grasp_axis[0]))
        if self.friction_model not in FRICTION_MODELS:
            raise ConfigError("friction.model", f"unknown model {self.friction_model!r}; "
                                                f"use one of {', '.join(sorted(FRICTION_MODELS))}")
        for side in SIDES:
            robot = getattr(self, side)
            if not isinstance(robot, RobotSetup) or robot.name != side:
                raise ConfigError(f"robots.{side}", f"must be a RobotSetup named {side!r}")
            if not (np.all(np.isfinite(robot.base)) and is_rotation(robot.base[:3, :3])
                    and np.allclose(robot.base[3], [0, 0, 0, 1])):
                raise ConfigError(f"robots.{side}.rotation", "the base must be a rigid transform (rotation matrix)")
            if not np.all(np.isfinite(robot.home_q)):
                raise ConfigError(f"robots.{side}.home_q", "must be 6 finite joint angles (rad)")

    def _validate_disc_on_face(self, grasp_axis: int) -> None:
        """The contact disc of radius R around E must stay inside the pressed face."""
        e_b = self.R_bl @ np.array([self.e_x, self.e_y, 0.0])
        for axis in range(3):
            if axis == grasp_axis:
                continue
            half = 0.5 * self.box_size[axis]
            if abs(e_b[axis]) + self.contact_radius > half + 1e-12:
                raise ConfigError("box.com_offset", f"the {self.contact_radius} m contact disc at offset "
                                  f"{e_b[axis]:+.3f} m leaves the {2 * half:.3f} m face along box axis "
                                  f"{'xyz'[axis]}; keep |offset| + contact.radius <= {half:.3f} m")


# ===================================================================== loader
_SCHEMA: dict[str, dict[str, str]] = {
    "box": {"size": "vec3", "mass": "number", "inertia": "matrix3|null", "com_offset": "vec2"},
    "contact": {"radius": "number", "palm_thickness": "number", "R_bl": "matrix3"},
    "friction": {"mu": "number", "safety_factor": "number", "model": "str"},
    "gravity": "number",
    "limits": {"fp_min": "number", "fp_max": "number", "u_max": "vec2", "qd_max": "vec6", "qd_hw_max": "vec6"},
    "weights": {"k1": "number", "k2": "number"},
    "robots": {"left": "robot", "right": "robot"},
}
_ROBOT_SCHEMA: dict[str, str] = {"base_xyz": "vec3", "rotation": "matrix3", "home_q": "vec6"}


_FLOAT_MAX = sys.float_info.max


def _check_keys(d: Any, expected: Mapping[str, Any], where: str) -> None:
    prefix = f"{where}." if where else ""
    if not isinstance(d, Mapping):
        raise ConfigError(where or "<root>", f"must be a mapping with keys {', '.join(expected)}")
    for key in d:
        if key not in expected:
            raise ConfigError(f"{prefix}{key}", f"unknown key; allowed here: {', '.join(expected)}")
    for key in expected:
        if key not in d:
            raise ConfigError(f"{prefix}{key}", "missing key; add it (config/scene.yaml lists every key with its unit)")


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


def _parse(v: Any, kind: str, where: str) -> Any:
    if kind.endswith("|null"):
        if v is None:
            return None
        kind = kind[: -len("|null")]
    if kind == "number":
        return _number(v, where)
    if kind == "str":
        if not isinstance(v, str):
            raise ConfigError(where, f"must be a string, got {type(v).__name__} {v!r}")
        return v
    if kind.startswith("vec"):
        return _array(v, where, (int(kind[3:]),))
    if kind == "matrix3":
        return _array(v, where, (3, 3))
    raise AssertionError(kind)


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
    _check_keys(d, _SCHEMA, "")
    v: dict[str, Any] = {}
    for section, spec in _SCHEMA.items():
        if isinstance(spec, str):
            v[section] = _parse(d[section], spec, section)
            continue
        _check_keys(d[section], spec, section)
        for key, kind in spec.items():
            where = f"{section}.{key}"
            if kind == "robot":
                _check_keys(d[section][key], _ROBOT_SCHEMA, where)
                v[where] = {k: _parse(d[section][key][k], t, f"{where}.{k}") for k, t in _ROBOT_SCHEMA.items()}
            else:
                v[where] = _parse(d[section][key], kind, where)

    tool = translation_z(v["contact.palm_thickness"])
    robots = {}
    for side in SIDES:
        r = v[f"robots.{side}"]
        base = np.eye(4)
        base[:3, :3] = r["rotation"]
        base[:3, 3] = r["base_xyz"]
        robots[side] = RobotSetup(name=side, base=base, tool=tool, home_q=r["home_q"])
    inertia = v["box.inertia"]
    if inertia is None:
        inertia = uniform_box_inertia(max(v["box.mass"], 0.0), v["box.size"])
    return Scene(
        mass=v["box.mass"], inertia=inertia, box_size=v["box.size"], mu=v["friction.mu"],
        safety_factor=v["friction.safety_factor"], contact_radius=v["contact.radius"],
        palm_thickness=v["contact.palm_thickness"], e_x=v["box.com_offset"][0], e_y=v["box.com_offset"][1],
        R_bl=v["contact.R_bl"], g=v["gravity"], friction_model=v["friction.model"],
        fp_min=v["limits.fp_min"], fp_max=v["limits.fp_max"], u_max=v["limits.u_max"],
        qd_max=v["limits.qd_max"], qd_hw_max=v["limits.qd_hw_max"], k1=v["weights.k1"], k2=v["weights.k2"],
        left=robots["left"], right=robots["right"], source=source,
    )


def load_scene(path: str | os.PathLike | None = None) -> Scene:
    """Load and validate a scene YAML file; ``None`` loads the shipped ``config/scene.yaml`` (eqs 1-16 parameters).

    Raises
    ------
    ConfigError
        When the file is missing, is not YAML, or any key is missing/mistyped/non-physical.
    """
    file = config_path("scene.yaml") if path is None else path
    try:
        with open(file, encoding="utf-8") as fh:
            d = yaml.safe_load(fh)
    except OSError as exc:
        raise ConfigError(str(file), f"cannot read scene file ({exc.strerror}); give an existing YAML file") from None
    except yaml.YAMLError as exc:
        raise ConfigError(str(file), f"not valid YAML ({str(exc).splitlines()[0]})") from None
    return scene_from_dict(d, source=os.fspath(file))
