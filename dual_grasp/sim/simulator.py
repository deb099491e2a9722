"""The MuJoCo fake hardware: two velocity-driven UR10e, F/T sensors, padded palms, the box.

Conventions of the readings (docs/sim.md):

- joint states: ``q`` (6,) rad and ``qd`` (6,) rad/s per side, UR joint order.
- F/T wrench per palm, UR-driver convention (``/<side>/force_torque_sensor_broadcaster/wrench``):
  the wrench the environment exerts on the tool, expressed in the tool (palm) frame, about the
  tool centre point (palm contact centre E), with the static payload (palm disc + pad) compensated
  as the UR controller does once the payload is configured. Pressing the palm onto the box gives
  a negative z force.
- ground truth: the box pose in F_0 and, per palm, the wrench the palm exerts on the object in
  F_0 about the contact point (``/sim/<side>/contact_wrench``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dual_grasp.errors import ConfigError, SimulatorWarning
from dual_grasp.model.rotations import pose_distance
from dual_grasp.model.scene import SIDES, Scene
from dual_grasp.sim.mjcf import JOINT_NAMES, SimParams, build_mjcf

LIFT_SPEED = 1e-3
"""rad/s: a joint of either arm faster than this moves the box off its support (:meth:`Simulator.palms_squeeze`)."""

SETTLE_TIME = 0.1
"""s the scene settles under gravity before t = 0 (:meth:`Simulator._settle`)."""

__all__ = ["MassChange", "Readings", "Simulator", "SimulatorWarning"]


@dataclass(frozen=True)
class MassChange:
    """The box's mass (and inertia) scaled by ``factor`` at ``t`` s after s = 0 of the plan (a fill shifting in,
    a wrong estimate found out): not a fault of a side, so not in the fault schedule, but on its clock."""

    factor: float
    t: float

    @classmethod
    def parse(cls, spec: str, field: str) -> MassChange | None:
        """``FACTOR@T`` (e.g. ``1.2@1.0``: +20 % at 1 s after s = 0); "" = none.

        Raises
        ------
        ConfigError
            Naming ``field`` when the text is not FACTOR@T with 0 < FACTOR ≤ 10 and T ≥ 0 (s).
        """
        if not spec.strip():
            return None
        factor, at, t = spec.strip().partition("@")
        try:
            change = cls(float(factor), float(t)) if at else None
        except ValueError:
            change = None
        if change is None or not (0.0 < change.factor <= 10.0 and 0.0 <= change.t < float("inf")):
            raise ConfigError(field, f"{spec!r} is not FACTOR@T (0 < FACTOR <= 10, T >= 0 s after s = 0), "
                                     "e.g. 1.2@1.0 for +20 % at 1 s")
        return change


@dataclass(frozen=True)
class Readings:
    """What the simulator measures after a step.

    Attributes
    ----------
    t : s, simulation time.
    q, qd : side -> (6,) joint angles (rad) and velocities (rad/s).
    wrench : side -> (6,) F/T reading [f (N), t (N m)], UR-driver convention (see module doc).
    object_pose : (4, 4) box pose F_b in F_0 (ground truth).
    contact_wrench : side -> (6,) wrench the palm exerts on the box, F_0, about the contact point.
    contact_point : side -> (3,) contact point in F_0 (NaN when out of contact).
    """

    t: float
    q: dict[str, np.ndarray]
    qd: dict[str, np.ndarray]
    wrench: dict[str, np.ndarray]
    object_pose: np.ndarray
    contact_wrench: dict[str, np.ndarray]
    contact_point: dict[str, np.ndarray]


class Simulator:
    """Steppable MuJoCo scene (2 ms per step) built from a scene and a DH table.

    Parameters
    ----------
    scene : the scene.
    dh : UR10e DH table (``dual_grasp.model.kinematics.UR10E_DH``).
    box_pose : (4, 4) initial box pose; the support weld holds it there until :meth:`release_support`.
    q_left, q_right : (6,) rad, initial joint angles (palms touching the box at zero force).
    params : simulator settings.
    """

    def __init__(self, scene: Scene, dh: object, box_pose: np.ndarray, q_left: np.ndarray, q_right: np.ndarray,
                 params: SimParams | None = None) -> None:
        self.scene = scene
        # N, the squeeze whose friction carries the box's weight, 2·μ·f_N = m_b·g (palms_squeeze)
        self._carry = scene.mass * float(np.linalg.norm(scene.g_vec)) / (2.0 * scene.mu)
        self.params = params or SimParams()
        self.support_pose = np.array(box_pose, dtype=float)
        """(4, 4) the box pose the support holds (it sags a few µm there under the box's weight)."""
        self.xml = build_mjcf(scene, dh, np.asarray(box_pose, float), np.asarray(q_left, float),
                              np.asarray(q_right, float), self.params)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        m = self.model
        name = mujoco.mj_name2id
        obj = mujoco.mjtObj
        self._qadr = {s: np.array([m.jnt_qposadr[name(m, obj.mjOBJ_JOINT, f"{s}_{j}")] for j in JOINT_NAMES])
                      for s in SIDES}
        self._dadr = {s: np.array([m.jnt_dofadr[name(m, obj.mjOBJ_JOINT, f"{s}_{j}")] for j in JOINT_NAMES])
                      for s in SIDES}
        self._act = {s: np.array([name(m, obj.mjOBJ_ACTUATOR, f"{s}_{j}_vel") for j in JOINT_NAMES]) for s in SIDES}
        self._sens = {s: (m.sensor_adr[name(m, obj.mjOBJ_SENSOR, f"{s}_ft_force")],
                          m.sensor_adr[name(m, obj.mjOBJ_SENSOR, f"{s}_ft_torque")]) for s in SIDES}
        self._ft_site = {s: name(m, obj.mjOBJ_SITE, f"{s}_ft_site") for s in SIDES}
        self._contact_site = {s: name(m, obj.mjOBJ_SITE, f"{s}_contact") for s in SIDES}
        self._pad_body = {s: name(m, obj.mjOBJ_BODY, f"{s}_pad") for s in SIDES}
        self._ft_body = {s: name(m, obj.mjOBJ_BODY, f"{s}_ft") for s in SIDES}
        self._box_body = name(m, obj.mjOBJ_BODY, "box")
        self._box_geom = name(m, obj.mjOBJ_GEOM, "box")
        self._cap_geom = {s: name(m, obj.mjOBJ_GEOM, f"{s}_pad_cap") for s in SIDES}
        self._support = name(m, obj.mjOBJ_EQUALITY, "support")
        # static payload below each F/T site (palm disc + pad): mass and COM in the site frame
        self._payload = {s: float(m.body_subtreemass[self._ft_body[s]]) for s in SIDES}
        self._f6 = np.zeros(6)
        self._settle()
        self._payload_com = {s: self._subtree_com_in_site(s) for s in SIDES}
        self._ref_rel: dict[str, np.ndarray] | None = None

    def _settle(self) -> None:
        """Start at rest, as a cell does: the pads begin on unloaded springs, so they (and the box on its weld)
        settle under gravity for SETTLE_TIME with the arms held; then the arms are put back at their angles, every
        velocity is zeroed and the clock starts at 0. Without it the first 10 ms read up to 2 N of transient, and a
        sensor zeroed then kept it as an offset."""
        m, d = self.model, self.data
        arms = np.concatenate([self._qadr[s] for s in SIDES])
        q_arms = d.qpos[arms].copy()
        d.ctrl[:] = 0.0
        for _ in range(int(round(SETTLE_TIME / m.opt.timestep))):
            mujoco.mj_step(m, d)
        d.qpos[arms] = q_arms
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)

    # ----------------------------------------------------------------- stepping
    @property
    def t(self) -> float:
        """Simulation time, s."""
        return float(self.data.time)

    @property
    def dt(self) -> float:
        """Physics step, s."""
        return float(self.model.opt.timestep)

    def step(self, qd_left: np.ndarray, qd_right: np.ndarray) -> Readings:
        """Apply joint-velocity commands (6,) rad/s per side for one 2 ms step and read the sensors.

        Raises
        ------
        SimulatorWarning
            When MuJoCo reports any warning during the step (the model left its valid regime).
        """
        d = self.data
        d.ctrl[self._act["left"]] = qd_left
        d.ctrl[self._act["right"]] = qd_right
        qvel = d.qvel.copy()
        mujoco.mj_step(self.model, d)
        self.check_warnings()
        # MuJoCo's force sensors take the tools' inertia at qacc, the acceleration before the implicit damping of
        # the velocity actuators: with these stiff servos 3-14 times the velocity change that happens (1.9 times
        # the tool's inertia below 40 Hz). Evaluated again at the step's realised acceleration, which is what a
        # real sensor feels.
        qacc = d.qacc.copy()
        d.qacc[:] = (d.qvel - qvel) / self.dt
        mujoco.mj_rnePostConstraint(self.model, d)
        mujoco.mj_sensorAcc(self.model, d)
        d.qacc[:] = qacc
        return self.readings()

    def check_warnings(self) -> None:
        """Raise :class:`SimulatorWarning` if MuJoCo has counted any warning since the reset."""
        counts = self.data.warning.number  # one array read (~2 µs); iterating the structs costs ~90 µs
        if counts.any():
            kinds = [mujoco.mjtWarning(i).name for i, c in enumerate(counts) if c]
            raise SimulatorWarning(f"MuJoCo warnings at t = {self.t:.3f} s: {', '.join(kinds)}")

    def release_support(self) -> None:
        """Remove the support under the box (deactivate its weld); the palms alone hold it."""
        self.data.eq_active[self._support] = 0
        self._ref_rel = {s: self._pad_in_box(s) for s in SIDES}

    def scale_box_mass(self, factor: float) -> float:
        """Scale the box's mass and inertia by ``factor`` from the next step on (same shape, denser fill); the new
        mass (kg). The subtree masses MuJoCo normalises the centres of mass with follow."""
        m = self.model
        b = self._box_body
        added = float(m.body_mass[b]) * (factor - 1.0)
        m.body_mass[b] *= factor
        m.body_inertia[b] *= factor
        while True:  # the box and every body above it carry the added mass
            m.body_subtreemass[b] += added
            if b == 0:
                break
            b = int(m.body_parentid[b])
        return float(m.body_mass[self._box_body])

    @property
    def supported(self) -> bool:
        """True while the support weld holds the box."""
        return bool(self.data.eq_active[self._support])

    def palms_squeeze(self) -> bool:
        """True when the palms take the box off its support: both press on it with at least the plan's least
        squeeze (``limits.fp_min``, true contact forces), and either squeeze enough to carry its weight by
        friction, 2·μ·f_N ≥ m_b·g with the rubber's true μ, or the arms are moving it.

        The support behaves like a table: the box leaves it once the arms squeeze and lift it (at too little
        squeeze it slips out of the palms, as it would off a table), and stays on it when they do not lift it —
        a controller that never started, or stopped part-way through its pre-squeeze ramp with the arms at
        rest — instead of letting go on the clock alone. The weight test is the sliding one without torsion,
        the weaker condition, so it never holds back a plan whose f_p(0) holds the box.
        """
        R_0l = self.object_pose()[:3, :3] @ self.scene.R_bl
        f_n = [sign * float(R_0l[:, 2] @ self._contact(side)[0][:3]) for sign, side in ((1.0, "left"), (-1.0, "right"))]
        if min(f_n) < self.scene.fp_min:
            return False
        moving = any(float(np.abs(self.data.qvel[self._dadr[s]]).max()) > LIFT_SPEED for s in SIDES)
        return min(f_n) >= self._carry or moving

    def tool(self, side: str) -> tuple[float, np.ndarray]:
        """Mass (kg) and centre of mass ((3,) m, TCP frame) of what hangs below one F/T sensor (palm and pad)."""
        return self._payload[side], self._payload_com[side].copy()

    # ----------------------------------------------------------------- readings
    def readings(self) -> Readings:
        """Sensor values and ground truth at the current state (see module doc for conventions)."""
        d = self.data
        q = {s: d.qpos[self._qadr[s]].copy() for s in SIDES}
        qd = {s: d.qvel[self._dadr[s]].copy() for s in SIDES}
        wrench = {s: self._ft(s) for s in SIDES}
        cw, cp = {}, {}
        for s in SIDES:
            cw[s], cp[s] = self._contact(s)
        return Readings(t=self.t, q=q, qd=qd, wrench=wrench, object_pose=self.object_pose(), contact_wrench=cw,
                        contact_point=cp)

    def joint_angles(self, side: str) -> np.ndarray:
        """(6,) rad, the current joint angles of one arm."""
        return self.data.qpos[self._qadr[side]].copy()

    def object_pose(self) -> np.ndarray:
        """(4, 4) ground-truth pose of F_b in F_0."""
        return _pose(self.data.xmat[self._box_body], self.data.xpos[self._box_body])

    def palm_pose(self, side: str) -> np.ndarray:
        """(4, 4) pose of the rigid palm frame (F/T site, tool centre point) in F_0."""
        i = self._ft_site[side]
        return _pose(self.data.site_xmat[i], self.data.site_xpos[i])

    def pad_pose(self, side: str) -> np.ndarray:
        """(4, 4) pose of the pad's contact face (after the elastic deflection) in F_0."""
        i = self._contact_site[side]
        return _pose(self.data.site_xmat[i], self.data.site_xpos[i])

    def slip(self, side: str) -> tuple[float, float]:
        """True slip of one contact since :meth:`release_support`: (m, rad).

        Motion of the pad's contact face relative to the box frame (contact-vs-box), which excludes
        the elastic pad deflection that a palm-vs-box measure would include. (0, 0) before release.
        """
        if self._ref_rel is None:
            return 0.0, 0.0
        d, angle = pose_distance(self._ref_rel[side], self._pad_in_box(side))
        return float(d), float(angle)

    def _pad_in_box(self, side: str) -> np.ndarray:
        return np.linalg.inv(self.object_pose()) @ self.pad_pose(side)

    def _subtree_com_in_site(self, side: str) -> np.ndarray:
        i = self._ft_site[side]
        R = self.data.site_xmat[i].reshape(3, 3)
        return R.T @ (self.data.subtree_com[self._ft_body[side]] - self.data.site_xpos[i])

    def _ft(self, side: str) -> np.ndarray:
        """Environment-on-tool wrench in the tool frame about the TCP, payload compensated, (6,)."""
        fa, ta = self._sens[side]
        sd = self.data.sensordata
        # MuJoCo's force/torque sensors give the wrench the parent exerts on the sensor subtree.
        f_parent = sd[fa:fa + 3]
        t_parent = sd[ta:ta + 3]
        R = self.data.site_xmat[self._ft_site[side]].reshape(3, 3)
        w = self._payload[side] * (R.T @ self.model.opt.gravity)  # payload weight in the site frame
        c = self._payload_com[side]
        out = np.empty(6)
        out[:3] = -f_parent - w
        out[3:] = -t_parent - (c[1] * w[2] - c[2] * w[1], c[2] * w[0] - c[0] * w[2], c[0] * w[1] - c[1] * w[0])
        return out

    def _contact(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        cap, box = self._cap_geom[side], self._box_geom
        wrench = np.zeros(6)
        point = np.full(3, np.nan)
        for i in range(d.ncon):
            c = d.contact[i]
            if {int(c.geom1), int(c.geom2)} != {cap, box}:
                continue
            mujoco.mj_contactForce(self.model, d, i, self._f6)
            frame = c.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangent 1, tangent 2
            f = frame.T @ self._f6[:3]
            t = frame[0] * self._f6[3]
            sign = 1.0 if int(c.geom1) == cap else -1.0  # force on geom2 from geom1 -> palm on box
            wrench[:3] += sign * f
            wrench[3:] += sign * t
            point = c.pos.copy()
        return wrench, point


def _pose(xmat: np.ndarray, xpos: np.ndarray) -> np.ndarray:
    """(4, 4) pose from MuJoCo's flat (9,) rotation and (3,) position."""
    T = np.eye(4)
    T[:3, :3] = xmat.reshape(3, 3)
    T[:3, 3] = xpos
    return T
