"""Robustness rows 5-7 of docs/robustness.md: the controller's reaction to dead sensors,
slip and crushing — the real controller on the real kinematics and a real (small) plan, and the
closed loop with the MuJoCo simulator for slip."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dual_grasp.app.closed_loop import run_closed_loop, with_constant_fp
from dual_grasp.control.admittance import AdmittanceController, State
from dual_grasp.control.gains import load_gains
from dual_grasp.control.stop import jerk_limited_stop
from dual_grasp.model.grasp import static_fp_min
from dual_grasp.model.kinematics import Arm

DT = 0.002


def _wrench(f_n: float, f_t: float = 0.0) -> np.ndarray:
    """F/T reading (environment on tool, tool frame) of a palm pressed with f_n and sheared by f_t."""
    return np.array([f_t, 0.0, -f_n, 0.0, 0.0, 0.0])


class Driver:
    """Steps one left controller with perfect tracking (q from the plan at the executed s) on given contact loads:
    a sensor with no tool below it, so the controller adds no tool inertia (``tool_mass`` 0)."""

    def __init__(self, scene, plan) -> None:
        self.plan = plan
        self.gains = dataclasses.replace(load_gains(), tool_mass=0.0)
        self.ctrl = AdmittanceController("left", scene, Arm.from_setup(scene.left), self.gains, plan, t_start=0.0)
        self.t = -DT
        self.s = 0.0

    def q(self) -> np.ndarray:
        smp = self.plan.samples
        return np.array([np.interp(self.s, smp.s, smp.q_left[:, j]) for j in range(6)])

    def step(self, f_n: float, f_t: float = 0.0):
        self.t += DT
        w = _wrench(f_n, f_t)
        cmd = self.ctrl.step(self.t, self.q(), w, w, DT, stamps=(self.t,) * 3)
        if cmd.diagnostics is not None:
            self.s = cmd.diagnostics.s
        return cmd


# ------------------------------------------------------------------------------------ row 5
@pytest.mark.parametrize("fault", ["stale joint state", "stale wrench", "NaN wrench", "NaN joint state"])
def test_row5_fault_halts_blind_and_closes_the_loop_again_when_inputs_return(scene, short_plan, fault):
    d = Driver(scene, short_plan)
    for _ in range(100):
        cmd = d.step(30.0)
    assert cmd.state == State.EXECUTING
    ref, tau = d.ctrl.ref, d.ctrl.supervisor.run.tau
    t = d.t + DT
    q, w, stamps = d.q(), _wrench(30.0), (t, t, t)
    if fault == "stale joint state":
        stamps = (t - 0.0201, t, t)
    elif fault == "stale wrench":
        stamps = (t, t, t - 0.0201)
    elif fault == "NaN wrench":
        w = np.full(6, np.nan)
    else:
        q = q.copy()
        q[0] = np.nan
    cmd = d.ctrl.step(t, q, w, _wrench(30.0), DT, stamps=stamps)
    # moving: the fail-safe halt, blind along the plan (its joint velocities ramped linearly to rest within
    # halt_time) while the inputs are unusable
    assert cmd.state == State.STOPPING and np.allclose(cmd.qd, ref.qd[ref.index(tau)]) and cmd.diagnostics is None
    assert cmd.reason.startswith("halt: ")
    assert ("ms old (limit 20 ms)" if fault.startswith("stale") else "NaN or inf") in cmd.reason
    # 19 ms old is still fresh: the bound is 20 ms
    ok = AdmittanceController("left", scene, Arm.from_setup(scene.left), load_gains(), short_plan, 0.0)
    assert ok.step(0.1, d.q(), _wrench(30.0), _wrench(30.0), DT, stamps=(0.081, 0.1, 0.1)).state == State.EXECUTING
    halt = d.ctrl.gains.halt_time
    t1 = t + DT
    cmd = d.ctrl.step(t1, d.q(), _wrench(30.0), _wrench(30.0), DT, stamps=(t1,) * 3)
    assert cmd.state == State.STOPPING and cmd.diagnostics is not None, "inputs back: the halt closes the loop"
    for k in range(5):
        tk = t + halt + (k + 1) * DT
        cmd = d.ctrl.step(tk, d.q(), _wrench(30.0), _wrench(30.0), DT, stamps=(tk,) * 3)
        assert cmd.state == State.HOLDING and "squeeze kept" in cmd.reason, "at rest, holding the box"
    d.ctrl.load_plan(short_plan, t + halt + 0.5)
    assert d.ctrl.step(t + halt + 0.1, d.q(), _wrench(30.0), _wrench(30.0), DT).state == State.PRESQUEEZE


# ------------------------------------------------------------------------------------ row 6
@pytest.mark.parametrize(("sd0", "sdd0"), [(0.5, 0.0), (0.8, 1.5), (0.6, -0.9), (0.3, -1.7), (0.0, 0.4), (0.0, 0.0)])
def test_row6_jerk_limited_stop_profile(sd0, sdd0):
    j = 5.0
    prof = jerk_limited_stop(sd0, sdd0, j)
    t = np.linspace(0.0, prof.duration + 0.1, 4001)
    ds, sd, sdd, sddd = np.array([prof.at(x) for x in t]).T
    assert sd[-1] == sdd[-1] == sddd[-1] == 0.0 and ds[-1] == pytest.approx(prof.distance)
    assert np.all(sd >= -1e-12), "the path never runs backwards"
    jmax = max(j, sdd0 * sdd0 / (2 * sd0)) if sd0 > 0 and sdd0 < 0 else j
    assert np.all(np.abs(sddd) <= jmax + 1e-12)
    assert np.all(np.abs(np.diff(sdd)) <= jmax * np.diff(t) + 1e-9), "s̈ continuous, slope within the jerk"
    np.testing.assert_allclose(np.gradient(ds, t), sd, atol=2e-3)
    np.testing.assert_allclose(np.gradient(sd, t), sdd, atol=2e-2)
    if sdd0 * sdd0 <= 2 * j * sd0:
        assert prof.jerk == j


def test_row6_slip_for_50_ms_stops_the_path_within_the_jerk_limit_keeping_the_squeeze(scene, short_plan):
    d = Driver(scene, short_plan)
    mu = scene.mu
    for _ in range(200):
        d.step(30.0)
    f_t = 1.2 * mu * 30.0  # measured |f_T| > μ|f_N|
    for _ in range(24):  # 48 ms of slip: not yet a stop
        cmd = d.step(30.0, f_t)
        assert cmd.state == State.EXECUTING and not cmd.diagnostics.slip_detected
    t_stop = None
    history = []
    while d.t < 3.0:
        cmd = d.step(30.0, f_t)
        if cmd.state == State.STOPPING and t_stop is None:
            t_stop, s_stop = d.t, cmd.diagnostics.s
            smp = d.ctrl.ref.at(t_stop)
            prof = jerk_limited_stop(smp.sd, smp.sdd, float(scene.u_max[0]))
        history.append((d.t, cmd.state, cmd.diagnostics.s, cmd.diagnostics.f_p_desired, cmd.diagnostics.slip_detected))
        if cmd.state == State.HOLDING:
            break
    # detect_time after the low-passed ratio crosses 1: a first-order filter reaches 1/1.2 of a step in τ·ln 6
    crossing = math.log(6.0) / (2 * math.pi * d.gains.ft_cutoff)
    assert t_stop is not None and t_stop - 0.4 == pytest.approx(0.05 + crossing, abs=1.5 * DT)
    assert cmd.state == State.HOLDING and d.ctrl.reason.startswith("stopped at s = ")
    assert "slip: friction ratio 1.20 > 1 for 50 ms" in d.ctrl.reason
    stopping = [h for h in history if h[1] == State.STOPPING]
    assert all(h[4] for h in stopping), "slip_detected is reported"
    for t, _, s, f_pd, _ in stopping[1:]:
        assert s == pytest.approx(s_stop + prof.at(t - t_stop)[0], abs=1e-4), "s follows the jerk-limited stop"
        i = int(np.searchsorted(short_plan.samples.s, s))
        f_p = short_plan.samples.f_p
        assert f_pd == pytest.approx(f_p[min(i, len(f_p) - 1)], rel=0.02), "squeeze kept"
    s_held = cmd.diagnostics.s
    for _ in range(20):
        cmd = d.step(30.0, f_t)
    assert cmd.state == State.HOLDING and cmd.diagnostics.s == s_held < 1.0, "at rest before the end"


def test_row6_slip_shorter_than_50_ms_is_ignored(scene, short_plan):
    d = Driver(scene, short_plan)
    for _ in range(100):
        d.step(30.0)
    for _ in range(3):
        for _ in range(20):  # 40 ms of slip, then grip again
            assert d.step(30.0, 1.2 * scene.mu * 30.0).state == State.EXECUTING
        d.step(30.0)
    assert d.step(30.0).state == State.EXECUTING


def test_row6_slip_in_the_simulator_stops_the_path_and_holds_at_rest(scene, short_plan):
    gains = dataclasses.replace(load_gains(), presqueeze_time=1.8, squeeze_ramp_time=1.2)
    run = run_closed_loop(with_constant_fp(short_plan, 15.0), scene, gains, hold_time=0.3)
    states = run.state[:, 0]
    executing = np.flatnonzero(states == State.EXECUTING)
    stopping = np.flatnonzero(states == State.STOPPING)
    holding = np.flatnonzero(states == State.HOLDING)
    assert executing.size and stopping.size and holding.size, "EXECUTING → STOPPING → HOLDING"
    assert executing[-1] < stopping[0] and stopping[-1] < holding[0]
    assert run.slip[stopping[0], :, 0].max() > 0.5, "the box really slipped (ground truth, mm)"
    assert run.s[holding[-1]] == run.s[holding[0]] < 1.0, "the path is at rest before its end"
    assert run.metrics["aborted"] == 0.0


# ------------------------------------------------------------------------------------ row 7
def test_row7_crushing_stops_and_eases_the_squeeze_to_the_safe_level(scene, short_plan):
    d = Driver(scene, short_plan)
    for _ in range(100):
        d.step(30.0)
    crush = short_plan.params.fp_max + 5.0 + 10.0
    for _ in range(24):
        assert d.step(crush).state == State.EXECUTING
    states, f_pd = [], []
    while d.t < 4.0:
        cmd = d.step(crush)
        states.append(cmd.state)
        f_pd.append(cmd.diagnostics.f_p_desired)
    # 50 ms after the low-passed estimate crossed fp_max + 5 N (5/7 of the step: τ·ln 3.5 later)
    delay = math.log(3.5) / (2 * math.pi * d.gains.ft_cutoff)
    assert states.index(State.STOPPING) == pytest.approx(1 + delay / DT, abs=1.5) and states[-1] == State.HOLDING
    assert "crush: f_p 65.0 N > fp_max 50 + 5 N for 50 ms" in d.ctrl.reason
    theta_end = [np.interp(d.s, short_plan.samples.s, short_plan.samples.theta[:, j]) for j in range(3)]
    safe = static_fp_min(scene, short_plan.params.friction_model, theta_end)
    assert f_pd[-1] >= safe * 0.995, "still holds the box at rest where it stopped"
    assert f_pd[-1] == pytest.approx(float(d.ctrl.reason.split("eased to ")[1].split(" N")[0]), abs=0.05)
    assert f_pd[-1] < 0.75 * crush and f_pd[-1] <= min(short_plan.samples.f_p)
    assert max(f_pd[3:]) <= short_plan.samples.f_p.max() and f_pd[-1] < f_pd[0]
    assert np.all(np.diff(f_pd[len(f_pd) // 2:]) <= 1e-9), "eased down, never up"
