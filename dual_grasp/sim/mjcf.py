"""MJCF of the dual-arm scene, generated from a :class:`~dual_grasp.model.scene.Scene` and a DH table.

The model (docs/sim.md has the derivation and the numbers):

- two UR10e built joint by joint from the standard DH table (capsule links, UR10e link masses,
  ``gravcomp``), each joint driven by a ``<velocity>`` actuator like the UR velocity interface;
- after the flange (DH frame 6) a jointless F/T sensor body at the palm contact centre E (the tool
  of the scene) carrying the 0.02 m palm disc and a ``<force>``/``<torque>`` sensor site;
- in front of it a rubber pad: a 0.2 kg body on spring-damper joints (normal slide, two shear
  slides, twist hinge) whose sphere-cap geom is the only thing that touches the box;
- the box (mass, inertia of the scene) on a free joint, held by a weld "support" until released;
- elliptic cones, condim 4 with torsional friction (2/3)·μ·R, noslip iterations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dual_grasp.model.kinematics import UR10E_JOINT_NAMES, UR10E_LINK_MASS, UR10E_MAX_EFFORT
from dual_grasp.model.scene import SIDES, Scene

JOINT_NAMES: tuple[str, ...] = UR10E_JOINT_NAMES


@dataclass(frozen=True)
class SimParams:
    """Simulator settings (PLATFORM.md "Holding the box"); SI units.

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


def _vec(v: Sequence[float] | np.ndarray) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.ravel(v))


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix (3, 3)."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _rot_x(alpha: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def dh_rows(dh: object) -> np.ndarray:
    """The DH table as a (6, 3) array of [a (m), d (m), α (rad)] rows (standard DH, θ = q).

    Accepts an object with ``a``, ``d``, ``alpha`` attributes or a mapping with those keys.
    """
    get = dh.__getitem__ if isinstance(dh, dict) else lambda k: getattr(dh, k)
    rows = np.column_stack([np.asarray(get(k), dtype=float) for k in ("a", "d", "alpha")])
    if rows.shape != (6, 3):
        raise ValueError(f"DH table must have 6 rows of (a, d, alpha), got shape {rows.shape}")
    return rows


def _arm_xml(side: str, scene: Scene, dh: np.ndarray, p: SimParams) -> str:
    robot = scene.robot(side)
    base = robot.base
    out = [f'<body name="{side}_base" pos="{_vec(base[:3, 3])}" quat="{_vec(_quat(base[:3, :3]))}">']
    depth = 1
    pos, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    for i in range(6):
        a, d, alpha = dh[i]
        out.append(f'<body name="{side}_link{i + 1}" pos="{_vec(pos)}" quat="{_vec(quat)}" gravcomp="1">')
        depth += 1
        out.append(
            f'<joint name="{side}_{JOINT_NAMES[i]}" axis="0 0 1" armature="{p.armature[i]}" damping="0.5"/>'
        )
        out.append(
            f'<geom type="capsule" fromto="0 0 0 {a:.10g} 0 {d:.10g}" size="{p.link_radius[i]}" '
            f'mass="{p.link_mass[i]}" class="visual"/>'
        )
        pos, quat = np.array([a, 0.0, d]), _quat(_rot_x(alpha))
    # DH frame 6 = flange (tool0); the scene's tool maps it to the palm contact centre E.
    flange = np.eye(4)
    flange[:3, :3] = _rot_x(dh[5, 2])
    flange[:3, 3] = [dh[5, 0], 0.0, dh[5, 1]]
    palm = flange @ robot.tool
    th = scene.palm_thickness
    R = scene.contact_radius
    out.append(f'<body name="{side}_ft" pos="{_vec(palm[:3, 3])}" quat="{_vec(_quat(palm[:3, :3]))}">')
    out.append(f'<site name="{side}_ft_site" size="0.005"/>')
    out.append(
        f'<geom name="{side}_palm" type="cylinder" pos="0 0 {-th / 2:.10g}" size="{R} {th / 2:.10g}" '
        f'mass="{p.palm_mass}" class="visual" rgba="0.2 0.2 0.2 1"/>'
    )
    out.append(f'<body name="{side}_pad">')
    inertia_r = 0.5 * p.pad_mass * R**2
    out.append(f'<inertial pos="0 0 0" mass="{p.pad_mass}" diaginertia="{inertia_r / 2} {inertia_r / 2} {inertia_r}"/>')
    for name, axis, k, c in (("shear_x", "1 0 0", p.pad_k_shear, p.pad_d_shear),
                             ("shear_y", "0 1 0", p.pad_k_shear, p.pad_d_shear),
                             ("normal", "0 0 1", p.pad_k_normal, p.pad_d_normal)):
        out.append(f'<joint name="{side}_pad_{name}" type="slide" axis="{axis}" stiffness="{k}" damping="{c}"/>')
    out.append(f'<joint name="{side}_pad_twist" type="hinge" axis="0 0 1" stiffness="{p.pad_k_twist}" '
               f'damping="{p.pad_d_twist}"/>')
    out.append(f'<geom name="{side}_pad_cap" type="sphere" pos="0 0 {-p.cap_radius}" size="{p.cap_radius}" '
               f'mass="0" contype="0" conaffinity="0" group="3" rgba="0.1 0.1 0.1 0.2"/>')
    out.append(f'<site name="{side}_contact" size="0.004"/>')
    out.append("</body>")  # pad
    out.append("</body>")  # ft
    out.extend(["</body>"] * depth)
    return "\n".join(out)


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
    params : simulator settings; defaults are PLATFORM.md's measured ones.

    Returns
    -------
    str, a complete ``<mujoco>`` document.
    """
    p = params or SimParams()
    rows = dh_rows(dh)
    mu = scene.mu
    mu_t = 2.0 / 3.0 * mu * scene.contact_radius
    half = 0.5 * np.asarray(scene.box_size)
    box_q = _quat(box_pose[:3, :3])
    arms = "\n".join(_arm_xml(side, scene, rows, p) for side in SIDES)
    pairs = "\n".join(
        f'<pair name="{side}_contact" geom1="{side}_pad_cap" geom2="box" condim="4" '
        f'friction="{mu:.10g} {mu:.10g} {mu_t:.10g} 1e-4 1e-4" solref="{_vec(p.contact_solref)}" '
        f'solimp="{_vec(p.contact_solimp)}"/>'
        for side in SIDES
    )
    sensors = "\n".join(
        f'<force name="{side}_ft_force" site="{side}_ft_site"/>\n'
        f'<torque name="{side}_ft_torque" site="{side}_ft_site"/>'
        for side in SIDES
    )
    actuators = "\n".join(
        f'<velocity name="{side}_{JOINT_NAMES[i]}_vel" joint="{side}_{JOINT_NAMES[i]}" kv="{p.kv[i]}" '
        f'forcerange="{-p.force_range[i]} {p.force_range[i]}"/>'
        for side in SIDES
        for i in range(6)
    )
    key_qpos = np.concatenate([q_left, np.zeros(4), q_right, np.zeros(4), box_pose[:3, 3], box_q])
    inertia = np.asarray(scene.inertia)
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    return f"""<mujoco model="dual_grasp">
<compiler angle="radian" autolimits="true"/>
<option timestep="{p.timestep}" integrator="implicitfast" cone="elliptic" impratio="{p.impratio}"
        noslip_iterations="{p.noslip_iterations}" noslip_tolerance="{p.noslip_tolerance}" solver="Newton"
        iterations="{p.solver_iterations}" tolerance="{p.solver_tolerance}" gravity="0 0 {-scene.g}"/>
<size memory="10M"/>
<default>
  <default class="visual"><geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/></default>
</default>
<worldbody>
<light pos="0 0 3" dir="0 0 -1"/>
<geom name="floor" type="plane" size="3 3 0.1" contype="2" conaffinity="0" rgba="0.8 0.8 0.8 1"/>
{arms}
<body name="box" pos="{_vec(box_pose[:3, 3])}" quat="{_vec(box_q)}">
<freejoint name="box_free"/>
<inertial pos="0 0 0" mass="{scene.mass}" fullinertia="{_vec(full)}"/>
<geom name="box" type="box" size="{_vec(half)}" contype="0" conaffinity="2" rgba="0.8 0.6 0.3 1"/>
</body>
</worldbody>
<contact>
{pairs}
</contact>
<equality>
<weld name="support" body1="world" body2="box" anchor="0 0 0" solref="{_vec(p.support_solref)}"/>
</equality>
<actuator>
{actuators}
</actuator>
<sensor>
{sensors}
</sensor>
<keyframe>
<key name="home" qpos="{_vec(key_qpos)}"/>
</keyframe>
</mujoco>
"""
