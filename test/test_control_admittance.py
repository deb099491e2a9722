"""Admittance controller: gains file, phases, signs of the admittance law, joint-speed limits and
input faults (docs/robustness.md row 5), the real controller on the real kinematics, no simulator."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.control import gains as gains_mod
from dual_grasp.control.admittance import AdmittanceController, State
from dual_grasp.control.reference import PlanReference
from dual_grasp.errors import ConfigError
from dual_grasp.model.kinematics import Arm
from dual_grasp.model.palms import tool_inertia
from dual_grasp.model.scene import SIDES
from dual_grasp.resources import config_path

DT = 0.002
ZERO = np.zeros(6)




@pytest.fixture(scope="module")
def plan(scene):
    return hold_plan(scene, np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)


def _ctrl(side, scene, gains, plan, t_start=3.0):
    return AdmittanceController(side, scene, Arm.from_setup(scene.robot(side)), gains, plan, t_start)


def _q0(plan, side):
    return getattr(plan.samples, f"q_{side}")[0]


def test_shipped_gains_are_the_papers(gains):
    np.testing.assert_array_equal(gains.M_t, [200, 200, 50])
    np.testing.assert_array_equal(gains.D_t, [2400, 2400, 3600])
    np.testing.assert_array_equal(gains.K_t, [500, 500, 100])
    np.testing.assert_array_equal(gains.M_r, [15, 15, 15])
    np.testing.assert_array_equal(gains.D_r, [1200, 1200, 1200])
    np.testing.assert_array_equal(gains.K_r, [400, 400, 400])
    assert gains.k_pose == 20.0 and gains.stale_timeout == 0.02


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d.pop("pose_feedback"), "pose_feedback"),
    (lambda d: d.update(extra=1), "extra"),
    (lambda d: d["translational"].update(M=[200, 200]), "translational.M"),
    (lambda d: d["rotational"].update(M=[0, 15, 15]), "rotational.M"),
    (lambda d: d.update(stale_timeout=float("nan")), "stale_timeout"),
    (lambda d: d.update(squeeze_ramp_time=9.0), "squeeze_ramp_time"),
])
def test_bad_gains_name_the_key(mutate, key):
    d = yaml.safe_load(config_path("admittance.yaml").read_text())
    mutate(d)
    with pytest.raises(ConfigError, match=key):
        gains_mod.gains_from_dict(d)


def test_idle_without_plan_commands_zero(scene, gains, plan):
    c = AdmittanceController("left", scene, Arm.from_setup(scene.left), gains)
    cmd = c.step(0.0, _q0(plan, "left"), ZERO, ZERO, DT)
    assert cmd.state == State.IDLE and not np.any(cmd.qd)


def test_presqueeze_pushes_both_palms_into_the_box(scene, gains, plan):
    """No force measured while f_pd ramps up: each palm is commanded along its own z (into the box)."""
    for side in SIDES:
        c = _ctrl(side, scene, gains, plan)
        arm = Arm.from_setup(scene.robot(side))
        q = _q0(plan, side)
        for k in range(600):
            cmd = c.step(k * DT, q, ZERO, ZERO, DT)
        assert cmd.state == State.PRESQUEEZE
        v = arm.jacobian(q) @ cmd.qd
        z = arm.fk(q)[:3, 2]
        assert v[:3] @ z > 1e-5 and np.linalg.norm(np.cross(v[:3], z)) < 1e-3 * np.linalg.norm(v[:3])
        assert cmd.diagnostics.f_p_desired > 0 and cmd.diagnostics.f_p_estimated == pytest.approx(0.0)


def test_measured_overforce_backs_the_palm_off(scene, gains, plan):
    """At full squeeze, measuring 10 N more than f_p makes the palm retreat (sign of eq 31a)."""
    for side in SIDES:
        c = _ctrl(side, scene, gains, plan, t_start=0.0)
        f = 40.0
        w = np.array([0.0, 0.0, -f, 0.0, 0.0, 0.0])  # both palms pressed with 40 N (tool frame)
        q = _q0(plan, side)
        cmd = c.step(0.001, q, w, w, DT)
        arm = Arm.from_setup(scene.robot(side))
        v = arm.jacobian(q) @ cmd.qd
        assert cmd.state == State.EXECUTING
        assert cmd.diagnostics.f_p_estimated == pytest.approx(f, rel=1e-6)
        assert v[:3] @ arm.fk(q)[:3, 2] < 0


def test_phases_hold_stop_release(scene, gains, plan):
    c = _ctrl("left", scene, gains, plan, t_start=0.0)
    q = _q0(plan, "left")
    states = []
    t = 0.0
    for _ in range(200):
        states.append(c.step(t, q, ZERO, ZERO, DT).state)
        t += DT
    assert State.EXECUTING in states and states[-1] == State.HOLDING
    c.release(t)
    cmd = c.step(t, q, ZERO, ZERO, DT)
    assert cmd.state == State.RELEASING
    for _ in range(int(gains.release_time / DT) + 2):
        t += DT
        cmd = c.step(t, q, ZERO, ZERO, DT)
    assert cmd.state == State.IDLE and not np.any(cmd.qd)
    c.load_plan(plan, t + 0.001)
    t += DT
    assert c.step(t, q, ZERO, ZERO, DT).state == State.EXECUTING
    c.stop(t)
    assert c.state == State.STOPPING
    for _ in range(int(1.0 / DT)):
        t += DT
        cmd = c.step(t, q, ZERO, ZERO, DT)
    assert cmd.state == State.HOLDING


def test_joint_speed_limits_hold_on_every_command(scene, gains, plan):
    fast = dataclasses.replace(gains, k_pose=1e4)
    c = AdmittanceController("right", scene, Arm.from_setup(scene.right), fast, plan, 0.0)
    q = _q0(plan, "right") + 0.2  # far from the plan: huge pose feedback
    q0 = _q0(plan, "right")
    c.step(0.0, q0, ZERO, ZERO, DT)  # starts at the plan start (passes the start check)
    for k in range(1, 20):
        cmd = c.step(k * DT, q, ZERO, ZERO, DT)
        assert np.all(np.abs(cmd.qd) <= scene.qd_hw_max * (1 + 1e-12))
    assert np.max(np.abs(cmd.qd) / scene.qd_hw_max) == pytest.approx(1.0)


@pytest.mark.parametrize("fault", ["stale_wrench", "stale_q", "nan_wrench", "nan_q"])
def test_lost_inputs_while_moving_halt_blind_until_they_return(scene, gains, short_plan, fault):
    plan = short_plan
    tau0 = 0.5 * plan.t_e
    c = _ctrl("left", scene, gains, plan, t_start=-tau0)  # the first step is half-way: the arm moves
    q = plan.samples.q_left[int(np.searchsorted(plan.samples.t, tau0))]
    cmd = c.step(0.0, q, ZERO, ZERO, DT, stamps=(0.0, 0.0, 0.0))
    assert cmd.state == State.EXECUTING
    t = 0.010

    def lost(now: float) -> tuple:
        """(q, wrench_left, stamps) of a step at ``now`` whose inputs are still unusable."""
        stamps, wl, qq = (now, now, now), ZERO, q
        if fault == "stale_wrench":
            stamps = (now, now, t - 0.021)
        elif fault == "stale_q":
            stamps = (t - 0.025, now, now)
        elif fault == "nan_wrench":
            wl = np.full(6, np.nan)
        else:
            qq = q.copy()
            qq[2] = np.nan
        return qq, wl, stamps

    tau = c.supervisor.run.tau + t  # the plan time at the halt, 10 ms after the last step (not the last step's)
    qq, wl, stamps = lost(t)
    cmd = c.step(t, qq, wl, ZERO, DT, stamps=stamps)
    assert cmd.state == State.STOPPING and cmd.reason.startswith("halt: ") and cmd.diagnostics is None
    ref = c.ref
    assert np.any(cmd.qd)
    np.testing.assert_allclose(cmd.qd, ref.qd[ref.index(tau)], err_msg="blind halt: the plan's joint velocities")
    T = gains.halt_time
    qq, wl, stamps = lost(t + T / 2)
    half = c.step(t + T / 2, qq, wl, ZERO, DT, stamps=stamps)
    assert half.state == State.STOPPING and half.diagnostics is None, "still blind"
    # λ = 1/2, τ advanced by ∫λ = 3T/8
    np.testing.assert_allclose(half.qd, 0.5 * ref.qd[ref.index(tau + 3 * T / 8)], atol=1e-12)
    back = t + T / 2 + DT
    cmd = c.step(back, q, ZERO, ZERO, DT, stamps=(back,) * 3)
    assert cmd.state == State.STOPPING and cmd.diagnostics is not None, "inputs back: the halt closes the loop again"
    assert cmd.diagnostics.f_p_desired == pytest.approx(float(np.interp(c.supervisor.run.tau, plan.samples.t,
                                                                         plan.samples.f_p))), "squeeze kept"
    t += T + 2 * DT
    cmd = c.step(t, q, ZERO, ZERO, DT, stamps=(t,) * 3)
    assert cmd.state == State.HOLDING and "squeeze kept" in cmd.reason
    qq, wl, stamps = lost(t + DT)
    cmd = c.step(t + DT, qq, wl, ZERO, DT, stamps=stamps)
    assert cmd.state == State.HOLDING and not np.any(cmd.qd), "lost at rest, box in the air: zero velocity"
    assert cmd.reason.startswith("holding blind: ") and c.notes, "said once, in a note for the node's log"
    cmd = c.step(t + 2 * DT, q, ZERO, ZERO, DT, stamps=(t + 2 * DT,) * 3)
    assert cmd.state == State.HOLDING and cmd.diagnostics is not None, "inputs back: the squeeze regulated again"
    assert cmd.reason.startswith("holding, the squeeze regulated again")
    c.load_plan(plan, t + 3 * DT)
    cmd = c.step(t + 3 * DT, _q0(plan, "left"), ZERO, ZERO, DT, stamps=(t + 3 * DT,) * 3)
    assert cmd.state == State.EXECUTING, "a new plan re-arms"


def test_lost_inputs_in_the_presqueeze_pause_it_and_refuse_the_start_beyond_halt_time(scene, gains, plan):
    """The box on its support: inputs lost in the pre-squeeze give zero velocity (PRESQUEEZE, ``pre-squeeze
    paused: ...``, said once), the ramp goes on when they return within halt_time; lost for longer, ABORTED."""
    c = _ctrl("left", scene, gains, plan)
    q = _q0(plan, "left")
    for k in range(600):
        cmd = c.step(k * DT, q, ZERO, ZERO, DT)
    assert cmd.state == State.PRESQUEEZE and np.any(cmd.qd)
    t = 600 * DT
    for k in range(10):  # 20 ms of a stale joint state
        cmd = c.step(t + k * DT, q, ZERO, ZERO, DT, stamps=(t - 0.025, t + k * DT, t + k * DT))
        assert cmd.state == State.PRESQUEEZE and not np.any(cmd.qd), "paused: zero velocity"
    assert cmd.reason.startswith("pre-squeeze paused: joint state is 25.0 ms old") and len(c.notes) == 1
    t += 10 * DT
    cmd = c.step(t, q, ZERO, ZERO, DT, stamps=(t,) * 3)
    assert cmd.state == State.PRESQUEEZE and np.any(cmd.qd) and cmd.diagnostics is not None, "the ramp goes on"
    assert cmd.reason.startswith("pre-squeeze resumed: the inputs are back (joint state is 25.0 ms old")
    assert len(c.notes) == 2
    lost = t + DT
    for k in range(int(round(gains.halt_time / DT))):  # up to halt_time: paused
        now = lost + k * DT
        cmd = c.step(now, q, ZERO, ZERO, DT, stamps=(lost - 0.025, now, now))
        assert cmd.state == State.PRESQUEEZE, k
    now = lost + gains.halt_time + DT
    cmd = c.step(now, q, ZERO, ZERO, DT, stamps=(lost - 0.025, now, now))
    assert cmd.state == State.ABORTED and not np.any(cmd.qd), "the box on its support: the start is refused"
    assert f"for more than {gains.halt_time:g} s in the pre-squeeze" in cmd.reason


def test_palm_away_from_plan_start_aborts(scene, gains, plan):
    c = _ctrl("left", scene, gains, plan, t_start=3.0)
    q = _q0(plan, "left") + np.array([0.05, 0, 0, 0, 0, 0])
    cmd = c.step(0.0, q, ZERO, ZERO, DT)
    assert cmd.state == State.ABORTED and "from the plan start" in cmd.reason


@pytest.mark.parametrize("tool_mass", [0.3, 0.0])
def test_the_tools_inertia_is_added_back_at_the_planned_palm_accelerations(scene, short_plan, gains, tool_mass):
    """Both sensors read 30 N of contact less the tool's inertia at the plan's palm accelerations (each palm's own
    reference): with ``tool_mass`` the controller measures the 30 N; without, it reads the inertia as load."""
    m = 0.3
    ctrl = AdmittanceController("left", scene, Arm.from_setup(scene.left),
                                dataclasses.replace(gains, tool_mass=tool_mass), short_plan, t_start=0.0)
    refs = {side: PlanReference(short_plan, scene, side) for side in SIDES}
    smp = short_plan.samples
    contact = np.array([0.0, 0.0, -30.0, 0.0, 0.0, 0.0])  # 30 N pushing on the box, tool frame
    errors, inertia = [], []
    t = 0.0
    while t < short_plan.t_e:
        q = np.array([np.interp(t, smp.t - smp.t[0], smp.q_left[:, j]) for j in range(6)])
        readings = {}
        for side, ref in refs.items():
            p = ref.at(t)
            readings[side] = contact - tool_inertia(p.R, p.a, m)
            inertia.append(abs(m * p.a @ p.R[:, 2]))
        cmd = ctrl.step(t, q, readings["left"], readings["right"], DT, stamps=(t,) * 3)
        assert cmd.state == State.EXECUTING
        if t > 0.05:  # the low-pass settled on the first readings
            errors.append(max(abs(cmd.diagnostics.f_n_left - 30.0), abs(cmd.diagnostics.f_n_right - 30.0)))
        t += DT
    if tool_mass:
        assert max(errors) < 0.1 * max(inertia), "the inertia is added back (what remains is the filter's lag)"
    else:
        assert max(errors) > 0.8 * max(inertia), "left in, the inertia reads as load"
    assert max(inertia) > 0.15  # N along the normals: the short plan's palms accelerate up to 0.65 m/s² there
