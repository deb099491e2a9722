"""MJCF of the dual-arm scene, generated from a :class:`~dual_grasp.model.scene.Scene` and a DH table.

The model (docs/sim.md has the derivation and the numbers):

- two UR10e built joint by joint from the standard DH table (capsule links, UR10e link masses,
  ``gravcomp``), each joint driven by a ``<velocity>`` actuator like the UR velocity interface;
- after the flange (DH frame 6) a jointless F/T sensor body at the palm contact centre E (the tool
  of the scene) carrying the 0.02 m palm disc and a ``<force>``/``<torque>`` sensor site;
- in front of it a rubber pad: a 0.2 kg body on spring-damper joints (normal slide, two shear
  slides, twist hinge) whose sphere-cap geom is the only thing that touches the box;
- the box (mass, inertia of the scene) on a free joint, held by a weld "support" until released;
- elliptic cones, condim 4 with torsional friction μ_t = (2/3)·μ·R, noslip iterations.

The document is built as an element tree, one builder function per part, each element made once.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import torsional_mu
from dual_grasp.model.kinematics import UR10E_JOINT_NAMES, UR10E_LINK_MASS, UR10E_MAX_EFFORT
from dual_grasp.model.scene import SIDES, Scene

JOINT_NAMES: tuple[str, ...] = UR10E_JOINT_NAMES


@dataclass(frozen=True)
class SimParams:
    """Simulator settings; SI units.

    The defaults were tuned on the static hold: squeezed at 30 N and released, the true slip creeps
    at 2·10⁻⁵ mm/s (limit 0.01 mm/s), with pad deflections of 1.5 mm normal, 1.0 mm shear, 1.7° twist.

    Attributes
    ----------
    timestep : s, physics step (one control period at 500 Hz).
    kv : (6,) N m s/rad, velocity-actuator gains per joint.
    force_range : (6,) N m, UR10e joint torque limits.
    armature : (6,) kg m², reflected rotor inertia per joint.
    link_mass : (6,) kg, UR10e link masses (shoulder … wrist 3).
    link_radius : (6,) m, capsule radii of the links.
    pad_mass : kg, mass of each rubber pad body.
    pad_k_normal, pad_k_shear : N/m, pad spring stiffness along the palm normal / in the palm plane.
    pad_k_twist : N m/rad, pad twist stiffness about the palm normal.
    pad_d_normal, pad_d_shear : N s/m, pad damping, 2·sqrt(k·m_eff) with m_eff = pad + half box.
    pad_d_twist : N m s/rad, twist damping.
    cap_radius : m, radius of the sphere cap that touches the box at the palm centre.
    contact_solref, contact_solimp : MuJoCo contact softness of the palm-box pairs.
    impratio, noslip_iterations, noslip_tolerance, solver_iterations, solver_tolerance : solver options.
    support_solref : weld softness of the box support.
    palm_mass : kg, mass of each palm disc (a 3D-printed flange, on the F/T sensor body).
    """

    timestep: float = 0.002
    kv: tuple[float, ...] = (5000.0, 5000.0, 3000.0, 1000.0, 1000.0, 1000.0)
    force_range: tuple[float, ...] = tuple(float(x) for x in UR10E_MAX_EFFORT)
    armature: tuple[float, ...] = (1.5, 1.5, 0.8, 0.2, 0.2, 0.2)
    link_mass: tuple[float, ...] = UR10E_LINK_MASS
    link_radius: tuple[float, ...] = (0.075, 0.06, 0.05, 0.045, 0.045, 0.04)
    pad_mass: float = 0.2
    pad_k_normal: float = 2.0e4
    pad_k_shear: float = 1.0e4
    pad_k_twist: float = 10.0
    pad_d_normal: float = 311.0
    pad_d_shear: float = 220.0
    pad_d_twist: float = 0.60
    cap_radius: float = 0.25
    contact_solref: tuple[float, float] = (0.004, 1.0)
    contact_solimp: tuple[float, ...] = (0.95, 0.99, 0.001, 0.5, 2.0)
    impratio: float = 10.0
    noslip_iterations: int = 10
    noslip_tolerance: float = 1e-8
    solver_iterations: int = 100
    solver_tolerance: float = 1e-10
    support_solref: tuple[float, float] = (0.005, 1.0)
    palm_mass: float = 0.1


def _text(v: object) -> str:
    """An attribute value: strings as they are, ints in decimal, floats and arrays as space-separated floats."""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(v)
    return " ".join(repr(float(x)) for x in np.ravel(v))


def _r10(v: Sequence[float] | np.ndarray) -> np.ndarray:
    """``v`` rounded to 10 significant digits: poses, quaternions, derived coefficients and the keyframe.

    The simulator's figures (docs/sim.md) were measured with these values written to 10 digits
    (1e-10 relative, far below every tolerance); rounding them here keeps that compiled model.
    Parameters given as numbers (masses, gains, stiffnesses, radii) are written exactly.
    """
    return np.array([float(f"{float(x):.10g}") for x in np.ravel(v)])


def _el(parent: ET.Element, tag: str, **attrs: object) -> ET.Element:
    """A child element of ``parent``; ``class_`` writes the ``class`` attribute."""
    return ET.SubElement(parent, tag, {k.rstrip("_"): _text(v) for k, v in attrs.items()})


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix (3, 3)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _rot_x(alpha: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def dh_rows(dh: object) -> np.ndarray:
    """The DH table as a (6, 3) array of [a (m), d (m), α (rad)] rows (standard DH, θ = q).

    Accepts an object with ``a``, ``d``, ``alpha`` attributes or a mapping with those keys.

    Raises
    ------
    ConfigError
        When a key is missing or the table is not 6 rows of numbers.
    """
    get = dh.__getitem__ if isinstance(dh, dict) else lambda k: getattr(dh, k)
    try:
        rows = np.column_stack([np.asarray(get(k), dtype=float) for k in ("a", "d", "alpha")])
    except (AttributeError, KeyError) as exc:
        raise ConfigError("dh", f"missing {exc}; give the a, d, alpha columns (m, m, rad)") from None
    except (TypeError, ValueError):
        raise ConfigError("dh", "a, d, alpha must be sequences of 6 numbers (m, m, rad)") from None
    if rows.shape != (6, 3):
        raise ConfigError("dh", f"must have 6 rows of (a, d, alpha), got shape {rows.shape}")
    return rows


# ----------------------------------------------------------------- bodies
def _pad(ft: ET.Element, side: str, scene: Scene, p: SimParams) -> None:
    """The rubber pad in front of the F/T body: spring-damper joints and the sphere cap that touches the box."""
    pad = _el(ft, "body", name=f"{side}_pad")
    # a thin disc of radius R: I_z = m R²/2, I_x = I_y = I_z/2
    i_z = 0.5 * p.pad_mass * scene.contact_radius**2
    _el(pad, "inertial", pos=np.zeros(3), mass=p.pad_mass, diaginertia=[i_z / 2, i_z / 2, i_z])
    for name, axis, k, c in (("shear_x", (1, 0, 0), p.pad_k_shear, p.pad_d_shear),
                             ("shear_y", (0, 1, 0), p.pad_k_shear, p.pad_d_shear),
                             ("normal", (0, 0, 1), p.pad_k_normal, p.pad_d_normal)):
        _el(pad, "joint", name=f"{side}_pad_{name}", type="slide", axis=axis, stiffness=k, damping=c)
    _el(pad, "joint", name=f"{side}_pad_twist", type="hinge", axis=(0, 0, 1), stiffness=p.pad_k_twist,
        damping=p.pad_d_twist)
    # the sphere's +z pole is the pad origin, so the box is touched at the palm centre E
    _el(pad, "geom", name=f"{side}_pad_cap", type="sphere", pos=[0.0, 0.0, -p.cap_radius], size=p.cap_radius,
        mass=0, contype=0, conaffinity=0, group=3, rgba="0.1 0.1 0.1 0.2")
    _el(pad, "site", name=f"{side}_contact", size=0.004)


def _palm(flange: ET.Element, side: str, scene: Scene, dh: np.ndarray, p: SimParams) -> None:
    """The jointless F/T sensor body at the palm contact centre E = flange·tool, its palm disc and the pad."""
    flange_pose = np.eye(4)  # DH frame 6 (tool0) in the wrist-3 link body
    flange_pose[:3, :3] = _rot_x(dh[5, 2])
    flange_pose[:3, 3] = [dh[5, 0], 0.0, dh[5, 1]]
    palm = flange_pose @ scene.robot(side).tool
    half_th = _r10([scene.palm_thickness / 2])[0]
    ft = _el(flange, "body", name=f"{side}_ft", pos=_r10(palm[:3, 3]), quat=_r10(_quat(palm[:3, :3])))
    _el(ft, "site", name=f"{side}_ft_site", size=0.005)
    _el(ft, "geom", name=f"{side}_palm", type="cylinder", pos=[0.0, 0.0, -half_th],
        size=[scene.contact_radius, half_th], mass=p.palm_mass, class_="visual", rgba="0.2 0.2 0.2 1")
    _pad(ft, side, scene, p)


def _arm(world: ET.Element, side: str, scene: Scene, dh: np.ndarray, p: SimParams) -> None:
    """One UR10e: a body per DH link, hinged about its z; the fixed Tz(d)·Tx(a)·Rx(α) is the child's pose."""
    base = scene.robot(side).base
    parent = _el(world, "body", name=f"{side}_base", pos=_r10(base[:3, 3]), quat=_r10(_quat(base[:3, :3])))
    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    for i, (a, d, alpha) in enumerate(dh):
        link = _el(parent, "body", name=f"{side}_link{i + 1}", pos=_r10(pos), quat=_r10(quat), gravcomp=1)
        _el(link, "joint", name=f"{side}_{JOINT_NAMES[i]}", axis=(0, 0, 1), armature=p.armature[i], damping=0.5)
        _el(link, "geom", type="capsule", fromto=_r10([0.0, 0.0, 0.0, a, 0.0, d]), size=p.link_radius[i],
            mass=p.link_mass[i], class_="visual")
        pos, quat = np.array([a, 0.0, d]), _quat(_rot_x(alpha))
        parent = link
    _palm(parent, side, scene, dh, p)


def _box(world: ET.Element, scene: Scene, box_pose: np.ndarray) -> None:
    """The box on a free joint: the scene's mass and inertia Θ_B about B; collides with pads and floor."""
    body = _el(world, "body", name="box", pos=_r10(box_pose[:3, 3]), quat=_r10(_quat(box_pose[:3, :3])))
    _el(body, "freejoint", name="box_free")
    inertia = np.asarray(scene.inertia)
    _el(body, "inertial", pos=np.zeros(3), mass=scene.mass,
        fullinertia=_r10([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]))
    _el(body, "geom", name="box", type="box", size=_r10(0.5 * np.asarray(scene.box_size)), contype=0, conaffinity=2,
        rgba="0.8 0.6 0.3 1")


# ----------------------------------------------------------------- document
def build_mjcf(
    scene: Scene,
    dh: object,
    box_pose: np.ndarray,
    q_left: np.ndarray,
    q_right: np.ndarray,
    params: SimParams | None = None,
) -> str:
    """MJCF text of the two-arm, two-pad, one-box scene.

    Parameters
    ----------
    scene : the scene (box, palms, friction, robot bases and tools).
    dh : the UR10e DH table (``dual_grasp.model.kinematics.UR10E_DH``), see :func:`dh_rows`.
    box_pose : (4, 4) initial pose of F_b in F_0; the support weld holds the box here.
    q_left, q_right : (6,) rad, initial joint angles (keyframe ``home``).
    params : simulator settings; defaults ``SimParams()``.

    Returns
    -------
    str, a complete ``<mujoco>`` document.

    Raises
    ------
    ConfigError
        When ``dh`` is not a 6-row DH table.
    """
    p = params or SimParams()
    rows = dh_rows(dh)
    root = ET.Element("mujoco", model="dual_grasp")
    _el(root, "compiler", angle="radian", autolimits="true")
    _el(root, "option", timestep=p.timestep, integrator="implicitfast", cone="elliptic", impratio=p.impratio,
        noslip_iterations=p.noslip_iterations, noslip_tolerance=p.noslip_tolerance, solver="Newton",
        iterations=p.solver_iterations, tolerance=p.solver_tolerance, gravity=[0.0, 0.0, -scene.g])
    _el(root, "size", memory="10M")
    visual = _el(_el(root, "default"), "default", class_="visual")
    _el(visual, "geom", contype=0, conaffinity=0, rgba="0.7 0.7 0.75 1")  # arm and palm geoms never collide

    world = _el(root, "worldbody")
    _el(world, "light", pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0])
    _el(world, "geom", name="floor", type="plane", size=[3.0, 3.0, 0.1], contype=2, conaffinity=0,
        rgba="0.8 0.8 0.8 1")
    for side in SIDES:
        _arm(world, side, scene, rows, p)
    _box(world, scene, box_pose)

    # the true μ (not μ*): the simulator is the ground truth the planner's safety factor guards against
    mu = scene.mu
    friction = _r10([mu, mu, torsional_mu(mu, scene.contact_radius), 1e-4, 1e-4])
    contact, sensor, actuator = _el(root, "contact"), ET.Element("sensor"), ET.Element("actuator")
    for side in SIDES:
        _el(contact, "pair", name=f"{side}_contact", geom1=f"{side}_pad_cap", geom2="box", condim=4,
            friction=friction, solref=_r10(p.contact_solref), solimp=_r10(p.contact_solimp))
        for i, joint in enumerate(JOINT_NAMES):
            _el(actuator, "velocity", name=f"{side}_{joint}_vel", joint=f"{side}_{joint}", kv=p.kv[i],
                forcerange=[-p.force_range[i], p.force_range[i]])
        _el(sensor, "force", name=f"{side}_ft_force", site=f"{side}_ft_site")
        _el(sensor, "torque", name=f"{side}_ft_torque", site=f"{side}_ft_site")
    _el(_el(root, "equality"), "weld", name="support", body1="world", body2="box", anchor=np.zeros(3),
        solref=_r10(p.support_solref))
    root.extend([actuator, sensor])
    # pad joints start undeflected; the box free joint at box_pose
    key_qpos = np.concatenate([q_left, np.zeros(4), q_right, np.zeros(4), box_pose[:3, 3], _quat(box_pose[:3, :3])])
    _el(_el(root, "keyframe"), "key", name="home", qpos=_r10(key_qpos))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"
