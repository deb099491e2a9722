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


def test_the_simulator_scales_the_box_mass_and_inertia(scene):
    from dual_grasp.app.closed_loop import hold_plan
    from dual_grasp.model.kinematics import UR10E_DH
    from dual_grasp.sim.simulator import Simulator

    plan = hold_plan(scene, np.array([0.6, 0.0, 0.45]), np.zeros(3), 30.0)
    box = np.eye(4)
    box[:3, 3] = plan.samples.r[0]
    sim = Simulator(scene, UR10E_DH, box, plan.samples.q_left[0], plan.samples.q_right[0])
    b = sim._box_body
    inertia, world = sim.model.body_inertia[b].copy(), float(sim.model.body_subtreemass[0])
    assert sim.scale_box_mass(1.2) == pytest.approx(1.2 * scene.mass)
    np.testing.assert_allclose(sim.model.body_inertia[b], 1.2 * inertia)
    assert sim.model.body_subtreemass[0] == pytest.approx(world + 0.2 * scene.mass)


@pytest.mark.parametrize("spec", ["1.2", "x@1", "1.2@-0.5", "0@1", "11@1", "1.2@inf", "1.2@nan"])
def test_a_bad_mass_change_names_the_parameter(spec):
    from dual_grasp.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^mass_change: .* is not FACTOR@T"):
        MassChange.parse(spec, "mass_change")
    assert MassChange.parse(" ", "mass_change") is None and MassChange.parse("1.2@1", "x") == MassChange(1.2, 1.0)


def test_the_fake_hardware_refuses_a_bad_mass_change_parameter(ros):
    from rclpy.parameter import Parameter

    from dual_grasp.errors import ConfigError
    from dual_grasp.nodes.fake_hardware_node import FakeHardwareNode

    with pytest.raises(ConfigError, match=r"^mass_change: '1\.2@' is not FACTOR@T"):
        FakeHardwareNode([Parameter("mass_change", value="1.2@")])


def test_an_admittance_node_does_not_load_a_replan_as_a_fresh_plan(ros, scene):
    """A re-plan starts moving: a controller with no running plan (IDLE here) refuses it with one line instead of
    pre-squeezing towards its moving start."""
    from dual_grasp.nodes.admittance_node import AdmittanceNode

    running = plan_grasp(scene, motion_path("6d1"), "variable", PlanOptions(intervals=16, refine=False))
    replan = plan_grasp(scene, motion_path("6d1"), "variable", start=start_at(running, 0.5))
    node = AdmittanceNode(name="admittance_left")
    try:
        node._pending = (replan, 10.0)
        node._take_plan(1.0)
        assert node.ctrl.state == State.IDLE and node.ctrl.ref is None
        assert node.refused == ["the controller is IDLE, not EXECUTING"]
    finally:
        node.destroy_node()
