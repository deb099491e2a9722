"""``plan_grasp``: scene + path → a verified, time- and force-optimal :class:`Plan`.

Pipeline: static feasibility → constraint coefficients on an s-grid (IK branch of the
home posture, reachability) → convex jerk-free bound (t_lb, warm start) → the OCP of
eq 29 → exact sampling of the optimal controls at ≤ 4 ms → re-check of every constraint
on that grid with the math core. A plan that violates a constraint by more than the
tolerance is never returned. A robust plan (``PlanOptions.robust``) holds every box of the
scene's uncertainty set (:mod:`dual_grasp.planning.robust`).

A re-plan (``start=``, :func:`start_at`) solves the same OCP on the same path from the running
plan's exact state at a time T instead of rest at s = 0 (node 0 fixed, so s, ṡ, s̈, f_p, ḟ_p,
f̈_p continue without a jump), for a possibly changed scene, warm-started from the rest of the
running plan; it has no bound (t_lb) and its time 0 is the old plan's T.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dual_grasp.errors import ConfigError, PhysicsError, SolverError
from dual_grasp.model import grasp
from dual_grasp.model.friction import FRICTION_MODELS
from dual_grasp.model.path import Path
from dual_grasp.model.plan import FP_MODES, Plan, PlanParams, PlanSamples, RobotFrames, SolverStats
from dual_grasp.model.scene import Scene
from dual_grasp.model.uncertainty import Member, UncertaintySet
from dual_grasp.planning.bound import cold_start, convex_bound, warm_start
from dual_grasp.planning.constraints import (
    SIDES,
    PathCoefficients,
    PathConstraints,
    force_coefficients,
    joint_path,
    member_block,
    path_coefficients,
    path_constraints,
)
from dual_grasp.planning.ocp import OcpGuess, OcpResult, OcpSetup, ReducedOcp
from dual_grasp.planning.robust import (
    MAX_ADDED,
    check_members,
    corner_blocks,
    interior_to_add,
    quasi_static_check,
    require_set,
    robust_record,
)
from dual_grasp.planning.trajectory import JerkProfile, uniform_grid

Progress = Callable[[str], None]
MAX_INTERVALS = 1000  # bounds memory and time of a single request


@dataclass(frozen=True)
class PlanOptions:
    """Planner settings; None means the scene's value.

    Attributes
    ----------
    friction_model : 'paper' | 'limit_surface' (None: scene default).
    k1, k2 : cost weights of eq 29a.
    intervals : shooting intervals N.
    warm_start : start IPOPT from the convex bound (else from the plain cold guess).
    refine : after the uniform-grid optimum, free the interval durations (switching times).
    grid_points : s-grid of the constraint coefficient table and of the bound.
    interior : constraint check points inside each shooting interval (None: enough for about
        150 checks along the motion, at least 2, so coarse grids are checked as densely).
    max_dt : sample period of the plan (s), at most 4 ms.
    tolerance : relative violation allowed by the fine-grid re-check.
    max_iter : IPOPT iteration limit.
    robust : plan for every box of the scene's ``uncertainty:`` set instead of the scene's box alone.
    """

    friction_model: str | None = None
    k1: float | None = None
    k2: float | None = None
    intervals: int | None = None
    warm_start: bool = True
    refine: bool = True
    grid_points: int = 241
    interior: int | None = None
    max_dt: float = 0.004
    tolerance: float = 0.01
    max_iter: int = 1000
    robust: bool = False


DEFAULT_INTERVALS = 40
WARM_SLOWDOWN = 1.25  # the jerk limit makes the optimum this much slower than the bound
REFINE_PASSES = 2  # the second pass re-centres the duration band; a third gained < 0.01 % in trials
REACTION_TIME = 0.3  # s after T in which a re-plan's rows admit the running plan's own values (ReducedOcp.admit)


def _check_request(scene: Scene, path: Path, mode: str, opts: PlanOptions) -> tuple[str, int, float, float]:
    if mode not in FP_MODES:
        raise ConfigError("fp_mode", f"must be one of {', '.join(FP_MODES)}, got {mode!r}")
    model = opts.friction_model or scene.friction_model
    if model not in FRICTION_MODELS:
        raise ConfigError("friction_model", f"must be one of {', '.join(FRICTION_MODELS)}, got {model!r}")
    n = DEFAULT_INTERVALS if opts.intervals is None else opts.intervals
    if not isinstance(n, int) or not 4 <= n <= MAX_INTERVALS:
        raise ConfigError("intervals", f"must be an integer in [4, {MAX_INTERVALS}], got {n!r}")
    if isinstance(opts.max_iter, bool) or not isinstance(opts.max_iter, int) or opts.max_iter < 1:
        raise ConfigError("max_iter", f"the IPOPT iteration limit must be an integer >= 1, got {opts.max_iter!r}")
    k1 = scene.k1 if opts.k1 is None else opts.k1
    k2 = scene.k2 if opts.k2 is None else opts.k2
    for name, v in (("k1", k1), ("k2", k2)):
        if not np.isfinite(v) or v < 0:
            raise ConfigError(name, f"must be a finite number ≥ 0, got {v!r}")
    if not 0 < opts.max_dt <= 0.004:
        raise ConfigError("max_dt", "the plan's sample period must be in (0, 0.004] s")
    # The box rests at both ends of the path (29c-d), in the orientations θ(0) and θ(1).
    rest = path.theta(np.array([0.0, 1.0]))

    def static(m: str) -> float:
        return max(grasp.static_fp_min(scene, m, theta) for theta in rest)

    if opts.robust:  # the set's boxes, not the scene's, must be held: quasi_static_check
        return model, n, k1, k2
    fp_static = static(model)
    if scene.fp_max < fp_static:
        raise PhysicsError(
            f"holding the box at rest needs f_p ≥ {static('limit_surface'):.1f} N with the limit-surface model "
            f"({static('paper'):.1f} N with the paper's; m_b·g/(2μ*) when gravity is tangential) but "
            f"fp_max = {scene.fp_max:g} N: raise limits.fp_max above {fp_static:.1f} N, or lower the mass / raise μ"
        )
    return model, n, k1, k2


@dataclass(frozen=True)
class Problem:
    """Eq 29 for one request, ready to bound and solve (shared by the planner and the benchmark)."""

    scene: Scene
    path: Path
    model: str
    setup: OcpSetup
    coeffs: PathCoefficients
    constraints: PathConstraints
    uncertainty: UncertaintySet | None = None  # the set a robust plan holds


@dataclass(frozen=True)
class Start:
    """Where a re-plan starts: the running plan, the time T on it and its exact state there.

    Attributes
    ----------
    plan : the running plan (its ``extras["profile"]`` is the jerk profile it was sampled from).
    t : T (s) on the running plan, 0 ≤ T < t_e.
    profile : the running plan's jerk profile of [s, f_p].
    x : (3, 2) [σ, σ̇, σ̈] of s and f_p at T, integrated exactly from the profile.
    """

    plan: Plan
    t: float
    profile: JerkProfile
    x: np.ndarray


def profile_record(prof: JerkProfile) -> dict[str, list]:
    """``extras["profile"]`` of a plan: the optimal jerk profile it was sampled from (JSON lists)."""
    return {"durations": prof.durations.tolist(), "x0": prof.x0.tolist(), "u": prof.u.tolist()}


def start_at(plan: Plan, t: float, field: str = "at") -> Start:
    """The state of ``plan`` at time ``t`` (s), to re-plan from it.

    Raises
    ------
    ConfigError
        Naming ``field`` when t is outside [0, t_e), or the plan records no jerk profile.
    """
    rec = plan.extras.get("profile")
    if not isinstance(rec, dict) or not {"durations", "x0", "u"} <= rec.keys():
        raise ConfigError("extras.profile", "the plan records no jerk profile to re-plan from; plan it again "
                          "with this version of dual-grasp")  # fmt: skip
    try:
        prof = JerkProfile(np.asarray(rec["durations"], float), np.asarray(rec["x0"], float).reshape(3, 2),
                           np.asarray(rec["u"], float).reshape(-1, 2))  # fmt: skip
    except (TypeError, ValueError) as exc:
        raise ConfigError("extras.profile", f"not a jerk profile ({exc})") from None
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 <= t < prof.t_e:
        raise ConfigError(field, f"the re-plan time must be in [0, {prof.t_e:.3f}) s (the running plan's t_e), "
                          f"got {t!r}")
    x, _ = prof.sample(np.array([float(t)]))
    return Start(plan, float(t), prof, x[0])


def remaining_grid(start: Start) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The running plan's intervals after T: durations (N',), node states (N'+1, 3, 2), jerks (N', 2).

    The interval that contains T starts at T (a remainder shorter than 1 % of it is merged into
    the next interval); node 0 is the exact state at T.
    """
    prof = start.profile
    ends = np.cumsum(prof.durations)
    k = int(np.searchsorted(ends, start.t, side="right"))  # the interval T lies in
    rest = ends[k] - start.t
    nodes = prof.nodes()
    h, u = np.r_[rest, prof.durations[k + 1 :]], prof.u[k:]
    if rest < 0.01 * prof.durations[k] and h.size > 1:
        h, u = np.r_[rest + h[1], h[2:]], u[1:]
        k += 1
    return h, np.concatenate([start.x[None], nodes[k + 1 :]]), u


def replan_guess(start: Start, setup: OcpSetup) -> OcpGuess:
    """OCP guess: the rest of the running plan after T, exactly, on its own grid (``setup.grid``)."""
    h, x, u = remaining_grid(start)
    mode = setup.fp
    return OcpGuess(t_e=float(np.sum(h)), x=mode.states(tuple(x[:, j, 0] for j in range(3)),
                                                       tuple(x[:, j, 1] for j in range(3))),
                    u=mode.controls(u[:, 0], u[:, 1]), f_p=float(start.x[0, 1]))  # fmt: skip


def _check_start(prob: Problem, start: Start, tol: float) -> None:
    """Refuse a re-plan whose fixed start state already breaks a constraint of the (new) scene.

    Raises
    ------
    ConfigError, PhysicsError
        Naming the condition: another path or f_p mode, or a squeeze at T below what the new
        scene's friction needs there (f_p cannot jump), or outside its bounds.
    """
    old, path, (s0, fp0), (sd0, fpd0), (sdd0, fpdd0) = start.plan, prob.path, *start.x
    if old.path != path.to_dict():
        raise ConfigError("path", f"a re-plan follows the running plan's path {old.motion!r}, not {path.name!r}")
    if prob.setup.mode == "constant" and (fpd0 or fpdd0):
        raise ConfigError("fp_mode", "a constant-f_p re-plan cannot start where the running plan's f_p is changing; "
                          "use fp_mode variable")  # fmt: skip
    where = f"at T = {start.t:.3f} s (s = {s0:.3f}, ṡ = {sd0:.3f} s⁻¹, s̈ = {sdd0:.3f} s⁻², f_p = {fp0:.2f} N)"
    sq = prob.constraints.squeeze
    if not sq.fp_min <= fp0 <= sq.fp_max:
        raise PhysicsError(f"re-plan {where}: the squeeze there is outside the new scene's [{sq.fp_min:g}, "
                           f"{sq.fp_max:g}] N and f_p cannot jump; keep limits.fp_min/fp_max around it")
    fr, table = prob.constraints.friction, prob.coeffs
    here = path_coefficients(prob.scene, path, np.array([s0]), fr.blocks, table)
    need = float(fr.required_fp(here, np.array([sd0]), np.array([sdd0]))[0])
    if need > fp0 * (1 + tol):
        raise PhysicsError(f"re-plan {where}: with the new scene the friction there needs f_p ≥ {need:.2f} N, more "
                           "than the squeeze, which cannot jump; re-plan earlier or with a smaller change")
    if prob.setup.mode == "constant":  # f_p cannot rise at all: even at rest the box must be held
        # at rest (ṡ = s̈ = 0) this closed form equals grasp.static_fp_min (to 1e-10 N) without its root search
        zero = np.zeros(table.s.size)
        rest = float(np.max(np.r_[fr.required_fp(here, zero[:1], zero[:1]),
                                  fr.required_fp(table, zero, zero)[table.s > s0]]))  # fmt: skip
        if rest > fp0 * (1 + tol):
            raise PhysicsError(f"re-plan {where}: holding the new scene's box at rest on the rest of the path needs "
                               f"f_p ≥ {rest:.2f} N, more than the constant squeeze; re-plan in variable f_p mode")


def _interior(opts: PlanOptions, n: int) -> int:
    return opts.interior if opts.interior is not None else max(2, round(150 / n))


def prepare(scene: Scene, path: Path, mode: str, opts: PlanOptions, start: Start | None = None) -> Problem:
    """Validate a request and tabulate its constraint coefficients (IK, reachability).

    With ``start`` the problem starts at the running plan's state (:func:`start_at`) on the running
    plan's remaining intervals (:func:`remaining_grid`), whose switching times it keeps in shape,
    checked at as many points per interval as the running plan was: after the first interval the
    check points are the running plan's, so its remainder is a feasible guess.
    """
    grid = None
    if start is not None:
        if opts.intervals is not None:
            raise ConfigError("intervals", "a re-plan keeps the running plan's remaining intervals; leave it unset")
        grid = remaining_grid(start)[0]
        if grid.size < 4:
            raise ConfigError("at", f"only {grid.size} of the running plan's intervals remain after "
                              f"T = {start.t:.3f} s (at least 4 are needed); re-plan earlier")  # fmt: skip
        opts = dataclasses.replace(opts, intervals=grid.size)
    model, n, k1, k2 = _check_request(scene, path, mode, opts)
    interior = _interior(opts, n if start is None else start.profile.u.shape[0])
    setup = OcpSetup(mode=mode, intervals=n, k1=k1, k2=k2, interior=interior, max_iter=opts.max_iter,
                     start=None if start is None else start.x, grid=grid)  # fmt: skip
    s = np.linspace(0.0, 1.0, opts.grid_points)
    if opts.robust:
        u = require_set(scene)
        blocks = corner_blocks(scene)
        coeffs = path_coefficients(scene, path, s, blocks)
        constraints = path_constraints(scene, model, coeffs, blocks, check_members(u))
        quasi_static_check(scene, path, model, coeffs, constraints.friction)
        prob = Problem(scene, path, model, setup, coeffs, constraints, u)
    else:
        coeffs = path_coefficients(scene, path, s)
        prob = Problem(scene, path, model, setup, coeffs, path_constraints(scene, model, coeffs))
    if start is not None:
        _check_start(prob, start, opts.tolerance)
    return prob


def with_member(prob: Problem, member: Member) -> Problem:
    """``prob`` with one more box of its set imposed (a channel block)."""
    fr = prob.constraints.friction
    blocks = (*fr.blocks, member_block(prob.scene, member))
    fb, fa, fc, ff = force_coefficients(prob.scene, prob.path, prob.coeffs.s, blocks)
    coeffs = dataclasses.replace(prob.coeffs, fb=fb, fa=fa, fc=fc, ff=ff)
    constraints = path_constraints(prob.scene, prob.model, coeffs, blocks, fr.members)
    return dataclasses.replace(prob, coeffs=coeffs, constraints=constraints)


def plan_grasp(
    scene: Scene,
    path: Path,
    mode: str = "variable",
    options: PlanOptions | None = None,
    progress: Progress | None = None,
    start: Start | None = None,
) -> Plan:
    """Plan s(t) and f_p(t) together (paper §3.3) and verify the result.

    Parameters
    ----------
    scene : the grasp scene (box, palms, robots, limits, weights).
    path : the object path r(s), θ(s).
    mode : 'constant' or 'variable' f_p.
    options : planner settings (:class:`PlanOptions`).
    progress : called with one-line progress messages.
    start : re-plan from this state of a running plan (:func:`start_at`): the plan's time 0 is
        the running plan's T, it ends at the path's end; None = a fresh plan from rest at s = 0.

    Raises
    ------
    ConfigError, PhysicsError, ReachabilityError, SolverError
        With a one-line message saying what to change.
    """
    opts = options or PlanOptions()
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    prob = prepare(scene, path, mode, opts, start)
    t_coeffs = time.perf_counter() - t0
    for _ in range(MAX_ADDED if opts.robust else 0):
        plan, member = _solve(prob, opts, say, start, t0, t_coeffs, search=True)
        if member is None:
            return plan
        say(f"the box {member.to_dict()} of the set is held worse than every imposed one; imposing it too")
        prob = with_member(prob, member)
    return _solve(prob, opts, say, start, t0, t_coeffs)[0]


def _solve(prob: Problem, opts: PlanOptions, say: Progress, start: Start | None, t0: float, t_coeffs: float,
           search: bool = False) -> tuple[Plan, None] | tuple[None, Member]:  # fmt: skip
    """Bound, solve and verify one prepared problem (the body of :func:`plan_grasp`, started at ``t0``,
    ``t_coeffs`` s of it spent on the coefficients).

    With ``search`` (robust plans), the optimum is first checked on every re-checked member of the
    set; a member held worse than the imposed ones is returned instead of a plan (to be imposed).
    """
    clock = [time.perf_counter()]

    def lap() -> float:
        clock.append(time.perf_counter())
        return clock[-1] - clock[-2]

    setup, coeffs, constraints, model, path = prob.setup, prob.coeffs, prob.constraints, prob.model, prob.path
    mode, n = setup.mode, setup.intervals
    held = (f"; robust: {len(constraints.friction.blocks)} boxes of the set imposed, "
            f"{len(constraints.friction.members)} re-checked" if prob.uncertainty else "")
    say(f"{path.name}: {mode} f_p, {model} friction, N = {n}; constraint coefficients tabulated at "
        f"{coeffs.s.size} values of s{held}")
    t_lb = None
    if start is not None:
        say(f"re-planning from T = {start.t:.3f} s of the running plan (s = {start.x[0, 0]:.4f}), warm-started "
            "from its remaining motion")
        guess = replan_guess(start, setup) if opts.warm_start else cold_start(setup, constraints.squeeze)
    else:
        bound = convex_bound(coeffs, constraints)
        t_lb = bound.t_lb
        say(f"jerk-free lower bound t_lb = {bound.t_lb:.3f} s ({bound.status}, {bound.wall_time_s:.2f} s)")
        if opts.warm_start:
            guess = warm_start(bound, coeffs, constraints, setup, WARM_SLOWDOWN)
        else:
            guess = cold_start(setup, constraints.squeeze)
    t_bound = lap()
    ocp = ReducedOcp(coeffs, constraints, setup, s_nodes=guess.x[:, 0])
    if start is not None and opts.warm_start:
        ocp.admit(guess, REACTION_TIME)
    say(f"OCP built in {ocp.build_time_s:.2f} s ({int(ocp.joints.sum())} of {ocp.joints.size} joint-speed rows "
        "can bind); solving with IPOPT ...")
    # A re-plan's grid already has the running plan's refined switching times: one stage.
    candidates = solve_ocp(ocp, guess, REFINE_PASSES if opts.refine and start is None else 0, say)
    t_solve = lap()
    res = candidates[0]
    if not res.success and start is not None:
        fp0 = start.x[0, 1]
        why = (f"the constant squeeze f_p = {fp0:.2f} N cannot hold the new box" if mode == "constant" else
               f"the squeeze cannot rise fast enough (|f⃛_p| ≤ {constraints.jerk.u_max[1]:g} N s⁻³ from f_p = "
               f"{fp0:.2f} N) for the friction")  # fmt: skip
        raise SolverError(
            res.status,
            f"no motion from the state at T = {start.t:.3f} s of the running plan meets the new scene's constraints "
            f"(IPOPT, {res.iterations} iterations): {why} while the motion in progress slows down; re-plan earlier "
            "or with a smaller change",
        )
    if not res.success:
        raise SolverError(
            res.status,
            f"IPOPT did not converge after {res.iterations} iterations on {path.name} ({mode}); "
            "try more --intervals, a larger --k2, a larger limits.fp_max, or a shorter/slower path",
        )
    best = None
    if search:
        best = sample_plan(prob, candidates[-1], setup, t_lb, opts.max_dt, ocp.build_time_s)
        member = interior_to_add(constraints.friction, best.samples)
        if member is not None:
            return None, member
    plan = verified_plan(prob, candidates, t_lb, opts, ocp.build_time_s, say, best)
    plan.extras["timing"] = {
        "coefficients_s": t_coeffs, "bound_s": t_bound, "build_s": ocp.build_time_s,
        "ipopt_s": t_solve - ocp.build_time_s, "sampling_s": lap(), "total_s": clock[-1] - t0,
        "stages": [{"stage": what, "iterations": its, "wall_s": wall, "objective": obj}
                   for what, its, wall, obj in candidates[-1].stages],
    }  # fmt: skip
    if start is not None:
        old = start.plan
        plan.extras["replanned_from"] = {"motion": old.motion, "at": start.t, "t_e": old.t_e,
                                         "objective": old.objective, "mass": old.params.mass,
                                         "state": start.x.tolist()}  # fmt: skip
    worst = max(plan.extras["recheck"].values())
    say(f"plan verified on {len(plan.samples)} samples (worst constraint ratio {worst:.4f}) "
        f"in {plan.extras['timing']['total_s']:.2f} s")  # fmt: skip
    return plan, None


def solve_ocp(ocp: ReducedOcp, guess: OcpGuess, passes: int, say: Progress) -> list[OcpResult]:
    """Uniform-grid solve, then up to ``passes`` free-switching-time refinements.

    Each pass starts from the previous optimum, which is feasible for it, and is kept only if
    it lowers the objective. A stage whose optimum violates a joint-speed row the screening left
    out, or has a palm pulling without the push rows, is re-run with those rows added, before
    anything builds on it. Returns the candidates in the order found (the last is the best);
    every one carries the iterations and wall time of all stages run, rebuilds included.
    """
    runs: list[OcpResult] = []
    rebuild = 0.0

    def screened(stage: Callable[[ReducedOcp], OcpResult]) -> OcpResult:
        nonlocal ocp, rebuild
        while True:
            res = stage(ocp)
            runs.append(res)
            grown = ocp.missing_joints(res) if res.success else None
            pulls = res.success and ocp.pulls(res)
            if grown is None and not pulls:
                return res
            need = [f"{int(grown.sum() - ocp.joints.sum())} screened-out joint-speed rows"] if grown is not None else []
            say(f"the optimum needs {' and '.join(need + ['the push rows'] * pulls)}; re-solving")
            t0 = time.perf_counter()
            ocp = ocp.with_rows(grown, True if pulls else None)
            rebuild += time.perf_counter() - t0

    uniform = screened(lambda o: o.solve(guess, say))
    found = [uniform]
    for _ in range(passes if uniform.success else 0):
        nxt = screened(lambda o: o.refine(found[-1], uniform, say))
        if not (nxt.success and nxt.objective < found[-1].objective - 1e-9):
            break
        found.append(nxt)
    its, wall = sum(r.iterations for r in runs), sum(r.wall_time_s for r in runs) + rebuild
    stages = tuple(st for r in runs for st in r.stages)
    return [dataclasses.replace(r, iterations=its, wall_time_s=wall, stages=stages) for r in found]


def verified_plan(prob: Problem, candidates: list[OcpResult], t_lb: float | None, opts: PlanOptions,
                  build_time_s: float, say: Progress, best: Plan | None = None) -> Plan:  # fmt: skip
    """The best candidate whose sampled plan passes the fine-grid re-check (``best``: the last candidate's
    sampled plan, when the caller has made it already).

    Best objective first. A refinement may stretch intervals until the fine grid sees a
    violation between the OCP's check points; such a candidate is dropped for the previous
    accepted one (the grid before that refinement pass), which is then re-checked in turn.

    Raises
    ------
    SolverError
        When no candidate passes ("recheck" status).
    """
    for i in range(len(candidates) - 1, -1, -1):
        last = i == len(candidates) - 1
        plan = best if last and best is not None else sample_plan(prob, candidates[i], prob.setup, t_lb, opts.max_dt,
                                                                   build_time_s)
        ratios = plan.extras["recheck"]
        worst = max(ratios.values())
        if worst <= 1.0 + opts.tolerance:
            return plan
        name = max(ratios, key=ratios.get)
        if i:
            previous = "the uniform grid" if i == 1 else f"refinement pass {i - 1}"
            say(f"refinement pass {i} failed the fine-grid re-check: its plan exceeds '{name}' by "
                f"{100 * (worst - 1):.1f} % between the OCP's check points (> {100 * opts.tolerance:g} % on the "
                f"{1e3 * opts.max_dt:g} ms grid); using the previous accepted grid ({previous}) instead")
    raise SolverError(
        "recheck",
        f"the sampled plan violates '{name}' by {100 * (worst - 1):.1f} % (> {100 * opts.tolerance:.0f} %); "
        "try more --intervals",
    )


def sample_plan(prob: Problem, res: OcpResult, setup: OcpSetup, t_lb: float | None, max_dt: float,
                build_time_s: float) -> Plan:  # fmt: skip
    """Integrate the optimal controls exactly on a ≤ max_dt grid and evaluate everything there.

    Every sample is computed with the math core from the sampled motion (not the OCP's
    interpolated coefficients), and every constraint's worst ratio on that grid is stored in
    ``extras["recheck"]``, the jerk profile in ``extras["profile"]`` (what a re-plan starts
    from). ``setup`` is the problem ``res`` solved (its N, k1, k2); ``t_lb`` None: no bound.
    """
    scene, path, mode, model = prob.scene, prob.path, setup.mode, prob.model
    prof = res.profile
    t = uniform_grid(prof.t_e, max_dt)
    x, u = prof.sample(t)
    s = np.clip(x[:, 0, 0], 0.0, 1.0)
    sd, sdd, sddd = x[:, 1, 0], x[:, 2, 0], u[:, 0]
    f_p, fpd, fpdd = x[:, 0, 1], x[:, 1, 1], x[:, 2, 1]
    motion = path.motion(s, sd, sdd, sddd)
    forces = grasp.contact_forces(scene, motion, f_p)
    q, dq = joint_path(scene, path, s, prob.coeffs)  # on the table's IK branch
    qd = dq * sd[:, None]  # q̇ = q'(s)·ṡ (eq 30b-c)
    samples = PlanSamples(
        t=t, s=s, sd=sd, sdd=sdd, sddd=sddd, f_p=f_p, fpd=fpd, fpdd=fpdd,
        r=motion.r, rd=motion.rd, rdd=motion.rdd, theta=motion.theta, omega=motion.omega, omegad=motion.omegad,
        q_left=q[:, :6], q_right=q[:, 6:], qd_left=qd[:, :6], qd_right=qd[:, 6:],
        f_left=forces.f_left, f_right=forces.f_right, t_left_N=forces.t_left_N, t_right_N=forces.t_right_N,
    )  # fmt: skip
    recheck = prob.constraints.recheck(samples, u)
    params = PlanParams(
        mass=scene.mass, inertia=scene.inertia, mu=scene.mu, mu_star=scene.mu_star,
        contact_radius=scene.contact_radius, width=scene.width, e_x=scene.e_x, e_y=scene.e_y, R_bl=scene.R_bl,
        fp_min=scene.fp_min, fp_max=scene.fp_max, qd_max=scene.qd_max, u_max=scene.u_max,
        k1=setup.k1, k2=setup.k2, g=scene.g, friction_model=model,
    )  # fmt: skip
    return Plan(
        motion=path.name,
        fp_mode=mode,
        t_e=prof.t_e,
        objective=res.objective,
        solver=SolverStats(
            name="ipopt", status=res.status, success=res.success, iterations=res.iterations,
            wall_time_s=res.wall_time_s, intervals=setup.intervals, build_time_s=build_time_s, t_lb=t_lb,
        ),
        params=params,
        robots={side: RobotFrames(base=scene.robot(side).base, tool=scene.robot(side).tool) for side in SIDES},
        path=path.to_dict(),
        samples=samples,
        extras={"recheck": recheck, "profile": profile_record(prof),
                **({} if t_lb is None else {"t_lb": t_lb, "t_e_over_t_lb": prof.t_e / t_lb}),
                **robust_extras(prob, samples)},
    )


def robust_extras(prob: Problem, samples: PlanSamples) -> dict:
    """plan.json's record of a robust plan: ``robust``, the set and what its re-check found (else nothing)."""
    if prob.uncertainty is None:
        return {}
    return {"robust": True, "uncertainty": prob.uncertainty.to_dict(),
            "robust_check": robust_record(prob.uncertainty, prob.constraints.friction, samples)}  # fmt: skip
