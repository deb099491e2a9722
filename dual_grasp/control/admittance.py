"""One robot's admittance controller (paper §4, Fig. 5): pure numpy, steppable, no ROS.

Per step (docs/control.md):

1. desired palm pose/twist/acceleration of this robot and the desired internal wrench
   h_pd = [f_p·n; 0] from the plan reference (pre-squeeze: ramped f_p(0) at the start pose);
2. the F/T readings of both palms (UR-driver convention: environment on tool, tool frame) become
   the wrenches the palms exert on the object in F_0, and h_p = V†·h_{l,r} (eq 9);
3. Δh_p = h_pd − h_p, signed for this robot (the right palm carries −f_p, −t_p, eq 10), rotated
   into the palm frame drives the admittance (eq 31) with the quaternion stiffness (eq 32);
4. commanded twist ξ_c plus pose feedback k_pose·(commanded − measured pose), then
   q̇_c = J(q)⁻¹ξ (eq 34), scaled down uniformly to the hardware joint-speed limits.

Faults (stale > ``stale_timeout`` or NaN inputs, palm not at the plan start) command zero
velocity and latch ABORTED until a new plan is loaded. Slip (measured friction ratio above
``slip_ratio`` for ``detect_time``) brings the path to rest within the jerk limit keeping the
squeeze (STOPPING → HOLDING); crushing (estimated f_p above the plan's fp_max + ``crush_margin``
for ``detect_time``) does the same and eases the squeeze to the static holding minimum
(docs/robustness.md rows 5-7).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from dual_grasp.control.gains import AdmittanceGains
from dual_grasp.control.reference import PalmSample, PlanReference
from dual_grasp.control.stop import StopProfile, jerk_limited_stop
from dual_grasp.model.grasp import static_fp_min
from dual_grasp.model.plan import Plan
from dual_grasp.model.rotations import matrix_from_quat
from dual_grasp.model.scene import SIDES, Scene


class ArmKinematics(Protocol):
    """What the controller needs of a robot model (``dual_grasp.model.kinematics.Arm``)."""

    def fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(4, 4) palm pose and (6, 6) palm Jacobian (rows [v; ω], F_0 axes) for joint angles q (6,)."""


class State(enum.IntEnum):
    """Controller states; values equal the constants of ``dual_grasp_msgs/AdmittanceState``."""

    IDLE = 0
    PRESQUEEZE = 1
    EXECUTING = 2
    HOLDING = 3
    STOPPING = 4
    ABORTED = 5
    RELEASING = 6


_ACTIVE = (State.PRESQUEEZE, State.EXECUTING, State.HOLDING, State.STOPPING, State.RELEASING)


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
    """Output of a step: joint velocities (6,) rad/s, the state, why it last changed, diagnostics."""

    qd: np.ndarray
    state: State
    reason: str
    diagnostics: Diagnostics | None


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _smoothstep(x: float) -> float:
    """C² ramp 0 → 1 on x ∈ [0, 1] (quintic)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _rotation_error(R_c: np.ndarray, R_m: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) in F_0 taking R_m to R_c, small-angle form ½·vee(R_c R_mᵀ − R_m R_cᵀ)."""
    E = R_c @ R_m.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class AdmittanceController:
    """Admittance control of one palm (eqs 9, 31-34), steppable at any rate (500 Hz nominal).

    Parameters
    ----------
    side : "left" | "right".
    scene : the scene (contact geometry, μ, hardware joint-speed limits).
    arm : kinematics of this robot (palm pose and Jacobian in F_0).
    gains : admittance gains and timings (``load_gains()``).
    plan, t_start : optionally a plan to load at once, with the time (s, same clock as ``step``)
        at which s = 0 is executed; the pre-squeeze runs during the ``presqueeze_time`` before it.
    """

    def __init__(self, side: str, scene: Scene, arm: ArmKinematics, gains: AdmittanceGains,
                 plan: Plan | None = None, t_start: float = 0.0) -> None:
        if side not in SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        self.side = side
        self.scene = scene
        self.arm = arm
        self.gains = gains
        self.sigma = 1.0 if side == "left" else -1.0  # sign of h_p in this palm's wrench (eq 10)
        self._qd_max = np.asarray(scene.qd_hw_max, dtype=float)
        self._Minv_t = 1.0 / gains.M_t
        self._Minv_r = 1.0 / gains.M_r
        self.state = State.IDLE
        self.reason = "no plan"
        self.ref: PlanReference | None = None
        self._t_last: float | None = None
        self._reset_offsets()
        if plan is not None:
            self.load_plan(plan, t_start)

    @property
    def active(self) -> bool:
        """True while the controller commands the robot (pre-squeeze to release)."""
        return self.state in _ACTIVE

    # ----------------------------------------------------------------- commands from outside
    def load_plan(self, plan: Plan, t_start: float) -> None:
        """Load a plan whose s = 0 is executed at ``t_start``; re-arms an ABORTED controller.

        Precomputes both palm trajectories (the expensive part) so that steps only interpolate.
        """
        self.ref = PlanReference(plan, self.scene, self.side)
        self.t_start = float(t_start)
        self.t_presqueeze = self.t_start - self.gains.presqueeze_time
        self._tau = 0.0
        self._rate = 1.0
        self._t_stop = math.inf
        self._t_release = math.inf
        self._f_release = 0.0
        self._f_last = 0.0
        self._t_last = None
        self._stop: StopProfile | None = None
        self._s_stop = 0.0
        self._fp_max = plan.params.fp_max
        self._friction_model = plan.params.friction_model
        self._slip_since = math.inf
        self._crush_since = math.inf
        self._t_crush = math.inf
        self._f_safe = 0.0
        self._reset_offsets()
        self._set(State.IDLE, "plan loaded, waiting for the pre-squeeze")

    def release(self, t: float) -> None:
        """Start opening the grasp at time t: ramp the internal force to 0, then go IDLE."""
        if self.state in (State.PRESQUEEZE, State.EXECUTING, State.HOLDING, State.STOPPING):
            self._t_release = t
            self._f_release = self._f_last
            self._set(State.RELEASING, "release requested")

    def stop(self, t: float, reason: str = "stop requested") -> None:
        """Controlled stop: bring the path speed to rest within the jerk limit, keeping the squeeze.

        The path parameter follows :func:`~dual_grasp.control.stop.jerk_limited_stop` from the
        planned ṡ, s̈ at the current plan time with |s⃛| ≤ the scene's ``u_max[0]``; when the plan
        itself comes to rest sooner (near its end), it is followed to s = 1 instead.
        """
        if self.state == State.EXECUTING and self.ref is not None:
            smp = self.ref.at(self._tau)
            profile = jerk_limited_stop(smp.sd, smp.sdd, float(self.scene.u_max[0]))
            ends_sooner = smp.s + profile.distance >= self.ref.s[-1]
            self._stop = None if ends_sooner else profile
            self._s_stop = smp.s
            self._t_stop = t
            self._set(State.STOPPING, reason)

    def abort(self, reason: str) -> None:
        """Latch ABORTED (zero velocity) until a new plan is loaded."""
        self._set(State.ABORTED, reason)

    # ----------------------------------------------------------------- the step
    def step(self, t: float, q: np.ndarray, wrench_left: np.ndarray, wrench_right: np.ndarray,
             dt: float | None = None, stamps: tuple[float, float, float] | None = None) -> Command:
        """One control step.

        Parameters
        ----------
        t : s, current time (the clock of ``t_start``).
        q : (6,) rad, measured joint angles of this robot.
        wrench_left, wrench_right : (6,) F/T readings [N, N m] of both palms, UR-driver convention
            (environment on tool, tool frame, about the palm contact centre).
        dt : s, integration step; default: time since the previous step (0.002 on the first).
        stamps : (t_q, t_wrench_left, t_wrench_right) acquisition times of the inputs; default t.

        Returns
        -------
        Command with q̇_c (6,) rad/s (zero unless active), state, reason, diagnostics.
        """
        if dt is None:
            dt = 0.002 if self._t_last is None or self.ref is None else t - self._t_last
        if self.ref is not None:
            self._t_last = t
        self._update_phase(t)
        if not self.active:
            return Command(np.zeros(6), self.state, self.reason, None)
        fault = self._fault(t, q, wrench_left, wrench_right, stamps)
        if fault:
            self.abort(fault)
            return Command(np.zeros(6), self.state, self.reason, None)
        ref, f_pd = self._desired(t, dt)
        T_m, J = self.arm.fk_jacobian(q)
        R_m = T_m[:3, :3]
        if self.state == State.PRESQUEEZE and not self._started:
            self._started = True
            dp = float(np.linalg.norm(T_m[:3, 3] - ref.p))
            da = float(np.linalg.norm(_rotation_error(ref.R, R_m)))
            if dp > self.gains.start_tolerance[0] or da > self.gains.start_tolerance[1]:
                self.abort(f"palm is {dp * 1e3:.1f} mm / {math.degrees(da):.2f} deg from the plan start")
                return Command(np.zeros(6), self.state, self.reason, None)
        # wrenches the palms exert on the object in F_0 (minus the environment-on-tool reading)
        R_l, R_r = (R_m, ref.R_other) if self.side == "left" else (ref.R_other, R_m)
        f_l = -(R_l @ wrench_left[:3])
        t_l = -(R_l @ wrench_left[3:])
        f_r = -(R_r @ wrench_right[:3])
        t_r = -(R_r @ wrench_right[3:])
        # internal wrench h_p = V†·h_{l,r} (eq 9)
        f_p = 0.5 * (f_l - f_r)
        t_p = 0.5 * (_cross(ref.r_BEl, f_l) + t_l - _cross(ref.r_BEr, f_r) - t_r)
        df = self.sigma * (f_pd * ref.n - f_p)
        dt_ = self.sigma * (-t_p)
        R_d = ref.R
        self._admittance(R_d.T @ df, R_d.T @ dt_, dt)
        # commanded palm pose and twist in F_0
        off = R_d @ self._dr
        p_c = ref.p + off
        R_cd = self._R_cd()
        R_c = R_d @ R_cd
        v_c = ref.v + R_d @ self._ddr + _cross(ref.w, off)
        w_c = ref.w + R_d @ self._dw
        xi = np.empty(6)
        k = self.gains.k_pose
        xi[:3] = v_c + k * (p_c - T_m[:3, 3])
        xi[3:] = w_c + k * _rotation_error(R_c, R_m)
        qd = np.linalg.solve(J, xi)  # eq 34
        if not np.all(np.isfinite(qd)):
            self.abort("non-finite joint-velocity command (singular Jacobian?)")
            return Command(np.zeros(6), self.state, self.reason, None)
        scale = float(np.max(np.abs(qd) / self._qd_max))
        if scale > 1.0:
            qd = qd / scale
        diag = self._diagnostics(t, ref, f_pd, f_p, t_p, f_l, f_r, t_l, t_r, off, xi)
        self._watch(t, diag)
        return Command(qd, self.state, self.reason, diag)

    # ----------------------------------------------------------------- internals
    def _reset_offsets(self) -> None:
        self._dr = np.zeros(3)
        self._ddr = np.zeros(3)
        self._quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._dw = np.zeros(3)
        self._started = False

    def _set(self, state: State, reason: str) -> None:
        self.state = state
        self.reason = reason

    def _update_phase(self, t: float) -> None:
        if self.ref is None or self.state == State.ABORTED:
            return
        if self.state == State.IDLE and self._t_release == math.inf and t >= self.t_presqueeze:
            self._set(State.PRESQUEEZE, "pre-squeeze started")
        if self.state == State.PRESQUEEZE and t >= self.t_start:
            self._set(State.EXECUTING, "plan started (s = 0)")
        if self.state in (State.EXECUTING, State.STOPPING) and self._tau >= self.ref.t_e:
            self._set(State.HOLDING, "plan finished (s = 1), holding")
        if self.state == State.RELEASING and t >= self._t_release + self.gains.release_time:
            self._set(State.IDLE, "released")

    def _desired(self, t: float, dt: float) -> tuple[PalmSample, float]:
        """Reference sample and desired internal force f_pd (N) for the current phase."""
        ref = self.ref
        assert ref is not None
        g = self.gains
        if self.state == State.PRESQUEEZE:
            x = _smoothstep((t - self.t_presqueeze) / g.squeeze_ramp_time)
            smp = ref.at(0.0)
            smp = _at_rest(smp)
            f_pd = x * smp.f_p
        elif self.state == State.STOPPING and self._stop is not None:
            ds, sd, sdd, _ = self._stop.at(t - self._t_stop)
            self._tau = ref.tau_of_s(self._s_stop + ds)
            smp = ref.at(self._tau)
            # executed s(t) = s_plan(τ(t)): rate λ = τ̇ = ṡ/ṡ_plan, s̈ = s̈_plan·λ² + ṡ_plan·λ̇
            rate = sd / smp.sd if smp.sd > 1e-9 else 0.0
            drate = (sdd - smp.sdd * rate * rate) / smp.sd if smp.sd > 1e-9 else 0.0
            smp = _time_scaled(smp, rate, drate)
            f_pd = smp.f_p
            if t - self._t_stop >= self._stop.duration:
                self._set(State.HOLDING, f"stopped at s = {smp.s:.3f}, holding ({self.reason})")
        elif self.state in (State.EXECUTING, State.STOPPING):  # STOPPING near the end: the plan's own stop
            self._tau = t - self.t_start
            smp = ref.at(self._tau)
            f_pd = smp.f_p
        elif self.state == State.HOLDING:
            smp = _at_rest(ref.at(self._tau))
            f_pd = smp.f_p
        else:  # RELEASING
            smp = _at_rest(ref.at(self._tau))
            f_pd = self._f_release * (1.0 - _smoothstep((t - self._t_release) / g.release_time))
        if self.state != State.RELEASING and f_pd > self._f_safe and t >= self._t_crush:
            f_pd = self._f_safe + (f_pd - self._f_safe) * (1.0 - _smoothstep((t - self._t_crush) / g.release_time))
        self._f_last = f_pd
        return smp, f_pd

    def _admittance(self, df: np.ndarray, dt_: np.ndarray, dt: float) -> None:
        """Integrate eq 31 one step (semi-implicit Euler), inputs in the desired palm frame."""
        g = self.gains
        acc = self._Minv_t * (df - g.D_t * self._ddr - g.K_t * self._dr)  # eq 31a
        self._ddr = self._ddr + dt * acc
        self._dr = self._dr + dt * self._ddr
        eta, eps = self._quat[0], self._quat[1:]
        K_r_eps = 2.0 * (eta * np.eye(3) - _skew(eps)).T @ (g.K_r * eps)  # K_r' ε_cd (eq 32)
        alpha = self._Minv_r * (dt_ - g.D_r * self._dw - K_r_eps)  # eq 31b
        self._dw = self._dw + dt * alpha
        # Q_cd ← exp(½·Δω·dt) ⊗ Q_cd (Δω in the desired frame)
        h = 0.5 * dt * self._dw
        a = math.sqrt(h @ h)
        dq = np.array([1.0, 0.0, 0.0, 0.0]) if a < 1e-12 else np.concatenate([[math.cos(a)], math.sin(a) / a * h])
        w0, v0 = dq[0], dq[1:]
        w1, v1 = self._quat[0], self._quat[1:]
        q = np.concatenate([[w0 * w1 - v0 @ v1], w0 * v1 + w1 * v0 + _cross(v0, v1)])
        self._quat = q / math.sqrt(q @ q)

    def _R_cd(self) -> np.ndarray:
        return matrix_from_quat(self._quat)

    def _fault(self, t: float, q: np.ndarray, wl: np.ndarray, wr: np.ndarray,
               stamps: tuple[float, float, float] | None) -> str:
        names = ("joint state", "left wrench", "right wrench")
        if stamps is not None:  # first: the value of a stream that stopped means nothing
            for name, ts in zip(names, stamps, strict=True):
                if not math.isfinite(ts):
                    return f"no {name} received"
                age = t - ts
                if not age <= self.gains.stale_timeout:
                    return f"{name} is {age * 1e3:.1f} ms old (limit {self.gains.stale_timeout * 1e3:.0f} ms)"
        for name, x in zip(names, (q, wl, wr), strict=True):
            if not np.all(np.isfinite(x)):
                return f"NaN or inf in the {name}"
        return ""

    def _watch(self, t: float, diag: Diagnostics) -> None:
        """React to slip and crushing that have lasted ``detect_time`` (rows 6-7 of docs/robustness.md)."""
        g = self.gains
        if diag.slip_detected and self.state == State.EXECUTING:
            self.stop(t, f"slip: friction ratio {diag.friction_ratio:.2f} > {g.slip_ratio:g} "
                         f"for {g.detect_time * 1e3:.0f} ms")
        crushing = diag.f_p_estimated > self._fp_max + g.crush_margin
        self._crush_since = min(self._crush_since, t) if crushing else math.inf
        ref = self.ref
        if (t - self._crush_since >= g.detect_time and self._t_crush == math.inf and self.state != State.RELEASING
                and ref is not None):
            self._t_crush = t
            tau_now = tau_end = self._tau
            if self.state == State.EXECUTING:
                self.stop(t, "crush")
                tau_end = ref.t_e if self._stop is None else ref.tau_of_s(self._s_stop + self._stop.distance)
            # the least squeeze that holds the box at rest where it is now and where the stop ends
            self._f_safe = max([ref.fp_min] + [static_fp_min(self.scene, self._friction_model, ref.theta_at(tau))
                                               for tau in (tau_now, tau_end)])
            self.reason = (f"crush: f_p {diag.f_p_estimated:.1f} N > fp_max {self._fp_max:g} + {g.crush_margin:g} N "
                           f"for {g.detect_time * 1e3:.0f} ms; squeeze eased to {self._f_safe:.1f} N")

    def _diagnostics(self, t: float, ref: PalmSample, f_pd: float, f_p: np.ndarray, t_p: np.ndarray,
                     f_l: np.ndarray, f_r: np.ndarray, t_l: np.ndarray, t_r: np.ndarray, off: np.ndarray,
                     xi: np.ndarray) -> Diagnostics:
        R_0l = ref.R_0l
        fl_l = R_0l.T @ f_l
        fr_l = R_0l.T @ f_r
        mu = self.scene.mu
        ratios = []
        for f in (fl_l, -fr_l):
            fn = f[2]
            ratios.append(math.hypot(f[0], f[1]) / (mu * fn) if fn > 0 else math.inf)
        ratio = max(ratios)
        self._slip_since = min(self._slip_since, t) if ratio > self.gains.slip_ratio else math.inf
        h_pd = np.array([0.0, 0.0, f_pd, 0.0, 0.0, 0.0])
        h_p = np.concatenate([R_0l.T @ f_p, R_0l.T @ t_p])
        return Diagnostics(s=ref.s, f_p_desired=f_pd, f_p_estimated=float(h_p[2]), h_pd=h_pd, h_p=h_p,
                           f_n_left=float(fl_l[2]), f_n_right=float(-fr_l[2]), pose_offset_position=off,
                           pose_offset_rotation=self._quat[1:].copy(), commanded_twist=xi,
                           friction_ratio=ratio, slip_detected=t - self._slip_since >= self.gains.detect_time)


def _at_rest(smp: PalmSample) -> PalmSample:
    z = np.zeros(3)
    return PalmSample(s=smp.s, f_p=smp.f_p, n=smp.n, p=smp.p, R=smp.R, v=z, w=z, a=z, wd=z, R_other=smp.R_other,
                      r_BEl=smp.r_BEl, r_BEr=smp.r_BEr, R_0l=smp.R_0l)


def _time_scaled(smp: PalmSample, rate: float, drate: float) -> PalmSample:
    """Reference followed at path-time rate λ: twist·λ, acceleration·λ² + twist·λ̇."""
    if rate == 1.0 and drate == 0.0:
        return smp
    return PalmSample(s=smp.s, f_p=smp.f_p, n=smp.n, p=smp.p, R=smp.R, v=rate * smp.v, w=rate * smp.w,
                      a=rate * rate * smp.a + drate * smp.v, wd=rate * rate * smp.wd + drate * smp.w,
                      R_other=smp.R_other, r_BEl=smp.r_BEl, r_BEr=smp.r_BEr, R_0l=smp.R_0l)
