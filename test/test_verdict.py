"""The verdict (box held or not) of :func:`dual_grasp.analysis.verdict.judge` on runs synthesised from a plan.

A run that follows its plan exactly is held; each criterion of docs/recording.md "Verdict" is then
broken alone (an abort, true slip, palm-to-box motion, a stretch at the friction cone, the contact
opening) and must turn the verdict, naming its cause.
"""

from __future__ import annotations

import numpy as np
import pytest

from dual_grasp.analysis.run import RunData, compute_metrics, controller_slip_flags, longest_run
from dual_grasp.analysis.verdict import CONE_RUN_S, TRUE_SLIP_MM, judge
from dual_grasp.model.path import motion_path, rot_xyz
from dual_grasp.model.plan import SIDES
from dual_grasp.model.scene import load_scene
from dual_grasp.planning import PlanOptions, plan_grasp

DT = 0.002


@pytest.fixture(scope="module")
def plan():
    return plan_grasp(load_scene(), motion_path("3d1"), "constant", PlanOptions(intervals=16, refine=False))


def _interp(t: np.ndarray, ts: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, ts, x[:, k]) for k in range(x.shape[1])], axis=1)


def run_of(plan, *, cone_from: float | None = None, cone_for: float = 0.0, slip_mm: float = 0.0,
           abort: bool = False, open_from: float | None = None) -> RunData:
    """A run that follows ``plan``: the box on its planned pose, the palms on theirs, the planned forces.

    cone_from / cone_for (s): the left palm's tangential force is raised to the cone with the true μ
    over that stretch; slip_mm: ground-truth contact slip ramping to that value; abort: the left
    controller aborts at t = 1 s; open_from (s): the left contact force is zero from then on.
    """
    s = plan.samples
    t = np.arange(-0.2, plan.t_e + 0.4, DT)
    T = np.repeat(np.eye(4)[None], len(t), axis=0)
    T[:, :3, :3] = rot_xyz(_interp(t, s.t, s.theta))
    T[:, :3, 3] = _interp(t, s.t, s.r)
    R0l = T[:, :3, :3] @ plan.params.R_bl
    data = RunData(plan=plan, plan_source="test", object_pose=(t, T))
    for side in SIDES:
        q = _interp(t, s.t, getattr(s, f"q_{side}"))
        data.joints[side] = (t, q, np.zeros_like(q))
        f_l = _interp(t, s.t, getattr(s, f"f_{side}"))
        if side == "left" and cone_from is not None:
            at = (t >= cone_from) & (t < cone_from + cone_for)
            f_l[at, 0] = plan.params.mu * f_l[at, 2]  # |f_T| = μ f_N: sliding
            f_l[at, 1] = 0.0
        if side == "left" and open_from is not None:
            f_l[t >= open_from] = 0.0
        data.contact[side] = (t, np.einsum("nij,nj->ni", R0l, f_l))
        data.true_slip[side] = (t, np.column_stack([np.clip(t, 0, None) / t[-1] * slip_mm, np.zeros(len(t))]))
        states = [(-0.2, "PRESQUEEZE", ""), (0.0, "EXECUTING", ""), (plan.t_e, "HOLDING", "plan finished")]
        if abort and side == "left":
            states.insert(2, (1.0, "ABORTED", "stale F/T"))
        data.states += [(ts, side, name, reason, 0.0, False) for ts, name, reason in states]
    data.states.sort()
    return data


def test_a_run_that_follows_its_plan_is_held(plan) -> None:
    m = compute_metrics(run_of(plan))
    v = judge(m)
    assert v.held, v
    assert str(v).startswith("box held: yes (")
    assert all(q.outside_cone == 0 and q.cone_run_s == 0.0 for q in m.palms.values())
    assert m.slip_flags is not None and all(f.onsets == 0 for f in m.slip_flags.values())


def test_true_slip_above_the_limit_is_not_held(plan) -> None:
    v = judge(compute_metrics(run_of(plan, slip_mm=2 * TRUE_SLIP_MM)))
    assert not v.held and any("slipped" in r and f"{2 * TRUE_SLIP_MM:.1f} mm" in r for r in v.reasons), v


def test_an_abort_is_not_held(plan) -> None:
    v = judge(compute_metrics(run_of(plan, abort=True)))
    assert not v.held and v.reasons == ["left controller aborted at t = 1.000 s (stale F/T)"], v


@pytest.mark.parametrize("stretch", [0.5 * CONE_RUN_S, 3 * CONE_RUN_S])
def test_only_a_stretch_at_the_cone_longer_than_tolerated_turns_the_verdict(plan, stretch: float) -> None:
    m = compute_metrics(run_of(plan, cone_from=1.0, cone_for=stretch))
    left = m.palms["left"]
    assert left.friction_max == pytest.approx(1.0)
    assert left.outside_cone == pytest.approx(stretch / DT, abs=1)
    assert left.cone_run_s == pytest.approx(stretch, abs=DT)
    assert left.cone_run_t == pytest.approx(1.0, abs=DT)
    v = judge(m)
    if stretch > CONE_RUN_S:
        assert not v.held and any("friction cone" in r and "t = 1.0" in r for r in v.reasons), v
    else:
        assert v.held, v


def test_a_contact_that_opens_after_the_motion_counts_as_outside_the_cone(plan) -> None:
    """The hold is part of the grasp window; f_N = 0 is an infinite friction ratio, not zero."""
    m = compute_metrics(run_of(plan, open_from=plan.t_e + 0.1))
    left = m.palms["left"]
    assert left.friction_max == np.inf and left.outside_cone > 0
    assert left.cone_samples > left.samples  # window beyond the motion period of Table 3
    assert not judge(m).held


def test_slip_flag_counts_onsets_and_time() -> None:
    """AdmittanceState at 500 Hz: the flag raised twice, 0.1 s and 0.05 s, counts 2 onsets and 0.15 s."""
    t = np.arange(0.0, 1.0, DT)
    flag = ((t >= 0.2) & (t < 0.3)) | ((t >= 0.6) & (t < 0.65))
    data = RunData(plan=None, plan_source="test")  # type: ignore[arg-type]
    data.states = [(float(ti), side, "EXECUTING", "", 0.0, bool(f))
                   for side in SIDES for ti, f in zip(t, flag, strict=True)]
    flags = controller_slip_flags(data, [0.0, 1.0])
    assert flags is not None
    assert flags["left"].onsets == 2 and flags["left"].flagged_s == pytest.approx(0.15, abs=1e-9)
    assert flags["left"].first_t == pytest.approx(0.2)
    data.states = [(0.0, "left", "EXECUTING", "", 0.0, None)]  # the closed loop: flag not recorded
    assert controller_slip_flags(data, [0.0, 1.0]) is None


def test_longest_run() -> None:
    t = np.arange(10) * 0.1
    hit = np.array([0, 1, 1, 0, 1, 1, 1, 0, 0, 1], bool)
    assert longest_run(t, hit) == (pytest.approx(0.3), pytest.approx(0.4))
    assert longest_run(t, np.zeros(10, bool)) == (0.0, None)


def test_a_gap_in_the_recorded_box_pose_is_not_palm_to_box_motion(plan) -> None:
    """A realtime recorder can drop the box pose for a few hundred ms while the box moves. The box is not
    interpolated across such a gap (the chord lags the palms, measured on their own joint states): palm-to-box
    motion is judged where the box pose is known, and the run stays held."""
    data = run_of(plan)
    t, T = data.object_pose
    kept = (t < 1.0) | (t > 1.3)
    data.object_pose = (t[kept], T[kept])
    whole = compute_metrics(run_of(plan))
    m = compute_metrics(data)
    for side in SIDES:
        assert m.palms[side].slip_mm == pytest.approx(whole.palms[side].slip_mm, abs=1e-6), side
    assert judge(m).held


def test_a_record_that_ends_before_the_motion_is_not_judged_held(plan) -> None:
    """A realtime recorder starved of CPU fell seconds behind and lost everything after the pre-squeeze: no abort, no
    palm force and no box pose in the grasp window, and the verdict must not say held (the controllers had
    halted). A record cut off right at t_e, as by a recorder stopped at s = 1, is still judged."""
    data = run_of(plan)

    def cut(at: float) -> RunData:
        short = RunData(plan=plan, plan_source="test", object_pose=tuple(x[data.object_pose[0] <= at]
                                                                      for x in data.object_pose))
        for side in SIDES:
            t = data.joints[side][0]
            short.joints[side] = tuple(x[t <= at] for x in data.joints[side])
            short.contact[side] = tuple(x[data.contact[side][0] <= at] for x in data.contact[side])
        short.states = [st for st in data.states if st[0] <= at]
        return short

    v = judge(compute_metrics(cut(-0.09)))
    assert not v.held and any(r.startswith("not judged: the record ends at t = -0.09") for r in v.reasons), v
    assert judge(compute_metrics(cut(plan.t_e - 0.05))).held


def test_a_fail_safe_hold_without_its_stopping_state_is_not_held(plan) -> None:
    """A recorder that lost the 0.3 s STOPPING state still records the HOLDING that ends it, 'halted: ...'."""
    data = run_of(plan)
    data.states = [st for st in data.states if not (st[1] == "left" and st[2] == "HOLDING")]
    data.states.append((2.0, "left", "HOLDING", "halted: left wrench silent for 23.3 ms (limit 20 ms); stopped at "
                        "s = 0.586, squeeze kept", 0.0, False))
    data.states.sort()
    v = judge(compute_metrics(data))
    assert not v.held and v.reasons == [
        "left controller stopped fail-safe at t = 2.000 s (left wrench silent for 23.3 ms (limit 20 ms))"], v


def test_a_stop_on_detected_slip_is_not_held(plan) -> None:
    """A controller that stopped the path on slip it measured: the box at rest between the palms, the motion not done
    (such a run had been judged held)."""
    data = run_of(plan)
    data.states = [st for st in data.states if not (st[1] == "left" and st[2] == "HOLDING")]
    data.states += [(1.5, "left", "STOPPING", "slip: friction ratio 1.01 > 1 for 50 ms", 0.0, False),
                    (1.7, "left", "HOLDING", "stopped at s = 0.31, holding (slip: friction ratio 1.01 > 1 for 50 ms)",
                     0.0, False)]
    data.states.sort()
    v = judge(compute_metrics(data))
    assert not v.held and v.reasons[0] == ("left controller detected slip and stopped the path at t = 1.500 s "
                                           "(slip: friction ratio 1.01 > 1 for 50 ms)"), v


def test_a_plan_that_no_controller_executed_is_not_held(plan) -> None:
    """Both controllers refused a plan that reached them late: the box stayed on its support, nothing moved."""
    data = run_of(plan)
    data.states = [(t, side, "IDLE", "plan refused", 0.0, False) for t in (-1.0, 0.5, 3.0) for side in SIDES]
    v = judge(compute_metrics(data))
    assert not v.held and v.reasons[0].startswith("not judged: no controller executed the plan"), v
