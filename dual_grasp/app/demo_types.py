"""What ``dual-grasp demo`` runs and what it returns: options, result, the interrupt, the accepted plan."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from dual_grasp.errors import DualGraspError

if TYPE_CHECKING:
    from dual_grasp.model.plan import Plan
    from dual_grasp.sim.render import VideoInfo

STATE_DECIMATION = 5
# s between the plan's stamping and the start of the pre-squeeze: sim time stands still until the
# simulator is built in lockstep; in realtime the wall clock does not (the plan's transfer to three readers
# takes 0.15-2 s here, and a controller refuses a plan that leaves it less than its pre-squeeze)
START_MARGIN = {"lockstep": 0.2, "realtime": 1.5}
VIDEO_FPS = 25.0  # frames per s of sim time (played back at real speed)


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

    @property
    def realtime_factor(self) -> float:
        """Sim seconds per wall second of the execution."""
        return self.sim_time / self.exec_wall if self.exec_wall > 0 else float("nan")


def accept_plan(resp: Any, res: DemoResult) -> tuple[Plan, float]:
    """The planner's PlanGrasp answer as a Plan, written to plan.json, and its execution start (s)."""
    from dual_grasp.nodes.convert import msg_to_plan

    if not resp.success:
        raise DualGraspError(f"planner: {resp.message}")
    plan = msg_to_plan(resp.plan)
    plan.write_json(res.plan_file)
    res.t_e = plan.t_e
    return plan, resp.plan.header.stamp.sec + 1e-9 * resp.plan.header.stamp.nanosec
