"""What ``dual-grasp demo`` runs and what it returns: options, result, the interrupt, the accepted plan."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from dual_grasp.errors import DualGraspError

if TYPE_CHECKING:
    from dual_grasp.app.request import PlanRequest
    from dual_grasp.model.plan import Plan
    from dual_grasp.sim.render import VideoInfo
    from dual_grasp.sim.simulator import MassChange

STATE_DECIMATION = 5
# s between the plan's stamping and the start of the pre-squeeze: sim time stands still until the
# simulator is built in lockstep; in realtime the wall clock does not, and a controller refuses a plan that
# leaves it less than its pre-squeeze. The 624 KB plan reached 7 of 36 readers here 0.3-2.5 s after it was
# published (both controllers of one run 1.55 s late: the run did nothing): a fragment lost on the way waits
# for the writer's next heartbeat, every 3 s by Fast DDS's default
START_MARGIN = {"lockstep": 0.2, "realtime": 3.5}
VIDEO_FPS = 25.0  # frames per s of sim time (played back at real speed)
# s from a mass change to the stamp of the re-plan it asks for: the plan must reach the controllers before it. In
# one process the solve stalls the sim clock (it runs on the executor's thread; in realtime the sim steps late
# meanwhile but counts its time), so the margin covers the transfer to the controllers only; across processes the
# sim runs on during the solve (0.15-0.4 s here, more on a loaded machine) and the transfer to three readers
REPLAN_REACTION = {"lockstep": 0.2, "realtime": 0.5, "processes": 1.5}


class DemoInterrupted(DualGraspError):
    """The run was stopped by SIGINT/SIGTERM; the recording is finalised."""


@dataclass(frozen=True)
class DemoOptions:
    """What ``dual-grasp demo`` runs (see the module doc)."""

    out: FsPath
    motion: str | None = "6d1"
    path: FsPath | None = None
    scene: FsPath | None = None
    fp_mode: str = "variable"
    realtime: bool = False
    processes: bool = False
    hold: float = 0.5  # s after s = 1
    intervals: int = 0  # 0 = planner default
    fidelity: str = "ur10e"  # the fake hardware's profile: "ur10e" | "ideal"
    seed: int = 0  # the profile's random draws
    faults: tuple[str, ...] = ()  # KIND:SIDE[@T][+DURATION] strings (docs/fidelity.md)
    video: bool = False  # also render run.mp4 (in one process only)
    robust: bool = False  # plan for every box of the scene's uncertainty: section
    mass_change: str = ""  # FACTOR@T: the simulated box's mass x FACTOR at T s after s = 0, then a re-plan


@dataclass
class DemoResult:
    """Files and figures of one run (times in s)."""

    out: FsPath
    plan_file: FsPath
    bag: FsPath
    report: FsPath | None = None
    plots: list[FsPath] = field(default_factory=list)
    metrics: object | None = None  # dual_grasp.analysis.run.RunMetrics
    t_e: float = 0.0
    sim_time: float = 0.0  # executed sim time (pre-squeeze, execution, hold)
    exec_wall: float = 0.0  # wall time of that
    plan_wall: float = 0.0
    total_wall: float = 0.0
    published: dict[str, int] = field(default_factory=dict)  # in-process only
    recorded: dict[str, int] = field(default_factory=dict)
    video: VideoInfo | None = None
    fidelity: str = "ur10e"  # what ran (DemoOptions'), for the summary
    seed: int = 0
    faults: tuple[str, ...] = ()
    replan: str = ""  # one line: the re-plan's solve time and the switch (with --mass-change)

    @property
    def realtime_factor(self) -> float:
        """Sim seconds per wall second of the execution."""
        return self.sim_time / self.exec_wall if self.exec_wall > 0 else float("nan")


def accept_plan(resp: Any, res: DemoResult) -> tuple[Plan, float]:
    """The planner's PlanGrasp answer as a Plan, written to plan.json, and its execution start (s)."""
    from dual_grasp.nodes.convert import msg_to_plan, seconds

    if not resp.success:
        raise DualGraspError(f"planner: {resp.message}")
    plan = msg_to_plan(resp.plan)
    plan.write_json(res.plan_file)
    res.t_e = plan.t_e
    return plan, seconds(resp.plan.header.stamp)


def replan_end(answer: Any, hold: float) -> float:
    """s, when a run whose re-plan was answered ``answer`` (a done PlanGrasp future) ends: the re-plan's stamp +
    its t_e + ``hold``; -inf when the planner refused it."""
    from dual_grasp.nodes.convert import seconds

    resp = answer.result()
    if not resp.success:
        return -math.inf
    return seconds(resp.plan.header.stamp) + resp.plan.t_e + hold


def replan_line(replan: tuple[MassChange, PlanRequest], asked: list, switched: dict[str, list[float]], t_start: float,
                res: DemoResult, refused: dict[str, list[str]] | None = None) -> str:
    """One line: the mass change, the re-plan's solve time and whether (and when) each controller switched.

    ``asked``: [(future of the PlanGrasp call, sim time of the request)] once requested; ``switched``: per side the
    stamps (s, the run's clock) of the re-plans its controller switched to; ``refused``: per side why it refused
    (None: not known here, see the controllers' logs). The re-plan is written to replan.json."""
    from dual_grasp.nodes.convert import msg_to_plan

    change, req = replan
    head = f"re-plan: box mass x{change.factor:g} at t = {change.t:g} s"
    if not asked:
        return f"{head}; the run ended before it, no re-plan requested"
    future, stamp = asked[0]
    if not future.done():
        return f"{head}; re-plan requested at t = {stamp - t_start:.3f} s, no answer before the run ended"
    resp = future.result()
    if not resp.success:
        return f"{head}; re-plan refused by the planner: {resp.message}"
    new = msg_to_plan(resp.plan)
    new.write_json(res.out / "replan.json")
    sides = []
    for side, stamps in switched.items():
        why = "see its log" if refused is None else "; ".join(refused.get(side, [])) or "not offered"
        sides.append(f"{side} at t = {stamps[0] - t_start:.3f} s" if stamps else f"{side} NOT ({why})")
    return (f"{head}; re-plan from t = {req.replan_at:.3f} s solved in {new.solver.wall_time_s:.2f} s "
            f"({new.extras['timing']['total_s']:.2f} s with its checks), requested at t = {stamp - t_start:.3f} s; "
            f"switched: {', '.join(sides)}")
