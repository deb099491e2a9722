"""The controller's supervision of the robots and of the other controller (fail-safe halt), its F/T filter,
rest check, software tare, sign and frame checks: the real controller on a real small plan, and the closed
loop with MuJoCo and the ur10e driver model for the faults of the fault catalogue."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dual_grasp.analysis.verdict import FAIL_SAFE, HALTED, SLIP
from dual_grasp.app.closed_loop import run_closed_loop
from dual_grasp.control.admittance import AdmittanceController, Peers, State
from dual_grasp.control.filter import LowPass, lowpass
from dual_grasp.control.gains import load_gains
from dual_grasp.control.supervisor import HALT, Unanswered, frame_fault, peer_fault
from dual_grasp.control.supervisor import HALTED as SUPERVISOR_HALTED
from dual_grasp.control.supervisor import SLIP as SUPERVISOR_SLIP
from dual_grasp.model.kinematics import Arm
from dual_grasp.sim.driver import fidelity_profile, wrench_frame
from dual_grasp.sim.faults import FaultSchedule

DT = 0.002


def _wrench(f_n: float) -> np.ndarray:
    return np.array([0.0, 0.0, -f_n, 0.0, 0.0, 0.0])


def _q(plan, s: float) -> np.ndarray:
    smp = plan.samples
    return np.array([np.interp(s, smp.s, smp.q_left[:, j]) for j in range(6)])


def test_halt_prefixes_are_the_ones_the_verdict_reads():
    assert HALT == FAIL_SAFE and SUPERVISOR_HALTED == HALTED and SUPERVISOR_SLIP == SLIP


def test_lowpass_noise_and_delay():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((20000, 6))
    y = lowpass(x, DT, 40.0)
    assert 0.45 < y[1000:].std() < 0.55, "1 N white noise at 500 Hz leaves 0.5 N at 40 Hz"
    f = LowPass(40.0)
    out = [f.update(np.full(6, 1.0 if k else 0.0), DT)[0] for k in range(200)]
    k63 = int(np.argmax(np.array(out) >= 1 - math.exp(-1)))
    assert k63 * DT == pytest.approx(1 / (2 * math.pi * 40.0), abs=DT)


@pytest.mark.parametrize(("peers", "words", "follow"), [
    (Peers(program_running=(False, True)), "left robot program not running", False),
    (Peers(program_running=(True, False)), "right robot program not running", True),
    (Peers(speed_scaling=(1.0, 0.5)), "right speed scaling 50 %", False),
    (Peers(partner_state=State.ABORTED, partner_reason="x"), "right controller aborted (x)", True),
    (Peers(partner_state=State.STOPPING, partner_reason=HALT + "y"), "right controller halting (y)", False),
    (Peers(partner_age=0.03), "right controller silent for 30 ms", True),
    # a dead controller at reduced speed: its arm runs on, and must be stopped through its driver
    (Peers(speed_scaling=(1.0, 0.5), partner_age=0.03), "right controller silent for 30 ms", True),
])
def test_peer_faults_name_the_arm_and_say_whom_to_follow(peers, words, follow):
    reason, silent, follows = peer_fault("left", peers, 0.02)
    assert words in reason
    assert silent == ("silent" in words)
    assert follows == follow, "the other palm is followed only when its controller does not move it"
    assert peer_fault("left", Peers(partner_state=State.EXECUTING, partner_age=0.019), 0.02) == ("", False, False)


def test_halt_ramps_the_plan_clock_to_rest_and_holds_the_squeeze(scene, short_plan):
    gains = load_gains()
    c = AdmittanceController("left", scene, Arm.from_setup(scene.left), gains, short_plan, 0.0)
    t, s = 0.0, 0.0
    ok = Peers(partner_state=State.EXECUTING)
    while t < 0.4:
        cmd = c.step(t, _q(short_plan, s), _wrench(30.0), _wrench(30.0), DT, peers=ok)
        s = cmd.diagnostics.s
        t += DT
    tau0 = c.supervisor.run.tau
    # the right arm's program stopped; the right controller, alive, halts too and says so at its next step
    bad = Peers(program_running=(True, False), partner_state=State.EXECUTING)
    heard = dataclasses.replace(bad, partner_state=State.STOPPING)
    taus, states = [], []
    while t < 0.4 + gains.halt_time + 0.1:
        cmd = c.step(t, _q(short_plan, s), _wrench(30.0), _wrench(30.0), DT, peers=heard if states else bad)
        s = cmd.diagnostics.s
        taus.append(c.supervisor.run.tau)
        states.append(cmd.state)
        t += DT
    assert states[0] == State.STOPPING and c.reason.startswith("halted: right robot program not running")
    assert states[-1] == State.HOLDING
    # τ runs on by the step the other controller takes to hear of the halt, then by ∫λ = halt_time / 2 and no
    # further: no catch-up
    assert taus[-1] - tau0 == pytest.approx(DT + gains.halt_time / 2, abs=2 * DT)
    assert cmd.diagnostics.f_p_desired == pytest.approx(c.ref.at(taus[-1]).f_p)


@pytest.mark.parametrize("partner", ["unsupervised", "heard", "never heard"])
def test_a_halt_brakes_once_the_other_controller_has_heard_of_it(scene, short_plan, partner):
    """The plan clock slows only when the other controller is no longer EXECUTING (it heard of the halt and halts
    too) or partner_timeout after the halt (it is silent): an arm braking alone would drag the box along the other
    palm, which goes on along the plan or on its last command. Not supervised: at once."""
    gains = load_gains()
    c = AdmittanceController("left", scene, Arm.from_setup(scene.left), gains, short_plan, 0.0)
    running = None if partner == "unsupervised" else Peers(partner_state=State.EXECUTING)
    t = 0.0
    while t < 0.4:
        c.step(t, _q(short_plan, 0.0), _wrench(30.0), _wrench(30.0), DT, peers=running)
        t += DT
    later = Peers(partner_state=State.STOPPING if partner == "heard" else State.EXECUTING)
    t_halt, k = t, 0
    while c.supervisor.run.t_brake == math.inf and k < 100:  # this arm's joint state stale: a blind halt
        c.step(t, _q(short_plan, 0.0), _wrench(30.0), _wrench(30.0), DT, stamps=(t - 0.03, t, t),
               peers=None if running is None else (later if k else running))
        t, k = t + DT, k + 1
    assert c.state == State.STOPPING
    waited = {"unsupervised": 0.0, "heard": DT, "never heard": gains.partner_timeout}[partner]
    assert c.supervisor.run.t_brake - t_halt == pytest.approx(waited, abs=DT / 2)


def test_silent_partner_is_stopped_once(scene, short_plan):
    c = AdmittanceController("left", scene, Arm.from_setup(scene.left), load_gains(), short_plan, 0.0)
    c.step(0.0, _q(short_plan, 0.0), _wrench(30.0), _wrench(30.0), DT, peers=Peers(partner_state=State.EXECUTING))
    silent = Peers(partner_state=State.EXECUTING, partner_age=0.03)
    first = c.step(DT, _q(short_plan, 0.0), _wrench(30.0), _wrench(30.0), DT, peers=silent)
    again = c.step(2 * DT, _q(short_plan, 0.0), _wrench(30.0), _wrench(30.0), DT, peers=silent)
    assert first.stop_partner and not again.stop_partner and first.state == State.STOPPING


def test_the_right_controller_stops_a_silent_left_arm_only_after_the_handback_delay(scene, short_plan):
    """Two controllers stalled together must not stop each other's arms: the left one stops the right arm at
    once, the right one waits handback_delay longer (following the left palm), so the left one's stop or its
    messages reach it first."""
    gains = load_gains()
    c = AdmittanceController("right", scene, Arm.from_setup(scene.right), gains, short_plan, 0.0,
                             partner_arm=Arm.from_setup(scene.left))
    q = _q(short_plan, 0.0)
    c.step(0.0, q, _wrench(30.0), _wrench(30.0), DT, peers=Peers(partner_state=State.EXECUTING))
    stops = []
    for k, age in enumerate((0.025, 0.035, 0.039, 0.041, 0.043), start=1):
        cmd = c.step(k * DT, q, _wrench(30.0), _wrench(30.0), DT, peers=Peers(partner_state=State.EXECUTING,
                                                                              partner_age=age))
        stops.append(cmd.stop_partner)
        assert cmd.state == State.STOPPING
    assert gains.partner_timeout + gains.handback_delay == pytest.approx(0.04)
    assert stops == [False, False, False, True, False], "once, after partner_timeout + handback_delay"
    assert "its arm is stopped through its driver if it stays silent 20 ms more" in c.reason
    # stopped by the left controller meanwhile: its own program is not running, and it stops nobody
    c = AdmittanceController("right", scene, Arm.from_setup(scene.right), gains, short_plan, 0.0,
                             partner_arm=Arm.from_setup(scene.left))
    c.step(0.0, q, _wrench(30.0), _wrench(30.0), DT, peers=Peers(partner_state=State.EXECUTING))
    c.step(DT, q, _wrench(30.0), _wrench(30.0), DT, peers=Peers(partner_state=State.EXECUTING, partner_age=0.03))
    cmd = c.step(2 * DT, q, _wrench(30.0), _wrench(30.0), DT,
                 peers=Peers(program_running=(True, False), partner_state=State.EXECUTING, partner_age=0.05))
    assert not cmd.stop_partner


@pytest.mark.parametrize("pause", ["25ms", "60ms"])
def test_two_controllers_stalled_together_go_on_and_hold_the_box(scene, short_plan, pause):
    """Both controllers paused at once (a host that starves both; their arms on their last commands): neither
    takes its own stall for the other's silence (the other arm's readings reach neither meanwhile, as in
    admittance_node's count), so neither stops the other's arm, the plan goes on and the box is held. Before that
    count was modelled here, each stopped the other's arm after a 60 ms pause and the box fell 0.58 m."""
    res = run_closed_loop(short_plan, scene, hold_time=0.5, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs([f"pause:left@0.8+{pause}", f"pause:right@0.8+{pause}"]))
    m = res.metrics
    assert [n for n in res.notes if "hand_back_control" in n] == []
    assert m["aborted"] == 0.0 and m["palm_mm"] < 5.0 and m["slip_mm"] < 2.0


@pytest.mark.parametrize(("stall", "pause"), [("stall_wrench:left", "right"), ("stall_wrench:right", "left"),
                                               ("stall:left", "right")])
def test_a_blind_halt_while_the_other_controller_stalls_holds_the_box(scene, short_plan, stall, pause):
    """A stream of one arm stops (both controllers halt blind) while the other controller is paused for 50 ms, its
    arm on its last command: the halting one brakes only once the other has heard of it, or finds it silent,
    stops its arm through its driver and follows it. Braking alone at once, along the plan, dragged the box
    16-40 mm along the other palm (6d1)."""
    res = run_closed_loop(short_plan, scene, hold_time=0.5, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs([f"{stall}@0.8+0.1", f"pause:{pause}@0.821+50ms"]))
    m = res.metrics
    assert m["aborted"] == 1.0 and m["palm_mm"] < 5.0 and m["stop_time"] <= 0.5
    assert res.f_n_true.max() <= short_plan.samples.f_p.max() + 10.0


def test_a_controller_that_stalled_follows_the_grasp_the_palms_have(scene, short_plan):
    """The left controller stalled for 25 ms (its arm on its last command) while the right one died: following
    the right palm from the plan's grasp would squeeze or open the box by the drift; from the measured one, the
    palms keep the box."""
    res = run_closed_loop(short_plan, scene, hold_time=0.5, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs(["pause:left@0.8+25ms", "kill:right@0.8"]))
    m = res.metrics
    assert m["aborted"] == 1.0 and m["palm_mm"] < 2.0 and m["slip_mm"] < 1.0
    assert np.abs(res.qd[res.t > res.t_fault + m["stop_time"]]).max() < 0.02


def test_frame_fault_names_the_arm_and_the_cause():
    assert frame_fault("left", "left_tool0_controller", wrench_frame("ur10e", "left")) == ""
    assert frame_fault("right", "right_palm", wrench_frame("ideal", "right")) == ""
    reason = frame_fault("right", "right_tool0", "right_tool0_controller")
    assert "right wrench frame_id 'right_tool0'" in reason and "driver version" in reason


@pytest.mark.parametrize(("fault", "words"), [
    ("sign:left", "left F/T sensor reads the normal force the wrong way"),
    ("sign:right", "right F/T sensor reads the normal force the wrong way"),
    ("frame:right", "right wrench frame_id 'right_tool0'"),
])
def test_sign_and_frame_faults_refuse_the_start_before_the_squeeze_builds(scene, short_plan, fault, words):
    res = run_closed_loop(short_plan, scene, hold_time=0.0, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs([fault]))
    aborts = [(k, r) for k, _, st, r in res.transitions if st == State.ABORTED]
    assert aborts and words in aborts[0][1]
    k = aborts[0][0]
    assert res.t[k] < res.t_start, "refused in the pre-squeeze"
    assert res.f_n_true.max() <= short_plan.samples.f_p[0] + 5.0
    assert res.metrics["aborted"] == 1.0


def test_tare_fail_is_tared_in_software_and_held(scene, short_plan):
    res = run_closed_loop(short_plan, scene, hold_time=0.2, profile=fidelity_profile("ur10e", 1),
                          faults=FaultSchedule.from_specs(["tare_fail:left"]))
    assert any(n.startswith("left F/T force at rest") and "tared" in n for n in res.notes)
    assert not any("right F/T" in n for n in res.notes)
    assert res.metrics["aborted"] == 0.0 and res.metrics["slip_mm"] < 2.0


@pytest.mark.parametrize("fault", ["protective_stop:left@0.3", "program_stop:right@0.3", "kill:left@0.3",
                                   "stall:right@0.3+0.1", "pause:right@0.3+0.05", "kill:left@-0.2"])
def test_robot_and_partner_faults_stop_both_arms_within_half_a_second(scene, short_plan, fault):
    res = run_closed_loop(short_plan, scene, hold_time=0.5, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs([fault]))
    m = res.metrics
    assert m["aborted"] == 1.0 and m["stop_time"] <= 0.5
    assert m["recorded_after_fault"] >= 1.0
    after = res.t > res.t_fault + m["stop_time"]
    assert np.abs(res.qd[after]).max() < 0.02


def test_a_stop_during_the_pre_squeeze_leaves_the_box_on_its_support(scene, short_plan):
    """Both arms stopped part-way through the squeeze ramp (a protective stop 2.2 s before s = 0): the palms
    squeeze too little to carry the box and do not move, so the box stays where it stood, as on a table."""
    res = run_closed_loop(short_plan, scene, hold_time=0.5, profile=fidelity_profile("ur10e", 0),
                          faults=FaultSchedule.from_specs(["protective_stop:left@-2.2"]))
    assert res.metrics["aborted"] == 1.0
    assert res.f_n_true[-1].max() < scene.mass * 9.81 / (2 * scene.mu), "stopped before the squeeze can carry it"
    assert np.linalg.norm(res.object_pos[-1] - res.object_pos[0]) < 1e-3


def test_unanswered_readings_count_from_the_first_after_the_partners_last_message():
    u = Unanswered()
    u.reading(0.000)
    assert math.isinf(u.age), "readings and never a message: silent"
    u.answered()
    for k in range(1, 49):  # a 96 ms stall, then its readings in a burst 0.1 ms apart: not yet answerable
        u.reading(0.100 + 1e-4 * k)
    assert u.age < 0.005
    u.answered()
    assert u.age == 0.0
    for k in range(1, 20):  # a dead controller: its arm's readings keep coming every 2 ms, no message
        u.reading(0.2 + 0.002 * k)
    assert u.age == pytest.approx(0.036)
    u.answered()
    u.reading(0.300)  # a reading after its last message, then this process stalls for 48 ms
    for k in range(24):  # the stall's readings in a burst: the other controller could not answer them yet
        u.reading(0.348 + 1e-5 * k)
    assert u.age < 0.003, "the stall counts as one reading period"
    for k in range(1, 15):  # after the stall it stays silent: counted from the burst
        u.reading(0.348 + 0.002 * k)
    assert u.age == pytest.approx(0.030)
    for k in range(1, 6):  # stalls of this process every 12 ms do not hide a dead controller: 2 ms counted each
        u.reading(0.376 + 0.012 * k)
    assert u.age == pytest.approx(0.040)
