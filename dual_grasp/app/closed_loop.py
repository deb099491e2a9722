"""Closed loop without ROS: both admittance controllers and the simulator in lockstep (2 ms).

``run_closed_loop(plan, scene)`` takes the readings at rest (``REST`` s), runs the pre-squeeze (support
under the box), releases the support at s = 0, executes the plan (switching to re-plans offered on the way,
:class:`PlanOffer`, with the box's mass changed at a given time if asked), holds, and returns time series plus
the acceptance metrics: true slip (contact-vs-box), palm-vs-box motion, the paper's force-accuracy indexes
ε_max / ε_med (eqs 36-38), the friction cone with the true μ at every sample and the coupled
(limit-surface) friction ratio.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dual_grasp.analysis.run import palm_accelerations
from dual_grasp.control.admittance import AdmittanceController, Command, Peers, State
from dual_grasp.control.filter import LowPass
from dual_grasp.control.gains import AdmittanceGains, load_gains
from dual_grasp.control.supervisor import Unanswered, is_fail_safe
from dual_grasp.model.friction import FRICTION_MODELS, cone_ratio, sliding_weights, torsional_mu
from dual_grasp.model.grasp import contact_forces
from dual_grasp.model.kinematics import UR10E_DH, Arm
from dual_grasp.model.palms import palm_motion, tool_inertia
from dual_grasp.model.path import ObjectMotion, rot_xyz
from dual_grasp.model.plan import SCHEMA, Plan
from dual_grasp.model.rotations import pose_distance
from dual_grasp.model.scene import SIDES, Scene
from dual_grasp.model.uncertainty import com_shift
from dual_grasp.sim.driver import DriverArm, FidelityProfile, fidelity_profile, wrench_frame
from dual_grasp.sim.faults import FaultSchedule
from dual_grasp.sim.mjcf import SimParams
from dual_grasp.sim.simulator import MassChange, Readings, Simulator


@dataclass(frozen=True)
class ClosedLoopResult:
    """Time series (one row per 2 ms step) and metrics of one closed-loop run.

    Attributes
    ----------
    t : (k,) s, time since the controllers took the plan (``REST`` s before the pre-squeeze); the plan's
        s = 0 is at ``t_start``.
    t_start, t_e : s, start and duration of the plan executed (after a switch: the switch time + the re-plan's).
    s : (k,) path parameter executed (left controller).
    state : (k, 2) controller states [left, right] (``State`` values).
    f_n : (k, 2) N, pushing normal force measured by each palm's F/T sensor, low-passed as the controllers do, with
        the tool's inertia added back at the palm's acceleration (as ``dual-grasp analyze`` does with a bag).
    f_n_true : (k, 2) N, ground-truth pushing normal force of each contact (simulator contact wrench).
    f_n_plan : (k, 2) N, planned pushing normal force |f_N| at the executed s.
    f_p_est : (k,) N, internal force estimated by the left controller (eq 9).
    slip : (k, 2, 2) true slip since release [side, (mm, deg)], contact-vs-box.
    palm_motion : (k, 2, 2) palm-vs-box motion since release [side, (mm, deg)] (includes pad deflection).
    sliding_ratio : (k, 2) ground-truth |f_T|/(μ f_N) with the true μ.
    coupled_ratio : (k, 2) ground-truth √((f_T/μ)² + (t_N/μ_t)²)/f_N, μ_t = (2/3)μR.
    object_pos : (k, 3) m, box COM (ground truth).
    object_rot : (k, 3, 3) box orientation R_0b (ground truth).
    q, qd : (k, 2, 6) joint angles (rad) and velocities (rad/s) [side, joint], UR joint order.
    contact_wrench : (k, 2, 6) N, N m: wrench each palm exerts on the box, F_0, about the contact centre (truth).
    transitions : the controllers' state changes, (step k, side index, state value, reason) in time order.
    t_fault : s, time of the first scheduled fault (inf: none).
    notes : the controllers' warnings (software tare) and their hand_back_control calls, in time order.
    metrics : dict of the acceptance figures (see :func:`metrics`).
    switched : per side [left, right], the stamps (s after s = 0) of the re-plans its controller switched to.
    refused : (side, why) of every offered re-plan a controller refused.
    """

    t: np.ndarray
    t_start: float
    t_e: float
    s: np.ndarray
    state: np.ndarray
    f_n: np.ndarray
    f_n_true: np.ndarray
    f_n_plan: np.ndarray
    f_p_est: np.ndarray
    slip: np.ndarray
    palm_motion: np.ndarray
    sliding_ratio: np.ndarray
    coupled_ratio: np.ndarray
    object_pos: np.ndarray
    object_rot: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    contact_wrench: np.ndarray
    transitions: list[tuple[int, int, int, str]]
    metrics: dict[str, float]
    t_fault: float = math.inf
    notes: tuple[str, ...] = ()
    switched: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
    refused: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class PlanOffer:
    """A re-plan reaching both controllers at ``t`` with s = 0 at its stamp ``t_switch`` (both s after the running
    plan's s = 0), as the plan topic brings it to the admittance nodes."""

    t: float
    plan: Plan
    t_switch: float


REST_SPEED = 0.02
"""rad/s, every joint of both arms slower than this is at rest (the fault acceptance)."""
ZERO_STEP = 10
"""The step at which the controllers' zero_ftsensor acts (the box settled on its support, before the rest window)."""
REST = 0.15
"""s between the plan take and the pre-squeeze: the controllers' readings at rest (their rest check and tare)."""


def _measure(arms: dict[str, DriverArm], sim: Simulator, r: Readings, gain: float) -> dict[str, np.ndarray]:
    """The F/T readings the drivers publish for the simulator's readings ``r``, (6,) per side, times ``gain``."""
    return {side: gain * arm.wrench_reading(r.t, r.wrench[side], sim.palm_pose(side)[:3, :3])
            for side, arm in arms.items()}


def with_constant_fp(plan: Plan, f_p: float) -> Plan:
    """The same motion with the squeeze held at ``f_p`` (N): a control case that must slip at 8 N."""
    smp = plan.samples
    shift = f_p - smp.f_p
    f_left = smp.f_left.copy()
    f_right = smp.f_right.copy()
    f_left[:, 2] += shift
    f_right[:, 2] -= shift
    samples = dataclasses.replace(smp, f_p=np.full_like(smp.f_p, f_p), fpd=np.zeros_like(smp.fpd),
                                  fpdd=np.zeros_like(smp.fpdd), f_left=f_left, f_right=f_right)
    return dataclasses.replace(plan, samples=samples, fp_mode="constant")


def run_closed_loop(
    plan: Plan,
    scene: Scene,
    gains: AdmittanceGains | None = None,
    sim_params: SimParams | None = None,
    hold_time: float = 1.0,
    profile: FidelityProfile | None = None,
    faults: FaultSchedule | None = None,
    truth: Scene | None = None,
    ft_scale: float = 0.0,
    mass_change: MassChange | None = None,
    offers: Sequence[PlanOffer] = (),
) -> ClosedLoopResult:
    """Run pre-squeeze, execution and hold of ``plan`` with both controllers and the simulator.

    Parameters
    ----------
    plan : the plan to execute.
    scene : the scene it was made for and the controllers use (the simulator uses its true μ, not μ*).
    gains : admittance gains (default ``config/admittance.yaml``).
    sim_params : simulator settings.
    hold_time : s, hold after s = 1.
    profile : how the robots and their drivers behave (default ``ideal``: perfect sensors, instant actuators);
        ``ur10e``: the F/T sensor's errors and the command path of :class:`dual_grasp.sim.driver.DriverArm`.
        The controllers zero the sensors (``zero_ftsensor``) before the pre-squeeze, as the nodes do.
    faults : the fault schedule; every kind acts here: ``stall`` freezes that arm's readings (stamps and
        values), ``stall_wrench`` its wrench alone, ``kill`` stops stepping that arm's controller (its arm keeps
        the last command, the other controller sees it silent and stops that arm through its driver's
        ``hand_back_control``), ``pause`` does so for its duration, ``frame`` gives its wrench the wrong
        ``frame_id``. Each controller hears the other's command of the previous step, and a ``hand_back_control`` is
        answered after the step that called it, as messages and services take time: two controllers that find
        each other silent in one step can both call it before either sees the other's.
    truth : the box as it really is (mass, inertia, COM offset e_x/e_y, μ), for the simulator and the
        ground-truth friction ratios (default ``scene``); the box starts with its contact centres where the
        plan puts the palms, so its COM sits where ``truth``'s offsets say.
    ft_scale : common-mode scale error of both F/T sensors: every reading is (1 + this) times the profile's.
    mass_change : the box's mass and inertia scaled by its factor at its time (s after s = 0) in the simulator.
    offers : re-plans offered to both controllers (:class:`PlanOffer`), in time order; each controller takes or
        refuses one as an admittance node does. The run lasts until the last of them could end too.

    Returns
    -------
    ClosedLoopResult.
    """
    gains = gains or load_gains()
    smp = plan.samples
    box = np.eye(4)
    box[:3, :3] = rot_xyz(smp.theta[0])
    truth = truth or scene
    box[:3, 3] = smp.r[0] + box[:3, :3] @ com_shift(scene, truth)
    sim = Simulator(truth, UR10E_DH, box, smp.q_left[0], smp.q_right[0], sim_params)
    ctrl = {side: AdmittanceController(side, scene, Arm.from_setup(scene.robot(side)), gains,
                                       partner_arm=Arm.from_setup(scene.robot(SIDES[1 - j])))
            for j, side in enumerate(SIDES)}
    dt = sim.dt
    profile = profile or fidelity_profile("ideal")
    faults = faults or FaultSchedule()
    arms = {side: DriverArm(profile, side, scene.qd_hw_max, *sim.tool(side), scene.g_vec, dt,
                            faults.wrench_sign(side), faults.tare_fail(side),
                            faults.wrong_frame(side)) for side in SIDES}
    s_prev = -math.inf
    t_start = REST + gains.presqueeze_time
    for c in ctrl.values():
        c.load_plan(plan, t_start)
    t_e = float(smp.t[-1] - smp.t[0])
    t_end = max([t_e] + [o.t_switch + o.plan.t_e for o in offers])
    steps = int(math.ceil((t_start + t_end + hold_time) / dt))
    pending = list(offers)
    refused: list[tuple[str, str]] = []
    accepted: dict[float, Plan] = {}  # the re-plans the left controller took, by their stamp (its clock)
    running = (0.0, plan)  # (s after s = 0, plan) of the plan the left controller executes now
    t = np.empty(steps)
    s = np.zeros(steps)
    state = np.zeros((steps, 2), dtype=int)
    f_n = np.zeros((steps, 2))
    f_n_plan = np.zeros((steps, 2))
    f_n_true = np.zeros((steps, 2))
    f_p_est = np.zeros(steps)
    slip = np.zeros((steps, 2, 2))
    palm = np.zeros((steps, 2, 2))
    sliding = np.zeros((steps, 2))
    coupled = np.zeros((steps, 2))
    obj = np.zeros((steps, 3))
    obj_rot = np.zeros((steps, 3, 3))
    q_all = np.zeros((steps, 2, 6))
    qd_all = np.zeros((steps, 2, 6))
    cw_all = np.zeros((steps, 2, 6))
    ft_raw = np.zeros((steps, 2, 3))  # F/T force readings, palm frame
    palm_R = np.zeros((steps, 2, 3, 3))
    palm_p = np.zeros((steps, 2, 3))
    transitions: list[tuple[int, int, int, str]] = []
    notes: list[str] = []
    plan_fn = {id(p): np.stack([p.samples.f_left[:, 2], -p.samples.f_right[:, 2]], axis=1)
               for p in [plan] + [o.plan for o in offers]}
    # ground truth with the true μ (the simulator's), not μ*: what the rubber really allows
    w_sliding = sliding_weights(truth.mu)
    w_coupled = FRICTION_MODELS["limit_surface"].cone_weights(truth.mu, torsional_mu(truth.mu, truth.contact_radius))
    palm_ref: dict[str, np.ndarray] = {}
    frames = {side: wrench_frame(profile.name, side) for side in SIDES}
    ft_filter = LowPass(gains.ft_cutoff)
    readings = sim.readings()
    measured = _measure(arms, sim, readings, 1.0 + ft_scale)
    # newest (q, wrench, stamp, qd) received of each arm
    seen = {side: (readings.q[side], 0.0, readings.qd[side]) for side in SIDES}  # joint state: q, stamp, q̇
    seen_wrench = {side: (measured[side], 0.0) for side in SIDES}  # wrench, stamp
    last: dict[str, Command | None] = dict.fromkeys(SIDES)
    t_last = dict.fromkeys(SIDES, 0.0)
    # as admittance_node: the other controller's silence against its arm's readings as they arrive at this one (a
    # controller stalled itself receives nothing meanwhile, and its stall is not the other's silence)
    unanswered = {side: Unanswered() for side in SIDES}
    answered_at = dict.fromkeys(SIDES, -math.inf)
    killed: set[str] = set()
    t_fault = math.inf
    for k in range(steps):
        tk = sim.t
        if k == ZERO_STEP:  # the controllers' zero_ftsensor, palms at rest on the box, before the rest window
            for arm in arms.values():
                arm.zero_ftsensor()
            measured = _measure(arms, sim, readings, 1.0 + ft_scale)
        qd = {}
        for side, arm in arms.items():
            for f in faults.due(side, s_prev, tk - t_start):
                t_fault = min(t_fault, tk)
                if f.kind == "protective_stop":
                    arm.protective_stop(f"fault {f.spec}")
                elif f.kind == "program_stop":
                    arm.dashboard_stop()
                elif f.kind == "kill":
                    killed.add(side)
            if faults.paused(side, tk - t_start):
                t_fault = min(t_fault, tk)
            if faults.stalled(side, tk - t_start):
                t_fault = min(t_fault, tk)
            else:
                seen[side] = (readings.q[side], tk, readings.qd[side])
            if faults.wrench_stalled(side, tk - t_start):
                t_fault = min(t_fault, tk)
            else:
                seen_wrench[side] = (measured[side], tk)
        s_prev = tk - t_start
        while pending and tk - t_start >= pending[0].t:  # each node's next step judges the plan it received
            offer = pending.pop(0)
            for side in SIDES:
                if side not in killed:
                    why = ctrl[side].offer_plan(offer.plan, t_start + offer.t_switch, tk)
                    if why:
                        refused.append((side, why))
                    elif side == "left":
                        accepted[t_start + offer.t_switch] = offer.plan
        if mass_change is not None and tk - t_start >= mass_change.t:
            sim.scale_box_mass(mass_change.factor)
            mass_change = None
        handed_back = []
        # each controller hears the other's command of the step before, not this one's
        heard, heard_at = dict(last), dict(t_last)
        for j, side in enumerate(SIDES):
            other = SIDES[1 - j]
            c = ctrl[side]
            # as admittance_node: a step only on fresh readings of all three streams; a stream that is late keeps
            # the last command on the arm until it is stale_timeout old (the watchdog: then the step aborts)
            stamps = (seen[side][1], seen_wrench["left"][1], seen_wrench["right"][1])
            ages = [tk - ts for ts in stamps]
            waiting = max(ages) > 0.0 and max(ages) <= gains.stale_timeout and c.state != State.ABORTED
            listening = side not in killed and not faults.paused(side, tk - t_start)
            if listening:
                if heard[other] is not None and heard_at[other] > answered_at[side]:
                    unanswered[side].answered()
                    answered_at[side] = heard_at[other]
                if not faults.stalled(other, tk - t_start):
                    unanswered[side].reading(tk)
            if listening and not waiting:
                for sd in SIDES:
                    c.check_frame(sd, arms[sd].frame_id, frames[sd], tk)
                partner = heard[other]
                fresh = tk - seen[other][1] <= gains.stale_timeout
                peers = Peers(program_running=(arms["left"].program_running, arms["right"].program_running),
                              speed_scaling=(arms["left"].speed_scaling, arms["right"].speed_scaling),
                              partner_state=None if partner is None else partner.state,
                              partner_reason="" if partner is None else partner.reason,
                              partner_age=unanswered[side].age, partner_q=seen[other][0] if fresh else None,
                              partner_qd=seen[other][2] if fresh else None)
                cmd = c.step(tk, seen[side][0], seen_wrench["left"][0], seen_wrench["right"][0], dt, stamps, peers)
                notes.extend(c.notes)
                c.notes.clear()
                if cmd.stop_partner:
                    handed_back.append((side, other))
                arms[side].cmd(tk, cmd.qd)
                last[side], t_last[side] = cmd, tk
            cmd = last[side]
            qd[side] = arms[side].applied_qd(tk, dt, readings.q[side])
            state[k, j] = int(cmd.state)
            if k == 0 or state[k - 1, j] != state[k, j]:
                transitions.append((k, j, int(cmd.state), cmd.reason))
            if side == "left" and cmd.diagnostics is not None:
                s[k] = cmd.diagnostics.s
                f_p_est[k] = cmd.diagnostics.f_p_estimated
        for caller, side in handed_back:
            arms[side].hand_back_control()
            notes.append(f"{caller}: called hand_back_control of the {side} arm at t = {tk - t_start:.3f} s")
        if sim.supported and tk >= t_start and sim.palms_squeeze():
            sim.release_support()
            T_b = sim.object_pose()
            palm_ref = {side: np.linalg.inv(T_b) @ sim.palm_pose(side) for side in SIDES}
        readings = sim.step(qd["left"], qd["right"])
        for side, arm in arms.items():
            arm.check_safety(readings.wrench[side][:3], readings.qd[side])
        measured = _measure(arms, sim, readings, 1.0 + ft_scale)
        t[k] = readings.t
        T_b = readings.object_pose
        obj[k] = T_b[:3, 3]
        obj_rot[k] = T_b[:3, :3]
        R_0l = T_b[:3, :3] @ scene.R_bl
        # the planned force of the plan executed now: the last one the left controller switched to
        switched_left = ctrl["left"].switched_at
        if switched_left and switched_left[-1] - t_start != running[0]:
            running = (switched_left[-1] - t_start, accepted[switched_left[-1]])
        t0, run_plan = running
        tau = min(max(readings.t - t_start - t0, 0.0), run_plan.t_e)
        i = min(int(round(tau / run_plan.dt)), len(run_plan.samples) - 1)
        f_n_plan[k] = np.abs(plan_fn[id(run_plan)][i])
        for j, side in enumerate(SIDES):
            P = sim.palm_pose(side)
            palm_R[k, j], palm_p[k, j] = P[:3, :3], P[:3, 3]
            ft_raw[k, j] = measured[side][:3]
            sign = 1.0 if side == "left" else -1.0
            cw = readings.contact_wrench[side]
            q_all[k, j], qd_all[k, j], cw_all[k, j] = readings.q[side], readings.qd[side], cw
            fl = R_0l.T @ cw[:3]
            fn = sign * fl[2]
            f_n_true[k, j] = fn
            x = np.array([fl[0], fl[1], R_0l[:, 2] @ cw[3:]])
            sliding[k, j] = cone_ratio(x, fn, w_sliding)
            coupled[k, j] = cone_ratio(x, fn, w_coupled)
            if palm_ref:
                sl = sim.slip(side)
                slip[k, j] = (sl[0] * 1e3, math.degrees(sl[1]))
                d, ang = pose_distance(palm_ref[side], np.linalg.inv(T_b) @ P)
                palm[k, j] = (d * 1e3, math.degrees(ang))
    normal = np.einsum("kij,j->ki", obj_rot, scene.R_bl[:, 2])  # n_l = z_l in F_0 at each step
    for j, side in enumerate(SIDES):
        reading = ft_raw[:, j] + tool_inertia(palm_R[:, j], palm_accelerations(t, palm_p[:, j]), gains.tool_mass)[:, :3]
        f0 = -np.einsum("kij,kj->ki", palm_R[:, j], reading)
        f_n[:, j] = (1.0 if side == "left" else -1.0) * np.einsum("ki,ki->k", normal, f0)
    for k in range(steps):
        f_n[k] = ft_filter.update(f_n[k], dt)
    switched = tuple(tuple(ts - t_start for ts in ctrl[side].switched_at) for side in SIDES)
    if running[1] is not plan:
        t_e = running[0] + running[1].t_e
    res = ClosedLoopResult(t=t, t_start=t_start, t_e=t_e, s=s, state=state, f_n=f_n, f_n_true=f_n_true,
                           f_n_plan=f_n_plan, f_p_est=f_p_est, slip=slip, palm_motion=palm, sliding_ratio=sliding,
                           coupled_ratio=coupled, object_pos=obj, object_rot=obj_rot, q=q_all, qd=qd_all,
                           contact_wrench=cw_all, transitions=transitions, metrics={}, t_fault=t_fault,
                           notes=tuple(notes), switched=switched, refused=tuple(refused))
    return dataclasses.replace(res, metrics=metrics(res))


def metrics(res: ClosedLoopResult) -> dict[str, float]:
    """Acceptance figures of a run.

    Returns
    -------
    dict with ``slip_mm``, ``slip_deg`` (max true slip over both palms after release),
    ``palm_mm``, ``palm_deg`` (max palm-vs-box motion), ``eps_max_left/right`` and
    ``eps_med_left/right`` (%, eqs 36-38 over the execution s ∈ [0, 1], the contact's |f_N| measured
    by the simulator against the plan's), ``eps_ft_max/med_left/right`` (the same from the F/T
    sensors, which also feel the inertia of palm and pad, like the paper's), ``inside_cone`` (1.0 if
    the true-μ sliding ratio < 1 at every held sample),
    ``max_sliding_ratio``, ``max_coupled_ratio``, ``aborted`` (1.0 if a controller aborted or stopped
    fail-safe), ``completed`` (1.0 if the path reached s = 1: not after a controlled stop, e.g. on slip),
    ``fn_true_max`` (N, the largest true normal force of either palm); after a fault also ``stop_time`` (s
    from the fault until both arms' joint speeds stay below ``REST_SPEED``) and ``recorded_after_fault`` (s).
    """
    held = res.t > res.t_start
    run = held & (res.t <= res.t_start + res.t_e)
    out: dict[str, float] = {
        "slip_mm": float(res.slip[:, :, 0].max()),
        "slip_deg": float(res.slip[:, :, 1].max()),
        "palm_mm": float(res.palm_motion[:, :, 0].max()),
        "palm_deg": float(res.palm_motion[:, :, 1].max()),
    }
    for j, side in enumerate(SIDES):
        mod = res.f_n_plan[run, j]
        for tag, exp in (("", res.f_n_true[run, j]), ("ft_", res.f_n[run, j])):
            out[f"eps_{tag}max_{side}"] = float((exp.max() - mod.max()) / mod.max() * 100.0)  # eq 36
            out[f"eps_{tag}med_{side}"] = float((exp.mean() - mod.mean()) / mod.mean() * 100.0)  # eqs 37-38
    out["max_sliding_ratio"] = float(res.sliding_ratio[held].max())
    out["max_coupled_ratio"] = float(res.coupled_ratio[held].max())
    out["inside_cone"] = float(out["max_sliding_ratio"] < 1.0)
    out["aborted"] = float(np.any(res.state == int(State.ABORTED))
                           or any(is_fail_safe(reason) for *_, reason in res.transitions))
    out["completed"] = float(res.s.max() >= 1.0 - 1e-9)  # a plan's last sample may round below 1
    out["fn_true_max"] = float(res.f_n_true.max())
    if math.isfinite(res.t_fault):
        out["stop_time"] = stop_time(res.t, res.qd, res.t_fault)
        out["recorded_after_fault"] = float(res.t[-1] - res.t_fault)
    return out


def stop_time(t: np.ndarray, qd: np.ndarray, t_fault: float) -> float:
    """s from ``t_fault`` until every joint speed stays below ``REST_SPEED``: times t (n,), speeds qd (n, ..., 6)
    rad/s (0 when nothing moves after the fault)."""
    moving = np.abs(qd).reshape(len(t), -1).max(axis=1) >= REST_SPEED
    last_moving = np.flatnonzero(moving & (t >= t_fault))
    return float(t[last_moving[-1]] - t_fault) if last_moving.size else 0.0


def hold_plan(scene: Scene, r: np.ndarray, theta: np.ndarray, f_p: float, duration: float = 0.5,
              dt: float = 0.004) -> Plan:
    """A plan that holds the box still at (r (3,) m, θ (3,) rad) squeezed by ``f_p`` (N).

    The static case of eqs 10-11 (r̈ = ω = ω̇ = 0), with the joint angles of both robots from the
    IK branch nearest their home postures; for static-hold, creep and start-up checks.
    """
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    rest = ObjectMotion.at_rest(np.tile(r, (n, 1)), np.tile(theta, (n, 1)))
    forces = contact_forces(scene, rest, f_p)
    q = {}
    for side in SIDES:
        T = palm_motion(scene, side, rest).T[0]
        q[side] = Arm.from_setup(scene.robot(side)).ik_nearest(T, scene.robot(side).home_q)
    zeros, z3 = np.zeros(n), np.zeros((n, 3))
    samples = {
        "t": t, "s": zeros, "sd": zeros, "sdd": zeros, "sddd": zeros, "f_p": np.full(n, float(f_p)),
        "fpd": zeros, "fpdd": zeros, "r": rest.r, "rd": z3, "rdd": z3, "theta": rest.theta, "omega": z3,
        "omegad": z3, "q_left": np.tile(q["left"], (n, 1)), "q_right": np.tile(q["right"], (n, 1)),
        "qd_left": np.zeros((n, 6)), "qd_right": np.zeros((n, 6)), "f_left": forces.f_left,
        "f_right": forces.f_right, "t_left_N": forces.t_left_N, "t_right_N": forces.t_right_N,
    }
    d = {
        "schema": SCHEMA, "motion": "hold", "fp_mode": "constant", "t_e": float(t[-1]), "objective": 0.0,
        "solver": {"name": "none", "status": "static", "success": True, "iterations": 0, "wall_time_s": 0.0,
                   "intervals": 0},
        "params": scene.plan_params(), "robots": scene.robots_params(),
        "path": {"degree": 1, "position_control_points": [list(map(float, r))] * 2,
                 "angle_control_points": [list(map(float, theta))] * 2, "knots": None},
        "samples": {k: np.asarray(v).tolist() for k, v in samples.items()},
    }
    return Plan.from_dict(d, "hold_plan")
