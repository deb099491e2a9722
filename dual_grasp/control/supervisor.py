"""Phases and faults of one admittance controller: which setpoint the law tracks, and when to stop.

Phases: IDLE → PRESQUEEZE (desired pose = plan start at rest, f_pd ramps 0 → f_p(0)) → EXECUTING
(the plan, τ = t − t_start) → HOLDING (s = 1 reached, or a controlled stop came to rest); STOPPING
brings the path to rest within the jerk limit keeping the squeeze; RELEASING ramps f_pd to 0, then
IDLE. A fault (stale > ``stale_timeout`` or NaN inputs, palm not at the plan start, a non-finite
command) latches ABORTED until a new plan is loaded. A fault of the robots or of the other controller
(:func:`peer_fault`: a robot program not running, speed scaling below 100 %, the other controller aborted,
halting or silent) halts: the plan clock slows linearly to rest within ``halt_time``, as a UR protective
stop brakes, the squeeze the plan has there is kept, then HOLDING at rest with the squeeze regulated (reason
``halted: ...``; a velocity-commanded arm frozen under load creeps, and the squeeze with it).
Slip (measured friction ratio above ``slip_ratio`` for ``detect_time``) starts a controlled stop;
crushing (estimated f_p above the plan's fp_max + ``crush_margin`` for ``detect_time``) does the same
and eases the squeeze to the least one that holds the box at rest (docs/robustness.md rows 5-7).

Switching plans on the fly (:meth:`Supervisor.offer`): while EXECUTING, a re-plan of the same path whose stamp
t_switch lies ahead of the controller's clock and whose state at its t = 0 is the running plan's at
t_switch − t_start (s, ṡ, f_p and the palm position within :data:`SWITCH_TOLERANCE`) is kept pending; the first
step at or after t_switch executes it with s = 0 at t_switch. Nothing else is reset (admittance offsets,
filters, tare, slip and crush detectors), so the reference pose, twist and squeeze go on without a jump. A
pending plan is dropped when the controller leaves EXECUTING before its stamp (a stop, halt or abort).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dual_grasp.control.gains import AdmittanceGains
from dual_grasp.control.law import rotation_error
from dual_grasp.control.reference import PalmSample, PlanReference
from dual_grasp.control.stop import StopProfile, jerk_limited_stop
from dual_grasp.model.grasp import static_fp_min
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import Scene


class State(enum.IntEnum):
    """Controller states; values equal the constants of ``dual_grasp_msgs/AdmittanceState``."""

    IDLE = 0
    PRESQUEEZE = 1
    EXECUTING = 2
    HOLDING = 3
    STOPPING = 4
    ABORTED = 5
    RELEASING = 6


ACTIVE = frozenset((State.PRESQUEEZE, State.EXECUTING, State.HOLDING, State.STOPPING, State.RELEASING))
"""States in which the controller commands the robot."""

_SQUEEZING = (State.PRESQUEEZE, State.EXECUTING, State.HOLDING, State.STOPPING)
MOVING = frozenset((State.EXECUTING, State.STOPPING))
"""States in which the plan moves the arm: a fault there brakes within ``halt_time`` instead of freezing."""
_INPUTS = ("joint state", "left wrench", "right wrench")
HALT = "halt: "
"""Prefix of the reason of a fail-safe stop in progress (STOPPING), so that the other controller halts too."""
HALTED = "halted: "
"""Prefix of the reason of the HOLDING that ends a fail-safe stop: at rest, the squeeze kept, a fault all the same."""
SLIP = "slip: "
"""Prefix of the reason of the controlled stop on detected slip (STOPPING): held at rest, the motion not done."""


SWITCHED = "switched to the re-plan stamped "
"""Prefix of the reason after a switch to a re-plan (EXECUTING goes on); the analysis splices the plans there."""
SWITCH_TOLERANCE = (1e-4, 1e-3, 0.05, 1e-4)
"""(s, ṡ 1/s, f_p N, palm position m): how far a re-plan's state at its t = 0 may be from the running reference at
its stamp. The planner matches s, ṡ, f_p to 1e-9 at T; the running reference interpolates linearly between 4 ms
samples (an error of h²/8·|s̈| ≈ 2e-6, h²/8·|f̈_p| ≈ 1e-4 N), so these bounds pass a true re-plan and refuse
one from another plan or another time."""


def is_fail_safe(reason: str) -> bool:
    """True for the reason of a fail-safe stop, in progress or ended (a run that had a fault)."""
    return reason.startswith((HALT, HALTED))


@dataclass(frozen=True)
class Peers:
    """What a controller knows at a step of both robots' drivers and of the other controller.

    Attributes
    ----------
    program_running : (left, right) ``robot_program_running`` of each driver.
    speed_scaling : (left, right) ``speed_scaling`` of each driver (1 = 100 %).
    partner_state : the other controller's last state (None: none received yet).
    partner_reason : why its state last changed.
    partner_age : s since its last state was received (inf: never).
    partner_q, partner_qd : (6,) rad, rad/s, the other arm's newest fresh joint state (None: none or stale),
        which a fail-safe stop follows when the other arm is not commanded by its controller.
    """

    program_running: tuple[bool, bool] = (True, True)
    speed_scaling: tuple[float, float] = (1.0, 1.0)
    partner_state: State | None = None
    partner_reason: str = ""
    partner_age: float = 0.0
    partner_q: np.ndarray | None = None
    partner_qd: np.ndarray | None = None


READING_PERIOD = 0.002
"""s between two joint states of a UR driver (500 Hz)."""
STALL_GAP = 0.01
"""s between two readings of the other arm beyond which this process or the drivers stalled."""


class Unanswered:
    """How long the other controller has left its arm's readings unanswered, on the clock of their arrival here.

    It steps on each joint state of its arm, so readings of its arm that keep coming without a message of its
    own are its silence. Counted from the first reading after its last message, not from that message: after
    a stall of the drivers (or of this process) the readings come back in a burst that the other controller
    has had no time to answer yet (a 96 ms stall made a live controller look 48 ms silent). For the same
    reason a gap of more than ``STALL_GAP`` between two readings counts as one reading period: that time is this
    process's stall (or the drivers'), not the other controller's silence (a 48 ms pause of this process, right
    after a reading, made a live controller look 47 ms silent, and this one stopped its arm). Silence before and
    after such gaps still adds up, so a dead controller is found however often this process stalls.
    """

    def __init__(self) -> None:
        self.last_reading = -math.inf  # s, arrival of the other arm's newest joint state
        self.first_reading = -math.inf  # s, arrival of the first one since the other controller's last message

    def answered(self) -> None:
        """A message (command or state) of the other controller arrived."""
        self.first_reading = math.nan

    def reading(self, t: float) -> None:
        """A joint state of the other arm arrived at ``t`` (s, steady clock)."""
        if math.isnan(self.first_reading):
            self.first_reading = t
        elif math.isfinite(self.first_reading) and t - self.last_reading > STALL_GAP:  # -inf: never spoke
            self.first_reading += t - self.last_reading - READING_PERIOD  # the gap counts as one reading period
        self.last_reading = t

    @property
    def age(self) -> float:
        """s of readings left unanswered (0 when the last message came after the last reading; inf when the
        other controller has never spoken and its arm's readings come)."""
        d = self.last_reading - self.first_reading
        return d if d >= 0 else 0.0


def peer_fault(side: str, peers: Peers, partner_timeout: float, handback_delay: float = 0.0) -> tuple[str, bool, bool]:
    """Why the grasp must halt because of the robots or the other controller ("" if it need not).

    Parameters
    ----------
    side : this controller's arm.
    peers : what it knows of the robots and the other controller.
    partner_timeout : s, the other controller's silence that is a fault.
    handback_delay : s, how much longer the right controller waits before it stops a silent left arm (the reason
        says so; :class:`~dual_grasp.control.gains.AdmittanceGains`).

    Returns
    -------
    (reason, partner_silent, follow): partner_silent is True when the other controller is silent (its process
    died: its arm keeps the last command and must be stopped through its driver); follow is True when the
    other arm is not moved by its controller along the plan (its program stopped, its controller silent or
    aborted): this arm then follows the other palm's measured motion instead of the plan.
    """
    other = "right" if side == "left" else "left"
    for arm, running in zip(("left", "right"), peers.program_running, strict=True):
        if not running:
            return (f"{arm} robot program not running (protective stop, dashboard stop or hand_back_control)",
                    False, arm == other)
    # silence before speed scaling: a dead controller's arm runs on its last command at any scaling, and must be
    # stopped through its driver (a scaling fault first would halt this arm and leave the other running)
    if not peers.partner_age <= partner_timeout:
        silent = "no state received" if math.isinf(peers.partner_age) else \
            f"silent for {peers.partner_age * 1e3:.0f} ms (limit {partner_timeout * 1e3:.0f} ms)"
        later = f" if it stays silent {handback_delay * 1e3:.0f} ms more" if side == "right" and handback_delay else ""
        return f"{other} controller {silent}: its arm is stopped through its driver{later}", True, True
    for arm, scale in zip(("left", "right"), peers.speed_scaling, strict=True):
        if not scale >= 1.0 - 1e-6:
            return f"{arm} speed scaling {scale * 100:.0f} % < 100 % (set the speed slider to 100 %)", False, False
    if peers.partner_state == State.ABORTED:
        return f"{other} controller aborted ({peers.partner_reason})", False, True
    if is_fail_safe(peers.partner_reason):
        return f"{other} controller halting ({peers.partner_reason.split(': ', 1)[1]})", False, False
    return "", False, False


def frame_fault(side: str, frame_id: str, expected: str) -> str:
    """Why a wrench with ``frame_id`` from the ``side`` arm cannot be used ("" if it is the ``expected`` one)."""
    if frame_id == expected:
        return ""
    return (f"{side} wrench frame_id {frame_id!r}, expected {expected!r}: check the {side} driver version "
            f"(>= 3.8.0 publishes <prefix>tool0_controller) and its TCP set-up, or the wrench_frame parameter")


def rest_fault(side: str, mean: np.ndarray, limit: float) -> str:
    """Why the ``side`` F/T reading at rest, mean (6,) [N, N m], is too far from the expected palm load (0)."""
    dev = float(np.linalg.norm(mean[:3]))
    if dev <= limit:
        return ""
    return (f"{side} F/T force at rest is {dev:.1f} N from the expected palm load (limit {limit:g} N): zero "
            f"the {side} sensor (io_and_status_controller/zero_ftsensor) and set its payload and TCP on the robot")


def smoothstep(x: float) -> float:
    """C² ramp 0 → 1 on x ∈ [0, 1] (quintic 10x³ − 15x⁴ + 6x⁵), clamped outside."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def input_fault(t: float, q: np.ndarray, wrench_left: np.ndarray, wrench_right: np.ndarray,
                stamps: tuple[float, float, float] | None, stale_timeout: float) -> str:
    """Why the inputs of a step cannot be used ("" if they can).

    Parameters
    ----------
    t : s, time of the step.
    q : (6,) rad, joint angles.
    wrench_left, wrench_right : (6,) [N, N m] F/T readings.
    stamps : (t_q, t_wrench_left, t_wrench_right) s, acquisition times; None: all fresh.
    stale_timeout : s, the oldest an input may be.
    """
    if stamps is not None:  # first: the value of a stream that stopped means nothing
        for name, ts in zip(_INPUTS, stamps, strict=True):
            if not math.isfinite(ts):
                return f"no {name} received"
            age = t - ts
            if not age <= stale_timeout:
                return f"{name} is {age * 1e3:.1f} ms old (limit {stale_timeout * 1e3:.0f} ms)"
    for name, x in zip(_INPUTS, (q, wrench_left, wrench_right), strict=True):
        if not np.all(np.isfinite(x)):
            return f"NaN or inf in the {name}"
    return ""


def start_fault(T_m: np.ndarray, start: PalmSample, tolerance: tuple[float, float]) -> str:
    """Why the palm cannot start the plan ("" if it can): measured pose T_m (4, 4) farther than
    ``tolerance`` [m, rad] from the desired start pose ``start``."""
    dp = float(np.linalg.norm(T_m[:3, 3] - start.p))
    da = float(np.linalg.norm(rotation_error(start.R, T_m[:3, :3])))
    if dp > tolerance[0] or da > tolerance[1]:
        return f"palm is {dp * 1e3:.1f} mm / {math.degrees(da):.2f} deg from the plan start"
    return ""


class LastingCondition:
    """A condition that counts only once it has held without a break for ``duration`` s."""

    def __init__(self, duration: float) -> None:
        self.duration = duration
        self.since = math.inf

    def update(self, t: float, holds: bool) -> bool:
        """Record whether the condition holds at time t (s); True once it has for ``duration``."""
        self.since = min(self.since, t) if holds else math.inf
        return t - self.since >= self.duration


@dataclass
class Run:
    """What the execution of one loaded plan has reached (times in s on the clock of ``step``).

    Attributes
    ----------
    ref : the plan's palm trajectories.
    t_start, t_presqueeze : s = 0 is executed at t_start; the pre-squeeze starts at t_presqueeze.
    fp_max : N, the plan's internal-force bound.
    friction_model : the plan's friction model (for the static holding minimum).
    tau : s, plan time being executed.
    started : the start pose has been checked.
    rest_checked : the F/T readings at rest have been checked (and tared).
    stop, t_stop, s_stop : the jerk-limited stop being followed (None: the plan's own stop), since
        t_stop, from path parameter s_stop.
    t_release, f_release : release started at t_release from f_pd = f_release (N).
    f_last : N, the last desired internal force.
    t_crush, f_safe : crushing was detected at t_crush; the squeeze eases to f_safe (N).
    t_halt, halt_reason : a fail-safe stop was decided at t_halt, and why.
    t_brake, tau_halt : its plan clock slows from t_brake on (inf: the plan runs on until the other controller has
        heard of the stop, :meth:`Supervisor.brake`), from plan time tau_halt.
    follow : the fail-safe stop follows the other palm's measured motion (it is not moved along the plan).
    path : the plan's path (``Plan.path``): a re-plan must follow the same one.
    """

    ref: PlanReference
    t_start: float
    t_presqueeze: float
    fp_max: float
    friction_model: str
    tau: float = 0.0
    started: bool = False
    rest_checked: bool = False
    stop: StopProfile | None = None
    t_stop: float = math.inf
    s_stop: float = 0.0
    t_release: float = math.inf
    f_release: float = 0.0
    f_last: float = 0.0
    t_crush: float = math.inf
    f_safe: float = 0.0
    t_halt: float = math.inf
    t_brake: float = math.inf
    tau_halt: float = 0.0
    halt_reason: str = ""
    follow: bool = False
    path: dict[str, Any] | None = None


@dataclass(frozen=True)
class Pending:
    """A re-plan accepted by :meth:`Supervisor.offer`, to be executed from ``t_switch`` (s) on."""

    ref: PlanReference
    t_switch: float
    fp_max: float
    friction_model: str


def switch_fault(old: PalmSample, new: PalmSample) -> str:
    """Why a re-plan whose t = 0 sample is ``new`` cannot take over from the running sample ``old`` ("" if it can)."""
    tol = SWITCH_TOLERANCE
    for name, a, b, limit in (("s", old.s, new.s, tol[0]), ("ṡ", old.sd, new.sd, tol[1]),
                              ("f_p", old.f_p, new.f_p, tol[2])):
        if not abs(a - b) <= limit:
            return f"its {name} at t = 0 is {b:.6g}, the running plan's at its stamp {a:.6g} (tolerance {limit:g})"
    dp = float(np.linalg.norm(old.p - new.p))
    if not dp <= tol[3]:
        return f"its palm start is {dp * 1e3:.2f} mm from the running reference at its stamp"
    return ""


class Supervisor:
    """Phase machine and fault latch of one controller (see the module docstring).

    Parameters
    ----------
    side : "left" | "right".
    scene : the scene (jerk limit ``u_max[0]``, friction for the holding minimum).
    gains : timings and thresholds of ``admittance.yaml``.
    """

    def __init__(self, side: str, scene: Scene, gains: AdmittanceGains) -> None:
        self.side = side
        self.scene = scene
        self.gains = gains
        self.state = State.IDLE
        self.reason = "no plan"
        self.run: Run | None = None
        self.pending: Pending | None = None
        self.switched_at: list[float] = []  # s, the stamps of the re-plans switched to since the last load
        self.slip = LastingCondition(gains.detect_time)
        self.crush = LastingCondition(gains.detect_time)

    @property
    def active(self) -> bool:
        """True while the controller commands the robot (pre-squeeze to release)."""
        return self.state in ACTIVE

    def _set(self, state: State, reason: str) -> None:
        if state != State.EXECUTING:  # a stop, halt, abort or the end before the stamp: the re-plan is moot
            self.pending = None
        self.state = state
        self.reason = reason

    # ----------------------------------------------------------------- commands from outside
    def load(self, plan: Plan, t_start: float) -> None:
        """Start a new run of ``plan`` with s = 0 at ``t_start`` (s); re-arms an ABORTED supervisor."""
        t_start = float(t_start)
        self.run = Run(ref=PlanReference(plan, self.scene, self.side), t_start=t_start,
                       t_presqueeze=t_start - self.gains.presqueeze_time, fp_max=plan.params.fp_max,
                       friction_model=plan.params.friction_model, path=plan.path)
        self.pending = None
        self.switched_at = []
        self.slip = LastingCondition(self.gains.detect_time)
        self.crush = LastingCondition(self.gains.detect_time)
        self._set(State.IDLE, "plan loaded, waiting for the pre-squeeze")

    def offer(self, plan: Plan, t_switch: float, t: float) -> str:
        """Keep ``plan`` to replace the running one with s = 0 at ``t_switch`` (s), offered at time ``t`` (s).

        Returns "" when it is pending, else why it is refused (the running plan goes on): the controller is not
        EXECUTING, the stamp is not ahead of ``t`` or not inside the running plan, the path differs, or the
        re-plan's state at t = 0 is not the running reference's at the stamp (:func:`switch_fault`).
        """
        run = self.run
        if self.state != State.EXECUTING or run is None:
            return f"the controller is {self.state.name}, not EXECUTING"
        t_switch = float(t_switch)
        if not t_switch > t:
            return f"it arrived {(t - t_switch) * 1e3:.1f} ms after its stamp (t = {t_switch:.3f} s)"
        tau = t_switch - run.t_start
        if not tau < run.ref.t_e:
            return f"its stamp is {tau:.3f} s into the running plan, which ends at {run.ref.t_e:.3f} s"
        if plan.path != run.path:
            return f"it follows another path ({plan.motion!r}) than the running plan"
        ref = PlanReference(plan, self.scene, self.side)
        fault = switch_fault(run.ref.at(tau), ref.at(0.0))
        if fault:
            return fault
        self.pending = Pending(ref, t_switch, plan.params.fp_max, plan.params.friction_model)
        return ""

    def release(self, t: float) -> None:
        """Start opening the grasp at time t (s): ramp the internal force to 0, then go IDLE."""
        if self.state in _SQUEEZING and self.run is not None:
            self.run.t_release = t
            self.run.f_release = self.run.f_last
            self._set(State.RELEASING, "release requested")

    def stop(self, t: float, reason: str) -> None:
        """Controlled stop at time t (s), from EXECUTING only: the path comes to rest within the jerk limit.

        The path parameter follows :func:`~dual_grasp.control.stop.jerk_limited_stop` from the
        planned ṡ, s̈ at the current plan time with |s⃛| ≤ the scene's ``u_max[0]``; when the plan
        itself comes to rest sooner (near its end), it is followed to s = 1 instead.
        """
        run = self.run
        if self.state == State.EXECUTING and run is not None:
            smp = run.ref.at(run.tau)
            profile = jerk_limited_stop(smp.sd, smp.sdd, float(self.scene.u_max[0]))
            ends_sooner = smp.s + profile.distance >= run.ref.s[-1]
            run.stop = None if ends_sooner else profile
            run.s_stop = smp.s
            run.t_stop = t
            self._set(State.STOPPING, reason)

    def abort(self, reason: str) -> None:
        """Latch ABORTED (zero velocity) until a new plan is loaded."""
        self._set(State.ABORTED, reason)

    @property
    def halting(self) -> bool:
        """True during a fail-safe stop (:meth:`halt`)."""
        return self.state == State.STOPPING and self.run is not None and self.run.t_halt < math.inf

    def halt(self, t: float, reason: str, follow: bool = False) -> None:
        """Fail-safe stop at time t (s): the plan clock slows linearly to rest within ``halt_time``.

        τ̇ = λ = 1 − (t − t_halt)/halt_time: every joint's planned velocity falls linearly, as a UR protective
        stop brakes the other arm, along the plan's path and with its squeeze; then HOLDING at rest. Outside
        EXECUTING/STOPPING: in the pre-squeeze (the box on its support) it aborts at once; HOLDING and RELEASING
        are at rest and go on. A halt in progress is not restarted, but it turns to following the other palm
        (``follow``: the controller then tracks the other palm's measured pose in the grasp the palms have) once asked.
        """
        run = self.run
        if run is not None and follow and self.state in (State.STOPPING, State.HOLDING) and not run.follow:
            run.follow = True
        if self.halting or self.state in (State.ABORTED, State.IDLE, State.HOLDING, State.RELEASING) or run is None:
            return
        if self.state not in MOVING:
            self.abort(f"{reason}; stopped at s = {run.ref.at(run.tau).s:.3f}")
            return
        run.t_halt = t
        run.t_brake = math.inf
        run.tau_halt = self._tau_at(t)  # not run.tau: a controller stalled until now computed it before its stall
        run.halt_reason = reason
        run.follow = follow
        self._set(State.STOPPING, HALT + reason)

    def brake(self, t: float) -> None:
        """Start slowing the plan clock of the halt in progress at time t (s), if it has not yet started.

        A halt is decided at once but brakes only when the other controller has heard of it (the caller judges
        that): until then the other arm goes on along the plan, or on its last command if its controller is
        stalled, and one arm braking alone would drag the box along the other palm (a 50 ms stall of the other
        controller: 17-40 mm of slip)."""
        run = self.run
        if self.halting and run is not None and run.t_brake == math.inf:
            run.tau_halt += t - run.t_halt
            run.t_brake = t

    def halt_rate(self, t: float) -> float:
        """λ = τ̇ of the halt in progress at t (s): 1 until it brakes, then falling linearly to 0 within
        ``halt_time``."""
        run = self.run
        assert run is not None
        if run.t_brake == math.inf:
            return 1.0
        return 1.0 - min(max(t - run.t_brake, 0.0), self.gains.halt_time) / self.gains.halt_time

    def _tau_at(self, t: float) -> float:
        """Plan time at t (s) of the motion in progress: that of a controlled stop, else the plan's own clock (as
        :meth:`setpoint` sets it)."""
        run = self.run
        assert run is not None
        if self.state == State.STOPPING and run.stop is not None:
            return run.ref.tau_of_s(run.s_stop + run.stop.at(t - run.t_stop)[0])
        if self.state in (State.EXECUTING, State.STOPPING):  # STOPPING without a stop: the plan's own
            return min(t - run.t_start, run.ref.t_e)
        return run.tau

    # ----------------------------------------------------------------- per step
    def update(self, t: float) -> None:
        """Phase transitions due by time t (s)."""
        run = self.run
        if run is None or self.state == State.ABORTED:
            return
        new = self.pending
        if new is not None and self.state == State.EXECUTING and t >= new.t_switch:
            self.pending = None
            run.ref, run.t_start, run.fp_max, run.friction_model = new.ref, new.t_switch, new.fp_max, new.friction_model
            run.tau = t - new.t_switch
            self.switched_at.append(new.t_switch)
            self.reason = f"{SWITCHED}{new.t_switch:.3f} s at s = {new.ref.at(run.tau).s:.4f}"
        if self.state == State.IDLE and run.t_release == math.inf and t >= run.t_presqueeze:
            self._set(State.PRESQUEEZE, "pre-squeeze started")
        if self.state == State.PRESQUEEZE and t >= run.t_start:
            self._set(State.EXECUTING, "plan started (s = 0)")
        if self.state in MOVING and not self.halting and run.tau >= run.ref.t_e:
            self._set(State.HOLDING, "plan finished (s = 1), holding")
        if self.state == State.RELEASING and t >= run.t_release + self.gains.release_time:
            self._set(State.IDLE, "released")

    def setpoint(self, t: float) -> tuple[PalmSample, float]:
        """Desired palm state and internal force f_pd (N) of the current (active) phase at time t (s)."""
        run = self.run
        assert run is not None, "setpoint of an active supervisor, which has a plan"
        ref = run.ref
        g = self.gains
        if self.state == State.PRESQUEEZE:
            smp = ref.at(0.0).at_rest()
            f_pd = smoothstep((t - run.t_presqueeze) / g.squeeze_ramp_time) * smp.f_p
        elif self.halting:
            lam = self.halt_rate(t)
            u = (1.0 - lam) * g.halt_time  # s of braking, at most halt_time
            tau = run.tau_halt + (t - run.t_halt if run.t_brake == math.inf else u - 0.5 * u * u / g.halt_time)
            run.tau = min(tau, ref.t_e)
            smp = ref.at(run.tau).time_scaled(lam, -1.0 / g.halt_time if lam > 0.0 else 0.0)
            f_pd = smp.f_p
            if lam <= 0.0:
                self._set(State.HOLDING, f"{HALTED}{run.halt_reason}; stopped at s = {smp.s:.3f}, squeeze kept")
        elif self.state == State.STOPPING and run.stop is not None:
            ds, sd, sdd, _ = run.stop.at(t - run.t_stop)
            run.tau = ref.tau_of_s(run.s_stop + ds)
            smp = ref.at(run.tau)
            # executed s(t) = s_plan(τ(t)): rate λ = τ̇ = ṡ/ṡ_plan, s̈ = s̈_plan·λ² + ṡ_plan·λ̇
            rate = sd / smp.sd if smp.sd > 1e-9 else 0.0
            drate = (sdd - smp.sdd * rate * rate) / smp.sd if smp.sd > 1e-9 else 0.0
            smp = smp.time_scaled(rate, drate)
            f_pd = smp.f_p
            if t - run.t_stop >= run.stop.duration:
                self._set(State.HOLDING, f"stopped at s = {smp.s:.3f}, holding ({self.reason})")
        elif self.state in (State.EXECUTING, State.STOPPING):  # STOPPING near the end: the plan's own stop
            run.tau = t - run.t_start
            smp = ref.at(run.tau)
            f_pd = smp.f_p
        elif self.state == State.HOLDING:
            smp = ref.at(run.tau).at_rest()
            f_pd = smp.f_p
        else:  # RELEASING
            smp = ref.at(run.tau).at_rest()
            f_pd = run.f_release * (1.0 - smoothstep((t - run.t_release) / g.release_time))
        if self.state != State.RELEASING and f_pd > run.f_safe and t >= run.t_crush:
            f_pd = run.f_safe + (f_pd - run.f_safe) * (1.0 - smoothstep((t - run.t_crush) / g.release_time))
        run.f_last = f_pd
        return smp, f_pd

    def check_start(self, T_m: np.ndarray, start: PalmSample) -> bool:
        """At the first pre-squeeze step, abort if the measured palm pose T_m (4, 4) is not at ``start``.

        Returns False if this aborted.
        """
        run = self.run
        if self.state != State.PRESQUEEZE or run is None or run.started:
            return True
        run.started = True
        fault = start_fault(T_m, start, self.gains.start_tolerance)
        if fault:
            self.abort(fault)
        return not fault

    def watch(self, t: float, friction_ratio: float, f_p_estimated: float) -> bool:
        """React to slip and crushing that have lasted ``detect_time`` (docs/robustness.md rows 6-7).

        Parameters
        ----------
        t : s, time of the step.
        friction_ratio : max over palms of the measured |f_T|/(μ f_N).
        f_p_estimated : N, measured internal force along n_l (eq 9).

        Returns
        -------
        slip_detected: the friction ratio has been above ``slip_ratio`` for ``detect_time``.
        """
        g = self.gains
        slipping = self.slip.update(t, friction_ratio > g.slip_ratio)
        if slipping and self.state == State.EXECUTING:
            self.stop(t, f"{SLIP}friction ratio {friction_ratio:.2f} > {g.slip_ratio:g} "
                         f"for {g.detect_time * 1e3:.0f} ms")
        run = self.run
        crushing = self.crush.update(t, run is not None and f_p_estimated > run.fp_max + g.crush_margin)
        if crushing and run is not None and run.t_crush == math.inf and self.state != State.RELEASING:
            run.t_crush = t
            tau_now = tau_end = run.tau
            if self.state == State.EXECUTING:
                self.stop(t, "crush")
                tau_end = run.ref.t_e if run.stop is None else run.ref.tau_of_s(run.s_stop + run.stop.distance)
            # the least squeeze that holds the box at rest where it is now and where the stop ends
            run.f_safe = max([run.ref.fp_min] + [static_fp_min(self.scene, run.friction_model, run.ref.theta_at(tau))
                                                 for tau in (tau_now, tau_end)])
            self.reason = (f"crush: f_p {f_p_estimated:.1f} N > fp_max {run.fp_max:g} + {g.crush_margin:g} N "
                           f"for {g.detect_time * 1e3:.0f} ms; squeeze eased to {run.f_safe:.1f} N")
        return slipping
