"""Switching plans on the fly in the Supervisor: a re-plan stamped ahead takes over at its stamp with the
reference pose, twist and squeeze continuous; a late, mismatched or other-path plan is refused and the
running plan goes on; a halt before the stamp drops the pending plan. Real plans, no ROS."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dual_grasp.analysis.run import SWITCHED as ANALYSIS_SWITCHED
from dual_grasp.app.closed_loop import hold_plan
from dual_grasp.control.law import rotation_error
from dual_grasp.control.supervisor import SWITCHED, State, Supervisor
from dual_grasp.model.path import motion_path
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import Scene
from dual_grasp.planning.planner import PlanOptions, plan_grasp, start_at

T0 = 3.0  # s, the running plan's s = 0 on the supervisor's clock
AT = 0.8013  # s into the running plan: between two of its samples, as a re-plan's replan_at is
DT = 0.002


@pytest.fixture(scope="module")
def plans(scene: Scene) -> tuple[Plan, Plan]:
    """A short real plan of 6d1 and its re-plan at AT for a box 10 % lighter."""
    running = plan_grasp(scene, motion_path("6d1"), "variable", PlanOptions(intervals=16, refine=False))
    lighter = dataclasses.replace(scene, mass=0.9 * scene.mass)
    return running, plan_grasp(lighter, motion_path("6d1"), "variable", start=start_at(running, AT))


def executing(scene, gains, plan: Plan, t: float) -> Supervisor:
    sup = Supervisor("left", scene, gains)
    sup.load(plan, T0)
    for tk in (T0 - gains.presqueeze_time, T0, t):
        sup.update(tk)
        sup.setpoint(tk)
    assert sup.state == State.EXECUTING
    return sup


def test_a_replan_takes_over_at_its_stamp_with_pose_twist_and_squeeze_continuous(scene, gains, plans):
    running, replan = plans
    t_switch = T0 + AT
    sup = executing(scene, gains, running, t_switch - 0.3)
    old_ref = sup.run.ref
    assert sup.offer(replan, t_switch, t_switch - 0.3) == ""
    steps = np.arange(t_switch - 0.3, t_switch + 0.3, DT)
    samples = []
    for t in steps:
        sup.update(t)
        samples.append((t, *sup.setpoint(t)))
    assert sup.state == State.EXECUTING and sup.switched_at == [t_switch]
    assert sup.reason.startswith(SWITCHED) and SWITCHED == ANALYSIS_SWITCHED
    assert sup.run.t_start == t_switch and sup.run.ref is not old_ref
    k = next(i for i, (t, *_) in enumerate(samples) if t >= t_switch)
    t, new, f_new = samples[k]
    old = old_ref.at(t - T0)  # what the running plan would have commanded at that step
    assert np.linalg.norm(new.p - old.p) < 1e-6  # m
    assert np.linalg.norm(rotation_error(old.R, new.R)) < 1e-6  # rad
    assert np.linalg.norm(new.v - old.v) < 1e-4 and np.linalg.norm(new.w - old.w) < 1e-4  # m/s, rad/s
    assert abs(f_new - old.f_p) < 1e-3 and abs(new.s - old.s) < 1e-6 and abs(new.sd - old.sd) < 1e-4
    # no step across the switch moves the reference more than the steps beside it
    p = np.array([smp.p for _, smp, _ in samples])
    f = np.array([fp for *_, fp in samples])
    jumps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert jumps[k - 1] <= 1.05 * max(jumps[k - 2], jumps[k])
    assert abs(f[k] - f[k - 1]) <= 1.05 * max(abs(f[k - 1] - f[k - 2]), abs(f[k + 1] - f[k])) + 1e-6


def test_a_plan_that_arrives_after_its_stamp_is_refused_and_the_running_plan_goes_on(scene, gains, plans):
    running, replan = plans
    t_switch = T0 + AT
    sup = executing(scene, gains, running, t_switch + 0.004)
    ref = sup.run.ref
    assert sup.offer(replan, t_switch, t_switch + 0.004).startswith("it arrived 4.0 ms after its stamp")
    sup.update(t_switch + 0.006)
    assert sup.pending is None and sup.run.ref is ref and sup.run.t_start == T0 and sup.switched_at == []


def test_a_replan_stamped_at_another_time_than_its_start_is_refused(scene, gains, plans):
    running, replan = plans
    sup = executing(scene, gains, running, T0 + 0.2)
    why = sup.offer(replan, T0 + AT + 0.1, T0 + 0.2)  # its state is the running plan's at AT, not at AT + 0.1
    assert why.startswith("its s at t = 0 is") and sup.pending is None


def test_a_plan_of_another_path_is_refused(scene, gains, plans):
    running, _ = plans
    other = hold_plan(scene, running.samples.r[0], running.samples.theta[0], 30.0)
    sup = executing(scene, gains, running, T0 + 0.2)
    assert sup.offer(other, T0 + AT, T0 + 0.2) == "it follows another path ('hold') than the running plan"


def test_a_plan_offered_outside_executing_is_refused(scene, gains, plans):
    running, replan = plans
    sup = Supervisor("left", scene, gains)
    sup.load(running, T0)
    sup.update(T0 - 0.5)
    assert sup.state == State.PRESQUEEZE
    assert sup.offer(replan, T0 + AT, T0 - 0.5) == "the controller is PRESQUEEZE, not EXECUTING"


def test_a_halt_before_the_stamp_drops_the_pending_plan(scene, gains, plans):
    running, replan = plans
    t_switch = T0 + AT
    sup = executing(scene, gains, running, t_switch - 0.2)
    assert sup.offer(replan, t_switch, t_switch - 0.2) == ""
    sup.halt(t_switch - 0.1, "right robot program not running")
    assert sup.pending is None
    for t in np.arange(t_switch - 0.1, t_switch + 0.1, DT):
        sup.update(t)
        sup.setpoint(t)
    assert sup.switched_at == [] and sup.run.t_start == T0
