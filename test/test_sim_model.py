"""Simulator model: generated MJCF compiles and steps warning-free, the compiled model carries the scene's
and SimParams' values, matches the DH kinematics, F/T sensors follow the UR-driver convention, and a static
hold at the planned squeeze does not creep."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dual_grasp.analysis.run import palm_accelerations
from dual_grasp.app.closed_loop import hold_plan, run_closed_loop
from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.model.kinematics import UR10E_DH, Arm
from dual_grasp.model.palms import TOOL_MASS, tool_inertia
from dual_grasp.model.path import rot_xyz
from dual_grasp.model.scene import SIDES
from dual_grasp.sim.mjcf import JOINT_NAMES, SimParams, build_mjcf
from dual_grasp.sim.simulator import Simulator, SimulatorWarning

R0 = np.array([0.6, 0.0, 0.4])



@pytest.fixture(scope="module")
def plan(scene):
    return hold_plan(scene, R0, np.zeros(3), 30.0, duration=0.2)


def _sim(scene, plan):
    box = np.eye(4)
    box[:3, 3] = R0
    return Simulator(scene, UR10E_DH, box, plan.samples.q_left[0], plan.samples.q_right[0])


@pytest.mark.parametrize("theta", [(0.0, 0.0, 0.0), (0.3, -0.2, 0.5)])
def test_generated_mjcf_compiles_and_steps_without_warnings(scene, theta):
    plan = hold_plan(scene, R0, np.array(theta), 30.0, duration=0.1)
    box = np.eye(4)
    box[:3, :3] = rot_xyz(theta)
    box[:3, 3] = R0
    xml = build_mjcf(scene, UR10E_DH, box, plan.samples.q_left[0], plan.samples.q_right[0])
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        data.ctrl[:] = 0.05 * rng.standard_normal(model.nu)
        mujoco.mj_step(model, data)
    assert all(int(w.number) == 0 for w in data.warning), [mujoco.mjtWarning(i).name for i, w in
                                                           enumerate(data.warning) if w.number]
    assert np.all(np.isfinite(data.qpos))


def test_palm_sites_match_the_dh_kinematics(scene, plan):
    sim = _sim(scene, plan)
    rng = np.random.default_rng(1)
    for side in SIDES:
        arm = Arm.from_setup(scene.robot(side))
        for _ in range(3):
            q = rng.uniform(-np.pi, np.pi, 6)
            sim.data.qpos[sim._qadr[side]] = q
            mujoco.mj_kinematics(sim.model, sim.data)
            np.testing.assert_allclose(sim.palm_pose(side), arm.fk(q), atol=1e-9)


def test_friction_and_contact_parameters(scene, plan):
    sim = _sim(scene, plan)
    m = sim.model
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.noslip_iterations > 0
    for i in range(m.npair):
        assert m.pair_dim[i] == 4
        np.testing.assert_allclose(m.pair_friction[i, :3], [scene.mu, scene.mu, 2 / 3 * scene.mu * 0.05])
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "box")
    assert m.body_mass[box] == pytest.approx(scene.mass)


def test_static_hold_ft_convention_and_no_creep(scene):
    """Squeezed at 30 N and released: F/T z < 0 (environment pushes the tool back), palm-on-object
    contact wrench along ±n carries half the weight each, creep < 0.01 mm/s, slip excludes pad deflection."""
    plan = hold_plan(scene, R0, np.zeros(3), 30.0, duration=0.2)
    res = run_closed_loop(plan, scene, hold_time=1.5)
    assert res.metrics["aborted"] == 0.0
    assert res.metrics["slip_mm"] < 0.5 and res.metrics["slip_deg"] < 0.5
    late = res.t > res.t[-1] - 1.0
    k0, k1 = np.flatnonzero(late)[[0, -1]]
    creep = np.abs(res.slip[k1, :, 0] - res.slip[k0, :, 0]) / (res.t[k1] - res.t[k0])  # mm/s
    assert np.all(creep < 0.01)
    np.testing.assert_allclose(res.f_n[-1], 30.0, rtol=0.03)
    assert np.all(res.palm_motion[-1, :, 0] > res.slip[-1, :, 0] + 0.3), "palm-vs-box includes pad deflection"
    assert res.metrics["inside_cone"] == 1.0


def test_sensor_readings_signs(scene, plan):
    sim = _sim(scene, plan)
    n = scene.R_bl[:, 2]
    z = np.zeros(6)
    for side in SIDES:
        arm = Arm.from_setup(scene.robot(side))
        T = arm.fk(sim.readings().q[side])
        assert np.allclose(T[:3, 2], n if side == "left" else -n, atol=1e-9)
    # push both palms 2 mm into the box along their z within 0.2 s, box still on its support
    for _ in range(100):
        qd = {}
        r = sim.readings()
        for side in SIDES:
            arm = Arm.from_setup(scene.robot(side))
            T, J = arm.fk_jacobian(r.q[side])
            qd[side] = np.linalg.solve(J, np.concatenate([0.01 * T[:3, 2], np.zeros(3)]))
        r = sim.step(qd["left"], qd["right"])
    for _ in range(50):
        r = sim.step(z, z)
    for side in SIDES:
        assert r.wrench[side][2] < -5.0, "pressing the palm onto the box reads a negative tool-z force"
        sign = 1.0 if side == "left" else -1.0
        assert sign * (r.contact_wrench[side][:3] @ n) > 5.0, "the palm pushes the object along its own z"
        f0 = -(sim.palm_pose(side)[:3, :3] @ r.wrench[side][:3])
        np.testing.assert_allclose(f0, r.contact_wrench[side][:3], atol=0.5)


ALTERED = dict(mass=3.1, mu=0.61, contact_radius=0.04, palm_thickness=0.03, g=9.7,
               inertia=np.array([[0.02, 0.001, 0.0], [0.001, 0.03, 0.002], [0.0, 0.002, 0.025]]))


@pytest.mark.parametrize("altered", [False, True], ids=["shipped", "altered"])
def test_compiled_model_carries_the_scene_and_params(scene, altered):
    """Counts, masses, geom sizes, friction, softness, gains and the keyframe of the compiled model."""
    sc = scene.with_overrides(**ALTERED) if altered else scene
    p = SimParams(timestep=0.001, pad_mass=0.25, cap_radius=0.2, contact_solref=(0.003, 0.9)) if altered \
        else SimParams()
    plan = hold_plan(sc, R0, np.zeros(3), 30.0, duration=0.1)
    box = np.eye(4)
    box[:3, :3] = rot_xyz((0.1, 0.0, -0.2))
    box[:3, 3] = R0
    q = {"left": plan.samples.q_left[0], "right": plan.samples.q_right[0]}
    m = mujoco.MjModel.from_xml_string(build_mjcf(sc, UR10E_DH, box, q["left"], q["right"], p))
    # world + per arm (base, 6 links, F/T body, pad) + box; per arm 6 hinges + 4 pad joints, + free joint
    assert (m.nbody, m.njnt, m.nu, m.npair, m.nsensor, m.neq, m.nkey) == (20, 21, 12, 2, 4, 1, 1)
    assert m.opt.timestep == p.timestep
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -sc.g])

    def body(name):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

    def geom(name):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)

    b = body("box")
    assert m.body_mass[b] == pytest.approx(sc.mass, rel=1e-12)
    np.testing.assert_allclose(np.sort(m.body_inertia[b]), np.linalg.eigvalsh(sc.inertia), rtol=1e-8)
    np.testing.assert_allclose(m.geom_size[geom("box")], np.asarray(sc.box_size) / 2, rtol=1e-10)
    for side in SIDES:
        for i in range(6):
            assert m.body_mass[body(f"{side}_link{i + 1}")] == pytest.approx(p.link_mass[i], rel=1e-12)
        assert m.body_mass[body(f"{side}_ft")] == pytest.approx(p.palm_mass, rel=1e-12)
        assert m.body_mass[body(f"{side}_pad")] == pytest.approx(p.pad_mass, rel=1e-12)
        np.testing.assert_allclose(m.geom_size[geom(f"{side}_palm"), :2], [sc.contact_radius, sc.palm_thickness / 2],
                                   rtol=1e-10)
        assert m.geom_size[geom(f"{side}_pad_cap"), 0] == p.cap_radius
        pair = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"{side}_contact")
        np.testing.assert_allclose(m.pair_friction[pair], [sc.mu, sc.mu, 2 / 3 * sc.mu * sc.contact_radius,
                                                           1e-4, 1e-4], rtol=1e-9)
        np.testing.assert_allclose(m.pair_solref[pair], p.contact_solref)
        np.testing.assert_allclose(m.pair_solimp[pair], p.contact_solimp)
        for name, k in (("shear_x", p.pad_k_shear), ("shear_y", p.pad_k_shear), ("normal", p.pad_k_normal),
                        ("twist", p.pad_k_twist)):
            assert m.jnt_stiffness[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_pad_{name}")] == k
        act = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{side}_{j}_vel") for j in JOINT_NAMES]
        np.testing.assert_array_equal(m.actuator_gainprm[act, 0], p.kv)
        np.testing.assert_array_equal(m.actuator_forcerange[act, 1], p.force_range)
        adr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_{j}")] for j in JOINT_NAMES]
        np.testing.assert_allclose(m.key_qpos[0, adr], q[side], atol=1e-9)
    np.testing.assert_allclose(m.eq_solref[0], p.support_solref)
    box_adr = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "box_free")]
    np.testing.assert_allclose(m.key_qpos[0, box_adr:box_adr + 3], R0, atol=1e-9)


def test_bad_dh_table_is_a_config_error(scene, plan):
    with pytest.raises(ConfigError, match=r"^dh: must have 6 rows"):
        build_mjcf(scene, {"a": [0.0] * 5, "d": [0.0] * 5, "alpha": [0.0] * 5}, np.eye(4),
                   plan.samples.q_left[0], plan.samples.q_right[0])
    with pytest.raises(ConfigError, match=r"^dh: missing"):
        build_mjcf(scene, {"a": [0.0] * 6}, np.eye(4), plan.samples.q_left[0], plan.samples.q_right[0])


def test_simulator_warning_is_a_project_error():
    from dual_grasp import sim

    assert sim.SimulatorWarning is SimulatorWarning
    assert issubclass(SimulatorWarning, DualGraspError) and issubclass(SimulatorWarning, RuntimeError)


def test_ft_readings_carry_the_tool_inertia_that_tool_inertia_puts_back(scene, plan):
    """Palms shaken in free air: the payload-compensated reading is the tool's inertia alone, and adding
    tool_inertia at the palm acceleration differentiated from the poses (as the analysis does) cancels it."""
    sim = _sim(scene, plan)
    assert sim.tool("left")[0] == pytest.approx(TOOL_MASS) and sim.tool("right")[0] == pytest.approx(TOOL_MASS)
    arms = {side: Arm.from_setup(scene.robot(side)) for side in SIDES}
    w = 2 * np.pi * 4.0  # 4 Hz, 5 mm: up to 3.2 m/s² along the palm's x and z
    t, p, R, f = [], {s: [] for s in SIDES}, {s: [] for s in SIDES}, {s: [] for s in SIDES}
    for k in range(700):
        r = sim.readings()
        qd = {}
        for side in SIDES:
            T, J = arms[side].fk_jacobian(r.q[side])
            back = -0.1 * T[:3, 2] if k < 100 else np.zeros(3)  # 20 mm off the box first, then shake
            tk = max(k - 100, 0) * sim.dt
            shake = 0.005 * w * np.cos(w * tk) * (T[:3, 0] + T[:3, 2]) if k >= 100 else np.zeros(3)
            qd[side] = np.linalg.solve(J, np.concatenate([back + shake, np.zeros(3)]))
        r = sim.step(qd["left"], qd["right"])
        if k >= 150:
            t.append(r.t)
            for side in SIDES:
                P = sim.palm_pose(side)
                p[side].append(P[:3, 3])
                R[side].append(P[:3, :3])
                f[side].append(r.wrench[side][:3])
    t = np.array(t)
    for side in SIDES:
        assert not np.any(r.contact_wrench[side]), "the palm is off the box"
        Rs, reading = np.array(R[side]), np.array(f[side])
        a = palm_accelerations(t, np.array(p[side]))
        rest = reading + tool_inertia(Rs, a, TOOL_MASS)[:, :3]
        inner = slice(20, -20)  # the Savitzky-Golay window's ends
        rms = np.sqrt(np.mean(reading[inner] ** 2))
        assert rms > 0.4, "shaking the tool loads its sensor"
        assert np.sqrt(np.mean(rest[inner] ** 2)) < 0.05 * rms
