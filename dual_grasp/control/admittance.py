"""One robot's admittance controller (paper §4, Fig. 5): pure numpy, steppable, no ROS.

Per step (docs/control.md):

1. the supervisor (:mod:`~dual_grasp.control.supervisor`) advances the phase, checks the inputs, the
   robots and the other controller (:class:`~dual_grasp.control.supervisor.Peers`) and gives the
   setpoint: desired palm pose/twist of this robot and the desired internal wrench
   h_pd = [f_p·n; 0] (pre-squeeze: ramped f_p(0) at the start pose);
2. the F/T readings of both palms, low-passed (:mod:`~dual_grasp.control.filter`), tared and with the
   tools' inertia at the planned palm accelerations added back (``tool_mass``), become the internal
   wrench h_p = V†·h_{l,r} (eq 9, :mod:`~dual_grasp.control.wrench`); before the pre-squeeze the
   readings at rest are checked against the expected palm load and tared, during it the measured normal
   forces must not go the other way (sign);
3. Δh_p = h_pd − h_p, signed for this robot (the right palm carries −f_p, −t_p, eq 10), rotated
   into the desired palm frame, drives the admittance law (eqs 31-32, :mod:`~dual_grasp.control.law`);
4. commanded twist plus pose feedback, q̇_c = J(q)⁻¹ξ (eq 34) scaled down uniformly to the hardware
   joint-speed limits;
5. the measured friction ratio and internal force go back to the supervisor, which stops the path on
   slip and eases the squeeze on crushing.

A fault while the plan moves the arm does not freeze it: the last command ramps linearly to zero within
``halt_time`` (the partner halts along the plan in the same time), so the box is not wrenched.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from dual_grasp.control.filter import LowPass, RestWindow
from dual_grasp.control.gains import AdmittanceGains
from dual_grasp.control.law import AdmittanceLaw, joint_velocities
from dual_grasp.control.reference import PalmSample, PlanReference
from dual_grasp.control.supervisor import (
    MOVING,
    LastingCondition,
    Peers,
    State,
    Supervisor,
    frame_fault,
    input_fault,
    peer_fault,
    rest_fault,
)
from dual_grasp.control.wrench import estimate_wrench
from dual_grasp.model.friction import cone_ratio, sliding_weights
from dual_grasp.model.palms import tool_inertia
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import SIDES, Scene

__all__ = ["AdmittanceController", "ArmKinematics", "Command", "Diagnostics", "Peers", "State"]

REST_WINDOW = 0.1  # s of readings at rest before the pre-squeeze that the rest check and the tare average
SIGN_TIME = 0.01  # s a wrong-way normal force must last to be a sign fault (filtered noise stays below 1 N)


class ArmKinematics(Protocol):
    """What the controller needs of a robot model (``dual_grasp.model.kinematics.Arm``)."""

    def fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(4, 4) palm pose and (6, 6) palm Jacobian (rows [v; ω], F_0 axes) for joint angles q (6,)."""


@dataclass(frozen=True)
class Diagnostics:
    """What one step did (the fields of ``AdmittanceState``).

    Attributes
    ----------
    s : path parameter being executed.
    f_p_desired, f_p_estimated : N, desired and measured (eq 9) internal force along n_l.
    h_pd, h_p : (6,) desired and measured internal wrench in F_l [N, N m].
    f_n_left, f_n_right : N, measured pushing normal force of each palm (> 0 when pushing).
    pose_offset_position : (3,) m, admittance position offset R_d·Δr_cd in F_0.
    pose_offset_rotation : (3,) ε_cd, vector part of the orientation offset quaternion.
    commanded_twist : (6,) [m/s, rad/s] in F_0, including pose feedback.
    friction_ratio : max over palms of measured |f_T|/(μ|f_N|).
    slip_detected : friction_ratio has been above the gains' slip_ratio for at least detect_time.
    """

    s: float
    f_p_desired: float
    f_p_estimated: float
    h_pd: np.ndarray
    h_p: np.ndarray
    f_n_left: float
    f_n_right: float
    pose_offset_position: np.ndarray
    pose_offset_rotation: np.ndarray
    commanded_twist: np.ndarray
    friction_ratio: float
    slip_detected: bool


@dataclass(frozen=True)
class Command:
    """Output of a step: joint velocities (6,) rad/s, the state, why it last changed, diagnostics.

    ``stop_partner`` is True at the step that found the other controller silent for ``partner_timeout`` (the right
    controller: ``partner_timeout + handback_delay``; :meth:`AdmittanceController._stop_partner`): its arm keeps its
    last command (a UR forward velocity controller holds it) and must be stopped through its driver
    (``io_and_status_controller/hand_back_control`` or ``dashboard_client/stop``).
    """

    qd: np.ndarray
    state: State
    reason: str
    diagnostics: Diagnostics | None
    stop_partner: bool = False


HOLD_BLIND = "holding blind: "  # the reason while HOLDING without usable inputs (lose_inputs)
PAUSED = "pre-squeeze paused: "  # the reason while PRESQUEEZE without usable inputs (lose_inputs)


class AdmittanceController:
    """Admittance control of one palm (eqs 9, 31-34), steppable at any rate (500 Hz nominal).

    The composition of a :class:`~dual_grasp.control.supervisor.Supervisor` (phases, faults),
    :func:`~dual_grasp.control.wrench.estimate_wrench` (eq 9) and an
    :class:`~dual_grasp.control.law.AdmittanceLaw` (eqs 31-34).

    Parameters
    ----------
    side : "left" | "right".
    scene : the scene (contact geometry, μ, hardware joint-speed limits).
    arm : kinematics of this robot (palm pose and Jacobian in F_0).
    gains : admittance gains and timings (``load_gains()``).
    plan, t_start : optionally a plan to load at once, with the time (s, same clock as ``step``)
        at which s = 0 is executed; the pre-squeeze runs during the ``presqueeze_time`` before it.
    partner_arm : kinematics of the other robot, for a fail-safe stop that follows the other palm
        (None: such a stop follows the plan to rest instead).
    """

    def __init__(self, side: str, scene: Scene, arm: ArmKinematics, gains: AdmittanceGains,
                 plan: Plan | None = None, t_start: float = 0.0, partner_arm: ArmKinematics | None = None) -> None:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        self.side = side
        self.scene = scene
        self.arm = arm
        self.partner_arm = partner_arm
        self.gains = gains
        self.sigma = 1.0 if side == "left" else -1.0  # sign of h_p in this palm's wrench (eq 10)
        self.supervisor = Supervisor(side, scene, gains)
        self.law = AdmittanceLaw(gains)
        self._qd_max = np.asarray(scene.qd_hw_max, dtype=float)
        self._sliding = sliding_weights(scene.mu)
        self._t_prev: float | None = None
        self._filters = {s: LowPass(gains.ft_cutoff) for s in SIDES}
        self._rest = {s: RestWindow(REST_WINDOW) for s in SIDES}
        self.offset = {s: np.zeros(6) for s in SIDES}
        self._sign = {s: LastingCondition(SIGN_TIME) for s in SIDES}
        self._qd_last = np.zeros(6)
        self._brake: tuple[float, float] | None = None  # (start time, plan time then) of a blind halt
        self._blind = False  # the halt in progress, or HOLDING, runs without usable inputs (lose_inputs)
        self._lost = ""  # why they were lost
        self._t_lost = math.inf  # s, since when (a pre-squeeze pauses for at most halt_time)
        self._follow: tuple[np.ndarray, np.ndarray] | None = None  # the other palm's newest (4, 4) pose, (6,) twist
        self._q_seen: np.ndarray | None = None  # (6,) rad, this arm's joint angles: newest fresh, or dead-reckoned
        self._grasp: tuple[np.ndarray, np.ndarray] | None = None  # this palm's setpoint in the other palm's frame
        self._partner_silent = False  # the other controller was found silent during this grasp
        self._partner_stopped = False  # and its arm stopped through its driver
        self._judge_rest = True
        self.notes: list[str] = []  # warnings for the caller to log (software tare), oldest first
        if plan is not None:
            self.load_plan(plan, t_start)

    @property
    def state(self) -> State:
        """The current state."""
        return self.supervisor.state

    @property
    def reason(self) -> str:
        """Why the state last changed."""
        return self.supervisor.reason

    @property
    def ref(self) -> PlanReference | None:
        """The loaded plan's palm trajectories (None before a plan)."""
        run = self.supervisor.run
        return None if run is None else run.ref

    @property
    def active(self) -> bool:
        """True while the controller commands the robot (pre-squeeze to release)."""
        return self.supervisor.active

    # ----------------------------------------------------------------- commands from outside
    def load_plan(self, plan: Plan, t_start: float) -> None:
        """Load a plan whose s = 0 is executed at ``t_start``; re-arms an ABORTED controller.

        Precomputes both palm trajectories (the expensive part) so that steps only interpolate.
        """
        # the readings at rest are judged only for a grasp that starts open (nothing loaded, or released): after an
        # abort, or with a plan replacing a running one, the palms may hold the box and the sensors read its squeeze
        self._judge_rest = self.supervisor.state == State.IDLE
        self.supervisor.load(plan, t_start)
        self.law.reset()
        self._t_prev = None
        for side in SIDES:
            self._filters[side].reset()
            self._rest[side] = RestWindow(REST_WINDOW)
            self.offset[side] = np.zeros(6)
            self._sign[side] = LastingCondition(SIGN_TIME)
        self._brake = None
        self._blind = False
        self._follow = None
        self._grasp = None
        self._qd_last = np.zeros(6)
        self._partner_silent = False
        self._partner_stopped = False

    def offer_plan(self, plan: Plan, t_switch: float, t: float) -> str:
        """Switch to the re-plan ``plan`` at its stamp ``t_switch`` (s), offered at time ``t`` (s), keeping the
        law's offsets, the filters, the tare and the slip and crush detectors; "" when it is pending, else why it
        is refused and the running plan goes on (:meth:`~dual_grasp.control.supervisor.Supervisor.offer`)."""
        return self.supervisor.offer(plan, t_switch, t)

    @property
    def switched_at(self) -> list[float]:
        """s, the stamps of the re-plans this run has switched to."""
        return self.supervisor.switched_at

    def release(self, t: float) -> None:
        """Start opening the grasp at time t: ramp the internal force to 0, then go IDLE."""
        self.supervisor.release(t)

    def stop(self, t: float, reason: str = "stop requested") -> None:
        """Controlled stop: bring the path speed to rest within the jerk limit, keeping the squeeze.

        See :meth:`~dual_grasp.control.supervisor.Supervisor.stop`.
        """
        self.supervisor.stop(t, reason)

    def abort(self, reason: str, t: float | None = None) -> None:
        """Latch ABORTED until a new plan is loaded.

        With the time ``t`` (s) of a fault while the plan moves the arm (inputs lost), the arm is brought to
        rest blind along the plan: q̇ = q̇_plan(τ)·λ with τ̇ = λ = 1 − (t − t_fault)/halt_time, the feedforward
        of the other controller's halt (:meth:`braking`); otherwise zero velocity at once.
        """
        moving = self.supervisor.state in MOVING
        run = self.supervisor.run
        self.supervisor.abort(reason)
        if t is not None and moving and self._brake is None and run is not None:
            self._brake = (t, run.tau)

    def braking(self, t: float) -> bool:
        """True while a blind halt (:meth:`abort` while moving, or :meth:`lose_inputs`) is not yet at rest at
        time t (s)."""
        if self.supervisor.halting and self._blind:
            return True
        return self._brake is not None and t - self._brake[0] < self.gains.halt_time

    def lose_inputs(self, t: float, reason: str) -> None:
        """The inputs are unusable from time t (s): a stream stale or silent, or not finite.

        While the plan moves the arm, the fail-safe halt starts (:meth:`Supervisor.halt`: squeeze kept, plan
        clock slowing to rest within ``halt_time``) and runs blind — q̇ = q̇_plan(τ)·λ, the feedforward of the
        other controller's halt — only for as long as the inputs stay unusable: when they return, the halt
        closes the loop again on pose and squeeze and ends HOLDING. A stream that stalls for a moment then
        costs a stop, not the box; the blind feedforward alone lets the palms drift apart with the arms' lag
        (3d1 at 0.9 rad/s: the squeeze fell from 31 N to 13 N in 0.25 s and the box dropped). HOLDING (the box
        in the air, at rest): zero velocity while the inputs are lost, the squeeze regulated again when they
        return; a latched zero velocity lets the squeeze leak away under the arms' velocity servos (a 25 ms
        silence 0.8 s into a hold, realtime 3d1: the box slid 119 mm out of the palms). Otherwise (the box on
        its support) the pre-squeeze pauses: zero velocity while the inputs are lost, the ramp taken up again on
        its clock when they return within ``halt_time`` (a host stall of 20-30 ms refused most realtime starts,
        README), ABORTED beyond that (s = 0 coming meanwhile: the halt above); being released: ABORTED at once.
        """
        sup = self.supervisor
        if sup.state in MOVING or sup.halting:
            self._blind = True
            sup.halt(t, reason)
        elif sup.state == State.HOLDING:
            self._blind = True
            if not sup.reason.startswith(HOLD_BLIND):  # said once (a blind halt may have ended here)
                self._lost = reason
                sup.reason = f"{HOLD_BLIND}{reason}; zero velocity until the inputs return"
                self.notes.append(f"{self.side}: {sup.reason}")
        elif sup.state == State.PRESQUEEZE:
            if not self._blind:  # said once
                self._blind, self._lost, self._t_lost = True, reason, t
                sup.reason = f"{PAUSED}{reason}; zero velocity until the inputs return"
                self.notes.append(f"{self.side}: {sup.reason}")
            elif t - self._t_lost > self.gains.halt_time:
                self.abort(f"{self._lost}, for more than {self.gains.halt_time:g} s in the pre-squeeze")
        elif sup.state != State.ABORTED:
            self.abort(reason)

    def check_frame(self, side: str, frame_id: str, expected: str, t: float | None = None) -> str:
        """Abort (see :meth:`abort`) if the ``side`` wrench's ``frame_id`` is not ``expected``; the reason, or ""."""
        fault = frame_fault(side, frame_id, expected)
        if fault and self.supervisor.state != State.ABORTED and self.supervisor.run is not None:
            self.abort(fault, t)
        return fault

    # ----------------------------------------------------------------- the step
    def step(self, t: float, q: np.ndarray, wrench_left: np.ndarray, wrench_right: np.ndarray,
             dt: float | None = None, stamps: tuple[float, float, float] | None = None,
             peers: Peers | None = None) -> Command:
        """One control step.

        Parameters
        ----------
        t : s, current time (the clock of ``t_start``).
        q : (6,) rad, measured joint angles of this robot.
        wrench_left, wrench_right : (6,) F/T readings [N, N m] of both palms, UR-driver convention
            (environment on tool, tool frame, about the palm contact centre).
        dt : s, integration step; default: time since the previous step (0.002 on the first).
        stamps : (t_q, t_wrench_left, t_wrench_right) acquisition times of the inputs; default t.
        peers : the robots' program state and speed scaling and the other controller's state; default:
            not supervised (both running at 100 %, the other controller fine).

        Returns
        -------
        Command with q̇_c (6,) rad/s (zero unless active), state, reason, diagnostics.
        """
        sup = self.supervisor
        if dt is None:
            dt = 0.002 if self._t_prev is None or sup.run is None else t - self._t_prev
        if sup.run is not None:
            self._t_prev = t
        readings = {"left": np.asarray(wrench_left, dtype=float), "right": np.asarray(wrench_right, dtype=float)}
        filtered = {side: self._filters[side].update(readings[side], dt) - self.offset[side] for side in SIDES}
        sup.update(t)
        if sup.state == State.IDLE and sup.run is not None:
            for side in SIDES:
                self._rest[side].add(t, readings[side])
        if peers is not None and peers.partner_state is None and sup.run is not None:
            # no state of the other controller yet: its silence is counted from the pre-squeeze start
            peers = dataclasses.replace(peers, partner_age=min(peers.partner_age, t - sup.run.t_presqueeze))
        if peers is not None and stamps is not None:
            # the other controller steps only on fresh wrenches of both arms, as this one does: while one is late it
            # is silent by design, for at most stale_timeout, after which it halts blind and is heard again
            late = min(max(t - stamps[1], t - stamps[2], 0.0), self.gains.stale_timeout)
            peers = dataclasses.replace(peers, partner_age=max(peers.partner_age - late, 0.0))
        stop_partner = self._stop_partner(peers)  # a stop found earlier and deferred, due whatever this step does
        if not sup.active:
            return self._zero(t, stop_partner)
        fault = input_fault(t, q, wrench_left, wrench_right, stamps, self.gains.stale_timeout)
        q_fresh = stamps is None or t - stamps[0] <= self.gains.stale_timeout
        if q_fresh and np.all(np.isfinite(q)):
            self._q_seen = np.array(q, dtype=float)
        elif self._q_seen is not None:  # dead reckoning on this arm's own commands while its joint state is late
            self._q_seen = self._q_seen + self._qd_last * dt
        if fault:
            self.lose_inputs(t, fault)
            if peers is not None and sup.halting:
                # a blind halt still watches the other controller: stalled, its arm runs on on its last command
                stop_partner = self._supervise_peers(t, peers) or stop_partner
            self._brake_when_heard(t, peers)
            return self._zero(t, stop_partner)
        if self._blind and sup.state == State.HOLDING and sup.reason.startswith(HOLD_BLIND):
            sup.reason = f"holding, the squeeze regulated again: the inputs are back ({self._lost})"
            self.notes.append(f"{self.side}: {sup.reason}")
        elif self._blind and sup.state == State.PRESQUEEZE and sup.reason.startswith(PAUSED):
            sup.reason = f"pre-squeeze resumed: the inputs are back ({self._lost})"
            self.notes.append(f"{self.side}: {sup.reason}")
        self._blind = False
        if peers is not None:
            stop_partner = self._supervise_peers(t, peers) or stop_partner
            if not sup.active:
                return self._zero(t, stop_partner)
        self._brake_when_heard(t, peers)
        ref, f_pd = sup.setpoint(t)
        run = sup.run
        T_m, J = self.arm.fk_jacobian(q)
        if run is not None and run.follow and self._follow is not None:
            ref = self._following(ref, T_m)
        if not sup.check_start(T_m, ref) or not self._check_rest(filtered):
            return self._zero(t, stop_partner)
        # the other palm's orientation is its desired one: this node does not receive the other robot's joints
        R_m = T_m[:3, :3]
        R_l, R_r = (R_m, ref.R_other) if self.side == "left" else (ref.R_other, R_m)
        # the sensors carry the tools' inertia: the planned palm accelerations put it back (the driver removes
        # only the weight)
        a_l, a_r = (ref.a, ref.a_other) if self.side == "left" else (ref.a_other, ref.a)
        m = self.gains.tool_mass
        est = estimate_wrench(filtered["left"] + tool_inertia(R_l, a_l, m),
                              filtered["right"] + tool_inertia(R_r, a_r, m), R_l, R_r, ref.r_BEl, ref.r_BEr)
        f_p, t_p = est.h_p[:3], est.h_p[3:]
        R_0l = ref.R_0l
        x, f_n = est.contact_loads(R_0l)
        if sup.state == State.PRESQUEEZE and not self._check_sign(t, f_n, f_pd):
            return self._zero(t, stop_partner)
        R_d = ref.R
        self.law.integrate(R_d.T @ (self.sigma * (f_pd * ref.n - f_p)), R_d.T @ (self.sigma * -t_p), dt)
        offset, xi = self.law.commanded_twist(ref, T_m)
        qd = joint_velocities(J, xi, self._qd_max)
        if not np.all(np.isfinite(qd)):
            self.abort("non-finite joint-velocity command (singular Jacobian?)", t)
            return self._zero(t, stop_partner)
        h_p = np.concatenate([R_0l.T @ f_p, R_0l.T @ t_p])
        ratio = float(np.max(cone_ratio(x, f_n, self._sliding)))
        slip = sup.watch(t, ratio, float(h_p[2]))
        diag = Diagnostics(s=ref.s, f_p_desired=f_pd, f_p_estimated=float(h_p[2]),
                           h_pd=np.array([0.0, 0.0, f_pd, 0.0, 0.0, 0.0]), h_p=h_p,
                           f_n_left=float(f_n[0]), f_n_right=float(f_n[1]), pose_offset_position=offset,
                           pose_offset_rotation=self.law.offsets.Q_cd[1:].copy(), commanded_twist=xi,
                           friction_ratio=ratio, slip_detected=slip)
        self._qd_last = qd
        return Command(qd, sup.state, sup.reason, diag, stop_partner)

    def _supervise_peers(self, t: float, peers: Peers) -> bool:
        """Halt on a fault of the robots or of the other controller (:func:`peer_fault`), following the other palm
        where its arm is not moved along the plan, and take the other palm's newest pose and twist for that. True
        when the other arm is to be stopped through its driver now (found silent at this step)."""
        g = self.gains
        fault, silent, follow = peer_fault(self.side, peers, g.partner_timeout, g.handback_delay)
        stop_partner = False
        if fault:
            if silent and not self._partner_silent:  # found now (a deferred stop was judged at the step's start)
                self._partner_silent = True
                stop_partner = self._stop_partner(peers)
            self.supervisor.halt(t, fault, follow and self.partner_arm is not None)
        if peers.partner_q is not None and self.partner_arm is not None:
            T_o, J_o = self.partner_arm.fk_jacobian(peers.partner_q)
            qd_o = np.zeros(6) if peers.partner_qd is None else peers.partner_qd
            self._follow = (T_o, J_o @ qd_o)
        return stop_partner

    def _brake_when_heard(self, t: float, peers: Peers | None) -> None:
        """Brake a halt in progress once the other controller has heard of it: its state is no longer EXECUTING
        (it halts too, in the same step or the next, or it is stopped or aborted), or ``partner_timeout`` has
        passed since the halt was decided (then it is silent, and this palm follows its arm); at once when not
        supervised. Both plan clocks then slow within a step of each other."""
        run = self.supervisor.run
        if not self.supervisor.halting or run is None:
            return
        if peers is None or peers.partner_state != State.EXECUTING or t - run.t_halt >= self.gains.partner_timeout:
            self.supervisor.brake(t)  # once: a halt that brakes already goes on as it is

    def _stop_partner(self, peers: Peers | None) -> bool:
        """True at the one step that stops the other arm through its driver: its controller was found silent during
        a grasp and still is ``partner_timeout`` after its last message, plus ``handback_delay`` for the right
        controller (the left one stops at once), while this arm's program runs.

        Had both controllers been stalled together, the left one's stop of the right arm (or its messages) reaches
        the right one within the delay, and the two do not stop each other's arms. Judged on every step, active or
        not: a controller that aborts within the delay (in the pre-squeeze a halt is an abort) still stops the
        other arm, which keeps its last command."""
        if peers is None or not self._partner_silent or self._partner_stopped:
            return False
        g = self.gains
        _, silent, _ = peer_fault(self.side, peers, g.partner_timeout)
        wait = g.handback_delay if self.side == "right" else 0.0
        self._partner_stopped = silent and not peers.partner_age <= g.partner_timeout + wait
        return self._partner_stopped

    def _following(self, ref: PalmSample, T_m: np.ndarray) -> PalmSample:
        """The setpoint ``ref`` moved onto the other palm's measured motion: this palm's setpoint held, relative to
        the other palm, where the measured pose ``T_m`` (4, 4) put it when following began (the grasp is rigid while
        the box is held, and it is the grasp the palms have, not the plan's: after a stall of this controller both
        palms have drifted off the plan on their last commands, and the plan's grasp would squeeze or open the
        box), with the other palm's twist carried over."""
        T_o, xi_o = self._follow
        R_o = T_o[:3, :3]
        if self._grasp is None:
            p_d, R_d = self.law.desired_at(T_m)
            self._grasp = (R_o.T @ (p_d - T_o[:3, 3]), R_o.T @ R_d)
        p_rel, R_rel = self._grasp
        arm = R_o @ p_rel
        w = xi_o[3:]
        z = np.zeros(3)
        return dataclasses.replace(ref, p=T_o[:3, 3] + arm, R=R_o @ R_rel, v=xi_o[:3] + np.cross(w, arm), w=w,
                                   a=z, wd=z, R_other=R_o, v_other=xi_o[:3], a_other=z)

    def _blind_follow(self) -> np.ndarray:
        """(6,) rad/s: this palm moved rigidly with the other palm's measured twist, at this arm's newest joint
        angles (dead-reckoned on its own commands while its joint state is late): the feedforward of following
        without this arm's own inputs (a blind halt whose other arm is not moved along the plan, :meth:`_zero`)."""
        T_o, xi_o = self._follow
        T_m, J = self.arm.fk_jacobian(self._q_seen)
        w = xi_o[3:]
        xi = np.concatenate([xi_o[:3] + np.cross(w, T_m[:3, 3] - T_o[:3, 3]), w])
        qd = joint_velocities(J, xi, self._qd_max)
        return qd if np.all(np.isfinite(qd)) else np.zeros(6)

    def _check_rest(self, filtered: dict[str, np.ndarray]) -> bool:
        """At the first pre-squeeze step: each sensor's mean reading at rest against the expected palm load (0,
        zeroed at rest in this pose). Farther than ``rest_limit``: abort naming the arm; farther than
        ``tare_tolerance`` (zero_ftsensor missing or failed): tare from that mean, with a note. Returns False
        if it aborted. No readings at rest (a controller stepped from the pre-squeeze on), or a plan loaded while
        not IDLE (the palms may hold the box): nothing to judge."""
        run = self.supervisor.run
        if run is None or run.rest_checked or self.supervisor.state != State.PRESQUEEZE or not self._judge_rest:
            return True
        run.rest_checked = True
        g = self.gains
        for side in SIDES:
            mean = self._rest[side].mean()
            if mean is None:
                continue
            fault = rest_fault(side, mean, g.rest_limit)
            if fault:
                self.abort(fault)
                return False
            if rest_fault(side, mean, g.tare_tolerance):
                self.offset[side] = mean
                filtered[side] = filtered[side] - mean
                self.notes.append(f"{side} F/T force at rest is {np.linalg.norm(mean[:3]):.1f} N off the expected "
                                  f"palm load (zero_ftsensor missing or failed?): tared from the mean of the last "
                                  f"{REST_WINDOW:g} s at rest")
        return True

    def _check_sign(self, t: float, f_n: np.ndarray, f_pd: float) -> bool:
        """Pre-squeeze: a palm whose measured normal force goes the other way (below −``sign_force`` for
        ``SIGN_TIME`` while more than ``sign_force`` is commanded) aborts naming the arm. False if it aborted."""
        lim = self.gains.sign_force
        for j, side in enumerate(SIDES):
            if self._sign[side].update(t, f_pd > lim and f_n[j] < -lim):
                self.abort(f"{side} F/T sensor reads the normal force the wrong way ({f_n[j]:.1f} N while "
                           f"{f_pd:.1f} N is commanded): check wrench_sign of the {side} arm and its TCP set-up")
                return False
        return True

    def _zero(self, t: float, stop_partner: bool = False) -> Command:
        """Zero velocity, or the blind halt along the plan after a fault while moving (:meth:`abort`,
        :meth:`lose_inputs`)."""
        qd = np.zeros(6)
        sup = self.supervisor
        run = sup.run
        if self._blind and sup.halting and run is not None:
            sup.setpoint(t)  # the halt's plan clock runs on (and ends HOLDING at rest)
            if run.follow and self._follow is not None and self._q_seen is not None:
                qd = self._blind_follow()
            else:
                qd = run.ref.qd[run.ref.index(run.tau)] * sup.halt_rate(t)
        elif self._brake is not None and run is not None:
            t0, tau0 = self._brake
            T = self.gains.halt_time
            u = min(max(t - t0, 0.0), T)
            qd = run.ref.qd[run.ref.index(tau0 + u - 0.5 * u * u / T)] * (1.0 - u / T)
        self._qd_last = qd
        return Command(qd, self.supervisor.state, self.supervisor.reason, None, stop_partner)
