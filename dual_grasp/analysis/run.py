"""What a recorded run achieved against its plan: the paper's Tables 1-3 for the run (§5.3), slip, friction.

Pure numpy on arrays extracted from a bag (:func:`load_run`); no ROS import. Times are seconds from
the plan's execution start (GraspPlan header.stamp, s = 0), taken from message header stamps (the
receive time when a stamp is zero). Forces are contact forces the palms exert on the object,
projected on the contact frame F_l (z_l = left palm pushing direction), as the plan's ``f_left`` /
``f_right`` (eq 11). Sources, best first:

- ``/sim/<side>/contact_wrench``: palm-on-object wrench in F_0 (simulator ground truth);
- ``/<side>/force_torque_sensor_broadcaster/wrench``: UR convention, the wrench the environment exerts
  on the tool in the tool (palm) frame; palm-on-object = −that, rotated to F_0 with the palm pose from
  ``Arm.fk`` of the recorded joint states.

F_0 → F_l uses the measured object orientation (``/sim/object_pose``) when recorded, else the planned
one, with R_0l = R_0b·R_bl.

Re-plans: time zero is the stamp of the last recorded plan that is not a re-plan (no ``replanned_from``);
a re-plan recorded after it that the controllers switched to (an AdmittanceState reason :data:`SWITCHED` with
its stamp) is spliced in at its stamp (:func:`spliced`), so Table 2's t_e and every comparison with the plan
(ε, the plan's forces) are against the plan actually executed. A re-plan the controllers refused is not.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.signal import savgol_filter
from scipy.spatial.transform import Rotation, Slerp

from dual_grasp.analysis.tables import PlanSummary, summarize
from dual_grasp.errors import ConfigError
from dual_grasp.model.friction import cone_ratio, friction_model, sliding_weights, torsional_mu
from dual_grasp.model.kinematics import UR10E_JOINT_NAMES, Arm
from dual_grasp.model.palms import TOOL_MASS, tool_inertia
from dual_grasp.model.path import rot_xyz
from dual_grasp.model.plan import SAMPLE_FIELDS, SCHEMA, SIDES, Plan, PlanSamples
from dual_grasp.model.rotations import continuous_quats, pose_distance
from dual_grasp.recording.bag import read_bag
from dual_grasp.recording.plan_msg import plan_from_msg
from dual_grasp.topics import (
    OBJECT_POSE_TOPIC,
    PLAN_TOPIC,
    contact_wrench_topic,
    joint_states_topic,
    pad_pose_topic,
    state_topic,
    wrench_topic,
)

CONE_LIMIT = 0.99  # |f_T|/(μ f_N) counted as "at the cone": a sliding contact's friction saturates at 1
SWITCHED = "switched to the re-plan stamped "
"""Reason prefix of a controller that switched to a re-plan (``dual_grasp.control.supervisor.SWITCHED``; analysis
does not import the control layer, test_switch_supervisor checks that the two agree)."""


# ----------------------------------------------------------------------------- data from a bag
@dataclass
class RunData:
    """Arrays of one run; every ``t`` is (n,) s from the execution start.

    object_pose : (t, (n, 4, 4) F_b in F_0) or None.
    joints : side → (t, q (n, 6) rad, qd (n, 6) rad/s), UR joint order.
    contact : side → (t, (n, 6) palm-on-object wrench [f N, t N m] in F_0 about the contact point) from the
        simulator; (n, 3) when only the force is known.
    ft : side → (t, (n, 6) UR-convention F/T reading [f N, t N m] in the palm frame).
    tool_mass : kg, mass below each F/T sensor, whose inertia the readings carry (the controllers' ``tool_mass``).
    true_slip : side → (t, (n, 2) [mm, deg]) contact-against-box slip since s = 0, where the simulator's
        ground truth is known: ``dual-grasp simulate``, or a bag with ``/sim/<side>/pad_pose`` and the box pose.
    states : AdmittanceState records (t, side, state_name, reason, friction_ratio, slip_detected), with
        slip_detected None where the controller's slip flag was not recorded.
    """

    plan: Plan
    plan_source: str
    object_pose: tuple[np.ndarray, np.ndarray] | None = None
    joints: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    contact: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    ft: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    true_slip: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    states: list[tuple[float, str, str, str, float, bool | None]] = field(default_factory=list)
    tool_mass: float = TOOL_MASS
    recovered: bool = False
    switched_at: list[float] = field(default_factory=list)  # s, where re-plans were spliced into ``plan``


def _stamp_ns(msg: Any) -> int:
    st = msg.header.stamp
    return int(st.sec) * 1_000_000_000 + int(st.nanosec)


def _times(records: list[tuple[int, Any]], t0_ns: int) -> np.ndarray:
    return np.array([((_stamp_ns(m) or log) - t0_ns) * 1e-9 for log, m in records])


def _xyz(v: Any) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))


def _pose_matrix(p: Any) -> np.ndarray:
    T = np.eye(4)
    q = p.orientation
    T[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    T[:3, 3] = _xyz(p.position)
    return T


def _joint_arrays(records: list[tuple[int, Any]], side: str, t0_ns: int) -> tuple[np.ndarray, ...]:
    names = [f"{side}_{j}" for j in UR10E_JOINT_NAMES]
    q, qd = [], []
    for _, m in records:
        idx = [list(m.name).index(n) for n in names] if set(names) <= set(m.name) else list(range(6))
        pos, vel = np.asarray(m.position, float), np.asarray(m.velocity, float)
        q.append(pos[idx])
        qd.append(vel[idx] if vel.size >= 6 else np.full(6, np.nan))
    return _times(records, t0_ns), np.array(q).reshape(-1, 6), np.array(qd).reshape(-1, 6)


def spliced(plan: Plan, at: float, replan: Plan) -> Plan:
    """``plan`` up to ``at`` (s), then ``replan`` with its t = 0 there, on one uniform grid no coarser than
    ``plan``'s (every sample array interpolated linearly); extras record the splice in ``switched``."""
    total = at + replan.t_e
    n = int(np.ceil(total / plan.dt - 1e-9)) + 1
    t = np.linspace(0.0, total, n)
    after = t >= at
    arrays = {"t": t}
    for name in SAMPLE_FIELDS:
        if name == "t":
            continue
        a, b = getattr(plan.samples, name), getattr(replan.samples, name)
        x, y = a.reshape(len(a), -1), b.reshape(len(b), -1)
        cols = [np.where(after, np.interp(t - at, replan.samples.t, yc), np.interp(t, plan.samples.t, xc))
                for xc, yc in zip(x.T, y.T, strict=True)]
        arrays[name] = np.stack(cols, axis=1).reshape((n, *a.shape[1:]))
    extras = {**plan.extras, "switched": [*plan.extras.get("switched", []), {"at": at, "t_e": replan.t_e}]}
    return dataclasses.replace(plan, t_e=total, samples=PlanSamples(**arrays), extras=extras)


def load_run(bag: str | os.PathLike[str], plan: Plan | None = None) -> RunData:
    """Extract a run's arrays from a bag; the plan is ``plan`` or the recorded ``/dual_grasp/plan``, with the
    re-plans the controllers switched to spliced in (module doc).

    Time zero is the header.stamp of the last recorded plan that is not a re-plan; with ``--plan`` and no
    recorded plan it is the first AdmittanceState in EXECUTING, else the first message of the bag.
    """
    per_side = (joint_states_topic, wrench_topic, contact_wrench_topic, state_topic, pad_pose_topic)
    topics = [PLAN_TOPIC, OBJECT_POSE_TOPIC] + [f(s) for s in SIDES for f in per_side]
    b = read_bag(bag, topics)
    recorded = [(_stamp_ns(m) or log, plan_from_msg(m, Plan.from_dict, SCHEMA))
                for log, m in b.messages.get(PLAN_TOPIC, [])]
    fresh = [k for k, (_, p) in enumerate(recorded) if "replanned_from" not in p.extras] or [0]
    replans = recorded[fresh[-1] + 1:]
    t0_ns = recorded[fresh[-1]][0] if recorded else None
    if plan is None:
        if not recorded:
            raise ConfigError("--plan", f"{os.fspath(bag)} has no {PLAN_TOPIC} message; pass the plan.json with --plan")
        plan, source = recorded[fresh[-1]][1], f"recorded {PLAN_TOPIC}"
    else:
        source = "--plan"
    if t0_ns is None:
        starts = [_stamp_ns(m) or t for s in SIDES for t, m in b.messages.get(state_topic(s), [])
                  if m.state_name == "EXECUTING"]
        firsts = [recs[0][0] for recs in b.messages.values() if recs]
        if not starts and not firsts:
            raise ConfigError("bag", f"{os.fspath(bag)} holds none of the topics analyze reads ({', '.join(topics)})")
        t0_ns = min(starts) if starts else min(firsts)
    data = RunData(plan=plan, plan_source=source, recovered=b.recovered)
    if recs := b.messages.get(OBJECT_POSE_TOPIC):
        data.object_pose = (_times(recs, t0_ns), np.array([_pose_matrix(m.pose) for _, m in recs]))
    for s in SIDES:
        if recs := b.messages.get(joint_states_topic(s)):
            data.joints[s] = _joint_arrays(recs, s, t0_ns)
        if recs := b.messages.get(contact_wrench_topic(s)):
            data.contact[s] = (_times(recs, t0_ns),
                               np.array([_xyz(m.wrench.force) + _xyz(m.wrench.torque) for _, m in recs]))
        if recs := b.messages.get(wrench_topic(s)):
            data.ft[s] = (_times(recs, t0_ns),
                          np.array([_xyz(m.wrench.force) + _xyz(m.wrench.torque) for _, m in recs]))
        if (recs := b.messages.get(pad_pose_topic(s))) and data.object_pose is not None:
            slip = pad_slip(data.object_pose, _times(recs, t0_ns), np.array([_pose_matrix(m.pose) for _, m in recs]))
            if slip is not None:
                data.true_slip[s] = slip
        for t, m in b.messages.get(state_topic(s), []):
            ts = ((_stamp_ns(m) or t) - t0_ns) * 1e-9
            data.states.append((ts, s, str(m.state_name), str(m.reason), float(m.friction_ratio),
                                bool(m.slip_detected)))
    data.states.sort()
    # the stamps (s, printed to 1 ms) the controllers say they switched at
    switches = {float(r[len(SWITCHED):].split(" ", 1)[0]) for _, _, _, r, _, _ in data.states if r.startswith(SWITCHED)}
    for stamp_ns, replan in replans:
        if any(abs(ts - stamp_ns * 1e-9) < 1.5e-3 for ts in switches):
            at = (stamp_ns - t0_ns) * 1e-9
            data.plan = spliced(data.plan, at, replan)
            data.switched_at.append(at)
    return data


# ----------------------------------------------------------------------------- kinematics helpers
def _sample_rotations(t_src: np.ndarray, T_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations of poses (t_src, T_src) at times t (slerp, clamped to the ends)."""
    if len(t_src) == 1:
        return np.repeat(T_src[:1, :3, :3], len(t), axis=0)
    slerp = Slerp(t_src, Rotation.from_matrix(T_src[:, :3, :3]))
    return slerp(np.clip(t, t_src[0], t_src[-1])).as_matrix()


def _sample_linear(t_src: np.ndarray, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """x (n_src, k) linearly interpolated at t, clamped."""
    return np.stack([np.interp(t, t_src, x[:, k]) for k in range(x.shape[1])], axis=1)


def object_rotation(data: RunData, t: np.ndarray) -> np.ndarray:
    """(n, 3, 3) R_0b at times t: measured when recorded, else planned (eq 17b, clamped to the plan)."""
    if data.object_pose is not None:
        return _sample_rotations(data.object_pose[0], data.object_pose[1], t)
    s = data.plan.samples
    return rot_xyz(_sample_linear(s.t, s.theta, t))


def palm_poses(data: RunData, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, (n, 4, 4)) palm poses in F_0 from the recorded joint states (Arm.fk)."""
    t, q, _ = data.joints[side]
    frames = data.plan.robots[side]
    arm = Arm(frames.base, frames.tool, side)
    return t, np.array([arm.fk(qi) for qi in q])


def measured_forces(data: RunData, side: str) -> tuple[np.ndarray, np.ndarray, str] | None:
    """(t, (n, 3) palm-on-object force in F_l, source topic) or None when nothing was recorded.

    The simulator's contact wrench where it was recorded; else the F/T readings with the inertia of the tool
    below the sensor added back at the palm's measured acceleration (:func:`palm_accelerations`).
    """
    R_bl = data.plan.params.R_bl
    if side in data.contact:
        t, w0 = data.contact[side]
        f0 = w0[:, :3]
        src = contact_wrench_topic(side)
    elif side in data.ft and side in data.joints:
        t, w = data.ft[side]
        tp, Tp = palm_poses(data, side)
        R0p = _sample_rotations(tp, Tp, t)
        a = _sample_linear(tp, palm_accelerations(tp, Tp[:, :3, 3]), t)
        # env-on-tool in the palm frame, the tool's inertia added back (tool_inertia) → palm-on-object in F_0
        f0 = -np.einsum("nij,nj->ni", R0p, w[:, :3] + tool_inertia(R0p, a, data.tool_mass)[:, :3])
        src = wrench_topic(side)
    else:
        return None
    R0l = object_rotation(data, t) @ R_bl
    return t, np.einsum("nji,nj->ni", R0l, f0), src


def contact_torsion(data: RunData, side: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, (n,) t_N N m) torque about the contact normal z_l from the simulator, or None (no ground truth).

    The F/T sensor's torque is about the sensor, not the contact centre, so it does not give t_N.
    """
    if side not in data.contact or data.contact[side][1].shape[1] < 6:
        return None
    t, w0 = data.contact[side]
    z_l = (object_rotation(data, t) @ data.plan.params.R_bl)[:, :, 2]
    return t, np.einsum("ni,ni->n", z_l, w0[:, 3:])


def _savgol_window(n: int, dt: float, span: float = 0.04) -> int:
    w = max(5, int(round(span / dt)) | 1)
    return min(w, n - 1 if n % 2 == 0 else n)


def _uniform_grid(t: np.ndarray) -> tuple[np.ndarray, float, int]:
    """(grid (m,) s, its period s, the Savitzky-Golay window): times t resampled at their median period."""
    dt = float(np.median(np.diff(t)))
    tu = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    return tu, dt, _savgol_window(len(tu), dt)


def palm_accelerations(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(n, 3) m/s² accelerations of measured positions p (n, 3) m at times t (n,) s.

    Savitzky-Golay second derivative (cubic, 40 ms window, zero phase) on a uniform grid at the median
    period, interpolated back to t; zeros for fewer than 5 samples.
    """
    if len(t) < 5:
        return np.zeros_like(p)
    tu, dt, w = _uniform_grid(t)
    if w < 5:
        return np.zeros_like(p)
    a = savgol_filter(_sample_linear(t, p, tu), w, 3, deriv=2, delta=dt, axis=0)
    return _sample_linear(tu, a, t)


# ----------------------------------------------------------------------------- metrics
def object_kinematics(t: np.ndarray, T: np.ndarray) -> dict[str, np.ndarray]:
    """|ṙ|, |r̈|, |ω|, |ω̇| (n,) of measured poses by Savitzky-Golay differentiation (cubic, 40 ms window).

    Poses are resampled to a uniform grid at the median period first; ω comes from the quaternion
    rate, ω = 2·vec(q̇ ⊗ q*) in F_0 (eq 22's ω), ω̇ from differentiating ω the same way.
    """
    tu, dt, w = _uniform_grid(t)
    r = _sample_linear(t, T[:, :3, 3], tu)
    q = continuous_quats(Rotation.from_matrix(_sample_rotations(t, T, tu)).as_quat())  # x y z w
    rd = savgol_filter(r, w, 3, deriv=1, delta=dt, axis=0)
    rdd = savgol_filter(r, w, 3, deriv=2, delta=dt, axis=0)
    qd = savgol_filter(q, w, 3, deriv=1, delta=dt, axis=0)
    # q = (v, s): ω = 2·vec(q̇ ⊗ q*) = 2(s·v̇ − ṡ·v − v̇ × v)
    v, s_, vd, sd = q[:, :3], q[:, 3:], qd[:, :3], qd[:, 3:]
    omega = 2.0 * (s_ * vd - sd * v - np.cross(vd, v))
    omegad = savgol_filter(omega, w, 3, deriv=1, delta=dt, axis=0)
    n = np.linalg.norm
    return {"t": tu, "rd": n(rd, axis=1), "rdd": n(rdd, axis=1), "omega": n(omega, axis=1),
            "omegad": n(omegad, axis=1)}


def accuracy_indexes(f_exp: np.ndarray, f_mod: np.ndarray) -> tuple[float, float]:
    """(ε_max, ε_med) in % of eqs 36-37 from |f_N| samples over the motion period (eq 38's mean)."""
    e_max = (np.max(np.abs(f_exp)) - np.max(np.abs(f_mod))) / np.max(np.abs(f_mod)) * 100.0
    e_med = (np.mean(np.abs(f_exp)) - np.mean(np.abs(f_mod))) / np.mean(np.abs(f_mod)) * 100.0
    return float(e_max), float(e_med)


@dataclass(frozen=True)
class PalmMetrics:
    """One palm's figures: Table 3 over the motion period, friction cone and slip over the grasp window.

    The grasp window runs from s = 0 (the support released, the palms alone hold the box) to the first
    RELEASING or IDLE state after it, or to the end of the record.
    """

    source: str
    fN_max_exp: float  # N
    fN_max_mod: float  # N
    fN_med_exp: float  # N
    fN_med_mod: float  # N
    eps_max: float  # eq 36, %
    eps_med: float  # eq 37, %
    samples: int  # over the motion period [0, t_e] (Table 3)
    friction_max: float  # max |f̂_T|/(μ f̂_N) with the true μ over the grasp window (+inf: contact opened)
    outside_cone: int  # grasp-window samples with that ratio ≥ CONE_LIMIT (sliding, or f̂_N ≤ 0)
    cone_samples: int  # samples in the grasp window
    cone_run_s: float  # s, longest stretch of consecutive samples at or outside the cone
    cone_run_t: float | None  # s, start of that stretch
    coupled_max: float | None = None  # max √((f̂_T/μ)² + (t̂_N/μ_t)²)/f̂_N, true μ, μ_t = (2/3)μR; simulator only
    slip_mm: float | None = None  # max palm-to-object translation since t = 0 (includes the pads' deflection)
    slip_deg: float | None = None  # max palm-to-object rotation since t = 0
    true_slip_mm: float | None = None  # max contact-against-box slip (simulator ground truth), mm
    true_slip_deg: float | None = None  # deg


@dataclass(frozen=True)
class SlipFlag:
    """The controller's own slip flag (AdmittanceState.slip_detected) of one side over the grasp window.

    It rises when the controller's friction ratio, from its F/T sensors and μ, stays above its
    ``slip_ratio`` for ``detect_time``; it is the controller's estimate, not ground truth.
    """

    onsets: int  # transitions into the flag
    flagged_s: float  # s, time during which the flag was set
    first_t: float | None  # s, first onset


@dataclass(frozen=True)
class RunMetrics:
    """The run's rows of Tables 1-3 and the assessments of §5.3 (units in field comments)."""

    motion: str
    fp_mode: str
    plan_source: str
    planned: PlanSummary
    kinematics_source: str  # OBJECT_POSE_TOPIC or "plan"
    rd_max: float  # m/s
    rdd_max: float  # m/s²
    omega_max: float  # rad/s
    omegad_max: float  # rad/s²
    t_e: float  # s, planned motion time
    t_e_achieved: float | None  # s, EXECUTING → HOLDING of the admittance state, when recorded
    fp_meas_med: float | None  # N, mean of ½(|f̂_lN| + |f̂_rN|) over the motion period
    palms: dict[str, PalmMetrics]
    net_force_rms: list[float] | None  # N, rms of Σf̂ − Σf (eq 2a) per F_l axis over the motion period
    qd_ratio_max: dict[str, float]  # max_i |q̇_i| / q̇_max,i per arm, measured
    qd_max: list[float]  # rad/s, the planner's joint-speed limits q̇_max,i (eq 29e)
    mu: float  # the true μ of the plan's parameters, used for the friction cone
    transitions: list[tuple[float, str, str, str]]  # (t s, side, state, reason)
    aborts: int
    slip_flags: dict[str, SlipFlag] | None  # per side; None where the flag was not recorded
    grasp_window: tuple[float, float]  # s, [0, the release or the last sample]
    released: bool  # whether the grasp window ends at a recorded release (RELEASING/IDLE)
    recovered: bool
    switched_at: list[float] = field(default_factory=list)  # s, re-plans spliced into the executed plan there

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def _motion_mask(t: np.ndarray, t_e: float) -> np.ndarray:
    return (t >= 0.0) & (t <= t_e)


def longest_run(t: np.ndarray, hit: np.ndarray) -> tuple[float, float | None]:
    """(duration s, start s) of the longest stretch of consecutive ``hit`` (n,) samples at times t (n,) s.

    Each sample counts for one median sample period; (0, None) when no sample hits.
    """
    if not np.any(hit):
        return 0.0, None
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    edges = np.diff(np.concatenate([[0], hit.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    k = int(np.argmax(t[ends] - t[starts]))
    return float(t[ends[k]] - t[starts[k]] + dt), float(t[starts[k]])


def controller_slip_flags(data: RunData, window: list[float]) -> dict[str, SlipFlag] | None:
    """Onsets and duration of each controller's slip flag inside the grasp window (None: not recorded)."""
    if not data.states or any(st[5] is None for st in data.states):
        return None
    out = {}
    for side in SIDES:
        recs = [(t, bool(flag)) for t, sd, *_, flag in data.states if sd == side and window[0] <= t <= window[1]]
        onsets, flagged, first, prev = 0, 0.0, None, (None, False)
        for t, flag in recs:
            if prev[1]:
                flagged += t - prev[0]
            if flag and not prev[1]:
                onsets += 1
                first = t if first is None else first
            prev = (t, flag)
        out[side] = SlipFlag(onsets, flagged, first)
    return out


def _grasp_window(data: RunData) -> tuple[float, float, bool]:
    """(0, end s, whether the end is a release): to the first RELEASING/IDLE after s = 0, else the last sample."""
    ends = [t for t, _, name, *_ in data.states if t > 0.0 and name in ("RELEASING", "IDLE")]
    if ends:
        return 0.0, min(ends), True
    series = [data.object_pose, *data.joints.values(), *data.contact.values(), *data.ft.values()]
    return 0.0, max((float(x[0][-1]) for x in series if x is not None and len(x[0])), default=0.0), False


POSE_GAP = 0.01  # s, the widest gap between box-pose samples interpolated for palm-to-box motion (5 periods)


def _near_poses(to: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n,) bool: times t inside the box-pose record (times ``to``) and between samples at most POSE_GAP apart.

    Across a gap of the recording (a realtime recorder dropped 200-500 ms) the interpolated chord lags the palms
    and reads as 7-11 mm of motion.
    """
    j = np.clip(np.searchsorted(to, t), 1, len(to) - 1)
    return (t >= to[0]) & (t <= to[-1]) & (to[j] - to[j - 1] <= POSE_GAP)


def _relative(object_pose: tuple[np.ndarray, np.ndarray], t: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(n, 4, 4) poses T (n, 4, 4) at times t in the box frame, the box pose interpolated at t."""
    Tb = np.repeat(np.eye(4)[None], len(t), axis=0)
    Tb[:, :3, :3] = _sample_rotations(object_pose[0], object_pose[1], t)
    Tb[:, :3, 3] = _sample_linear(object_pose[0], object_pose[1][:, :3, 3], t)
    return np.linalg.inv(Tb) @ T


def pad_slip(object_pose: tuple[np.ndarray, np.ndarray], t: np.ndarray,
             T_pad: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, (n, 2) [mm, deg]) true slip of a pad against the box since t = 0, from the recorded pad poses T_pad
    (n, 4, 4) in F_0 at times t (n,) s and the box pose (t, (m, 4, 4)); None with fewer than 2 usable samples.

    The pad's contact face, not the palm: the pad's elastic deflection is not slip (docs/sim.md).
    """
    if len(object_pose[0]) < 2:
        return None
    keep = (t >= 0.0) & _near_poses(object_pose[0], t)
    if np.count_nonzero(keep) < 2:
        return None
    rel = _relative(object_pose, t[keep], T_pad[keep])
    d, a = pose_distance(np.repeat(rel[:1], len(rel), axis=0), rel)
    return t[keep], np.column_stack([d * 1e3, np.degrees(a)])


def _palm_slip(data: RunData, side: str) -> tuple[float | None, float | None]:
    """Max palm-to-object translation (mm) and rotation (deg) since t = 0, from FK and the object pose."""
    if data.object_pose is None or side not in data.joints:
        return None, None
    to = data.object_pose[0]
    if len(to) < 2:
        return None, None
    tp, Tp = palm_poses(data, side)
    keep = (tp >= 0.0) & _near_poses(to, tp)
    if np.count_nonzero(keep) < 2:
        return None, None
    rel = _relative(data.object_pose, tp[keep], Tp[keep])
    d, a = pose_distance(np.repeat(rel[:1], len(rel), axis=0), rel)
    return float(np.max(d) * 1e3), float(np.degrees(np.max(a)))


def compute_metrics(data: RunData) -> RunMetrics:
    """Tables 1-3 figures, friction-cone, slip and net-force assessments of one run."""
    plan = data.plan
    s = plan.samples
    t_e = plan.t_e
    planned = summarize(plan)
    if data.object_pose is not None and np.count_nonzero(_motion_mask(data.object_pose[0], t_e)) >= 7:
        t, T = data.object_pose
        k = object_kinematics(t, T)
        m = _motion_mask(k["t"], t_e)
        kin = {key: float(np.max(k[key][m])) for key in ("rd", "rdd", "omega", "omegad")}
        kin_src = OBJECT_POSE_TOPIC
    else:
        kin = {"rd": planned.rd_max, "rdd": planned.rdd_max, "omega": planned.omega_max, "omegad": planned.omegad_max}
        kin_src = "plan"

    *window, released = _grasp_window(data)
    palms: dict[str, PalmMetrics] = {}
    normals: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    sums: list[tuple[np.ndarray, np.ndarray]] = []
    mu = plan.params.mu  # the true μ, not μ*: what the contact really allows
    w_sliding = sliding_weights(mu)
    w_coupled = friction_model("limit_surface").cone_weights(mu, torsional_mu(mu, plan.params.contact_radius))
    for side in SIDES:
        meas = measured_forces(data, side)
        if meas is None:
            continue
        t, f, src = meas
        m = _motion_mask(t, t_e)
        g = (t >= window[0]) & (t <= window[1])
        if np.count_nonzero(m) < 2 or not np.any(g):  # no grasp to judge (e.g. stopped before s = 0)
            continue
        fm = f[m]
        f_mod = getattr(s, f"f_{side}")
        fN_exp, fN_mod = np.abs(fm[:, 2]), np.abs(f_mod[:, 2])
        e_max, e_med = accuracy_indexes(fN_exp, fN_mod)
        push = (1.0 if side == "left" else -1.0) * f[g, 2]  # the right palm pushes along −z_l (eq 10)
        x = np.column_stack([f[g, :2], np.zeros(len(push))])
        ratio = cone_ratio(x, push, w_sliding)
        hit = ratio >= CONE_LIMIT
        coupled = None
        if (tors := contact_torsion(data, side)) is not None:
            x[:, 2] = tors[1][g]
            coupled = float(np.max(cone_ratio(x, push, w_coupled)))
        slip_mm, slip_deg = _palm_slip(data, side)
        true_mm = true_deg = None
        if side in data.true_slip:
            ts, sl = data.true_slip[side]
            w = (ts >= window[0]) & (ts <= window[1])
            true_mm, true_deg = float(np.max(sl[w, 0])), float(np.max(sl[w, 1]))
        palms[side] = PalmMetrics(
            src, float(fN_exp.max()), float(fN_mod.max()), float(fN_exp.mean()), float(fN_mod.mean()), e_max, e_med,
            int(fm.shape[0]), float(ratio.max()), int(np.count_nonzero(hit)), int(len(ratio)),
            *longest_run(t[g], hit), coupled, slip_mm, slip_deg, true_mm, true_deg)
        normals[side] = (t[m], fN_exp)
        sums.append((t[m], fm))
    net_rms = None
    fp_med = None
    if len(sums) == 2:
        (tl, fl), (tr, fr) = sums
        fr_on_l = _sample_linear(tr, fr, tl)
        model = _sample_linear(s.t, s.f_left + s.f_right, tl)
        net_rms = [float(x) for x in np.sqrt(np.mean((fl + fr_on_l - model) ** 2, axis=0))]
        fp_med = float(np.mean(0.5 * (normals["left"][1] + np.interp(tl, *normals["right"]))))

    qd_ratio = {side: float(np.nanmax(np.abs(qd[_motion_mask(t, t_e)]) / plan.params.qd_max))
                for side, (t, _, qd) in data.joints.items() if np.any(_motion_mask(t, t_e))}
    transitions: list[tuple[float, str, str, str]] = []
    last: dict[str, str] = {}
    for t, side, name, reason, _, _ in data.states:
        if last.get(side) != name:
            transitions.append((t, side, name, reason))
            last[side] = name
    starts = [t for t, _, n, _ in transitions if n == "EXECUTING"]
    ends = [t for t, _, n, _ in transitions if n == "HOLDING"]
    t_ach = (max(ends) - min(starts)) if starts and ends and max(ends) > min(starts) else None
    return RunMetrics(
        motion=plan.motion, fp_mode=plan.fp_mode, plan_source=data.plan_source, planned=planned,
        kinematics_source=kin_src, rd_max=kin["rd"], rdd_max=kin["rdd"], omega_max=kin["omega"],
        omegad_max=kin["omegad"], t_e=t_e, t_e_achieved=t_ach, fp_meas_med=fp_med, palms=palms,
        net_force_rms=net_rms, qd_ratio_max=qd_ratio, qd_max=[float(x) for x in plan.params.qd_max], mu=mu,
        transitions=transitions,
        aborts=sum(1 for _, _, n, _ in transitions if n == "ABORTED"),
        slip_flags=controller_slip_flags(data, window), grasp_window=(window[0], window[1]), released=released,
        recovered=data.recovered, switched_at=list(data.switched_at),
    )
