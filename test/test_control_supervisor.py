"""Supervisor of one controller: phase times, setpoints of each phase, input faults, the start check,
and the slip / crush reactions, without the admittance law or the kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.control.supervisor import LastingCondition, State, Supervisor, input_fault, smoothstep, start_fault
from dual_grasp.model.grasp import static_fp_min

Q = np.zeros(6)
W = np.zeros(6)




@pytest.fixture(scope="module")
def plan(scene):
    return hold_plan(scene, np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)


def _sup(scene, gains, plan, t_start=3.0) -> Supervisor:
    s = Supervisor("left", scene, gains)
    s.load(plan, t_start)
    return s


def test_smoothstep_is_a_clamped_c2_ramp():
    assert smoothstep(-1.0) == 0.0 and smoothstep(2.0) == 1.0 and smoothstep(0.5) == 0.5
    x = np.linspace(0, 1, 1001)
    y = np.array([smoothstep(v) for v in x])
    assert np.all(np.diff(y) >= 0)
    d1 = np.gradient(y, x)
    assert d1[0] == pytest.approx(0, abs=1e-5) and d1[-1] == pytest.approx(0, abs=1e-5)


@pytest.mark.parametrize(("args", "expected"), [
    ((1.0, Q, W, W, None), ""),
    ((1.0, Q, W, W, (1.0, 0.99, 0.981)), ""),
    ((1.0, Q, W, W, (1.0, 1.0, 0.979)), "right wrench is 21.0 ms old (limit 20 ms)"),
    ((1.0, Q, W, W, (0.97, 1.0, 1.0)), "joint state is 30.0 ms old (limit 20 ms)"),
    ((1.0, Q, W, W, (1.0, -math.inf, 1.0)), "no left wrench received"),
    ((1.0, Q, W, W, (1.0, math.nan, 1.0)), "no left wrench received"),
    ((1.0, np.r_[0, 0, math.nan, 0, 0, 0], W, W, None), "NaN or inf in the joint state"),
    ((1.0, Q, W, np.r_[0, 0, math.inf, 0, 0, 0], (1.0, 1.0, 1.0)), "NaN or inf in the right wrench"),
])
def test_input_faults(args, expected):
    assert input_fault(*args, stale_timeout=0.020) == expected


def test_stale_beats_nan_a_stopped_stream_is_reported_as_stopped():
    assert input_fault(1.0, Q, np.full(6, np.nan), W, (1.0, 0.5, 1.0), 0.020).startswith("left wrench is 500.0 ms")


def test_lasting_condition_needs_an_unbroken_duration():
    c = LastingCondition(0.05)
    assert not any(c.update(0.002 * k, True) for k in range(25))  # 48 ms
    assert c.update(0.050, True)
    assert not c.update(0.052, False) and not c.update(0.054, True)
    assert not c.update(0.102, True) and c.update(0.106, True)


def test_phases_follow_the_clock(scene, gains, plan):
    s = _sup(scene, gains, plan, t_start=3.0)
    assert s.state == State.IDLE and not s.active
    s.update(-0.001)
    assert s.state == State.IDLE
    s.update(0.0)  # t_start − presqueeze_time
    assert s.state == State.PRESQUEEZE and s.active
    smp, f_pd = s.setpoint(gains.squeeze_ramp_time / 2)
    assert f_pd == pytest.approx(0.5 * 30.0) and not np.any(smp.v) and smp.s == 0.0
    _, f_pd = s.setpoint(gains.squeeze_ramp_time + 0.1)
    assert f_pd == pytest.approx(30.0)
    s.update(3.0)
    assert s.state == State.EXECUTING
    s.setpoint(3.0 + 0.3)  # beyond the 0.2 s plan
    s.update(3.3)
    assert s.state == State.HOLDING and s.reason == "plan finished (s = 1), holding"
    s.release(3.4)
    assert s.state == State.RELEASING
    _, f_pd = s.setpoint(3.4 + gains.release_time / 2)
    assert f_pd == pytest.approx(15.0)
    s.update(3.4 + gains.release_time)
    assert s.state == State.IDLE and s.reason == "released"
    s.update(100.0)
    assert s.state == State.IDLE, "a released run does not squeeze again"


def test_abort_latches_until_a_new_plan(scene, gains, plan):
    s = _sup(scene, gains, plan, t_start=0.0)
    s.update(0.0)
    s.abort("test")
    for t in (0.1, 1.0, 10.0):
        s.update(t)
        assert s.state == State.ABORTED and s.reason == "test" and not s.active
    s.release(10.0)
    s.stop(10.0, "x")
    assert s.state == State.ABORTED
    s.load(plan, 20.0)
    assert s.state == State.IDLE
    s.update(20.0)
    assert s.state == State.EXECUTING


def test_start_check_runs_once_at_the_first_presqueeze_step(scene, gains, plan):
    s = _sup(scene, gains, plan, t_start=3.0)
    s.update(0.0)
    smp, _ = s.setpoint(0.0)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = smp.R, smp.p + [0.004, 0.0, 0.0]  # 4 mm: within 5 mm
    assert s.check_start(T, smp) and s.state == State.PRESQUEEZE
    T[:3, 3] = smp.p + [0.05, 0.0, 0.0]
    assert s.check_start(T, smp), "checked once only"
    assert start_fault(T, smp, gains.start_tolerance) == "palm is 50.0 mm / 0.00 deg from the plan start"
    s2 = _sup(scene, gains, plan, t_start=3.0)
    s2.update(0.0)
    assert not s2.check_start(T, smp)
    assert s2.state == State.ABORTED and "50.0 mm" in s2.reason


def test_slip_for_detect_time_stops_an_executing_path(scene, gains, plan):
    s = _sup(scene, gains, plan, t_start=0.0)
    t = 0.0
    s.update(t)
    for _ in range(25):
        s.setpoint(t)
        assert not s.watch(t, 1.5, 30.0)
        t += 0.002
    s.setpoint(t)
    assert s.watch(t, 1.5, 30.0)
    assert s.state in (State.STOPPING, State.HOLDING) and "slip: friction ratio 1.50 > 1 for 50 ms" in s.reason


def test_crushing_eases_the_squeeze_to_the_static_minimum(scene, gains, plan):
    s = _sup(scene, gains, plan, t_start=0.0)
    s.update(0.0)
    crush = plan.params.fp_max + gains.crush_margin + 1.0
    t = 0.0
    while t < 0.05 - 1e-9:
        s.setpoint(t)
        s.watch(t, 0.5, crush)
        t += 0.002
    s.setpoint(t)
    s.watch(t, 0.5, crush)
    assert "crush: " in s.reason and s.state == State.STOPPING
    safe = max(plan.params.fp_min, static_fp_min(scene, plan.params.friction_model, plan.samples.theta[0]))
    assert f"eased to {safe:.1f} N" in s.reason
    _, f_pd = s.setpoint(t + gains.release_time)
    assert f_pd == pytest.approx(safe)
