"""Switching plans on the fly in the closed loop: a robust plan runs, the simulated box becomes 20 % heavier,
a nominal re-plan for the new mass from the robust plan's state takes over at its stamp in both controllers,
and the box stays held (real solver, real simulator, the ur10e fidelity profile, no ROS)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dual_grasp.app.closed_loop import ClosedLoopResult, PlanOffer, run_closed_loop
from dual_grasp.control.supervisor import SWITCHED, State
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import Scene
from dual_grasp.planning.planner import PlanOptions, plan_grasp, start_at
from dual_grasp.sim.driver import fidelity_profile
from dual_grasp.sim.simulator import MassChange

T_MASS, T_OFFER, T_SWITCH = 0.5, 0.6, 0.8  # s after s = 0: the mass changes, the re-plan arrives, it takes over


@pytest.fixture(scope="module")
def run(scene: Scene) -> ClosedLoopResult:
    robust = plan_grasp(scene, motion_path("6d1"), "variable", PlanOptions(intervals=16, refine=False, robust=True))
    heavier = dataclasses.replace(scene, mass=1.2 * scene.mass)
    replan = plan_grasp(heavier, motion_path("6d1"), "variable", start=start_at(robust, T_SWITCH))
    return run_closed_loop(robust, scene, hold_time=0.3, profile=fidelity_profile("ur10e"),
                           mass_change=MassChange(1.2, T_MASS), offers=[PlanOffer(T_OFFER, replan, T_SWITCH)])


def test_both_controllers_switch_at_the_stamp(run):
    assert run.refused == ()
    assert [list(x) for x in run.switched] == [[pytest.approx(T_SWITCH, abs=1e-9)]] * 2
    reasons = [reason for *_, reason in run.transitions]
    assert not any(r.startswith(SWITCHED) for r in reasons)  # a switch is no state change: EXECUTING goes on
    k = np.searchsorted(run.t, run.t_start + T_SWITCH)
    assert np.all(run.state[k - 50:k + 50] == int(State.EXECUTING))


def test_the_executed_reference_and_the_squeeze_are_continuous_across_the_switch(run):
    k = int(np.searchsorted(run.t, run.t_start + T_SWITCH))
    ds = np.abs(np.diff(run.s[k - 20:k + 20]))
    assert ds.max() <= 1.2 * np.median(ds)  # no step in s(t) larger than its neighbours'
    dq = np.abs(np.diff(run.qd[k - 20:k + 20], axis=0)).max(axis=(1, 2))  # rad/s per 2 ms, both arms
    assert dq[19] <= 3.0 * np.median(dq) + 1e-3
    fn = run.f_n_true[k - 20:k + 20]
    assert np.abs(np.diff(fn, axis=0)).max() < 1.0  # N per step: the squeeze does not jump


def test_the_box_is_held_through_the_mass_change_and_the_switch(run):
    m = run.metrics
    assert m["aborted"] == 0.0
    assert m["palm_mm"] < 5.0 and m["palm_deg"] < 5.0 and m["slip_mm"] < 2.0 and m["slip_deg"] < 1.0
    assert m["max_sliding_ratio"] < 1.0
    assert run.state[-1].tolist() == [int(State.HOLDING)] * 2
    # the plan finishes when the re-plan ends (run.t_e: the switch time + the re-plan's duration)
    k_hold = next(k for k, j, state, _ in run.transitions if j == 0 and state == int(State.HOLDING))
    assert run.t[k_hold] - run.t_start == pytest.approx(run.t_e, abs=0.01)
