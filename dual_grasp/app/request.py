"""``dual-grasp request``: ask a running ``planner_node`` for a plan, as ``ros2 service call`` would.

The pip install has no ros2cli, so this is the command-line client of ``/planner/plan_grasp``: it
fills a PlanGrasp request (fields left out keep the node's defaults), waits for the answer and prints
its one-line message; with ``out`` it also writes the plan as plan.json.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path as FsPath

from dual_grasp.errors import ConfigError, DualGraspError


@dataclass(frozen=True)
class PlanRequest:
    """The PlanGrasp fields to send; ``None`` / empty = the node's default."""

    motion: str = ""
    path: FsPath | None = None
    fp_mode: str = ""
    friction_model: str = ""
    start_delay: float | None = None  # s
    intervals: int = 0
    publish: bool = True
    robust: bool = False
    scene_yaml: str = ""  # inline scene (e.g. a new mass estimate); "" = the node's
    replan_at: float = -1.0  # s, >= 0: re-plan from the last published plan at this time


def request_msg(req: PlanRequest) -> object:
    """``req`` as a ``dual_grasp_msgs/srv/PlanGrasp`` request (unset fields as the node's defaults)."""
    from dual_grasp_msgs.srv import PlanGrasp

    return PlanGrasp.Request(
        motion=req.motion, path_yaml=req.path.read_text(encoding="utf-8") if req.path else "",
        fp_mode=req.fp_mode, friction_model=req.friction_model, intervals=req.intervals, publish=req.publish,
        start_delay=-1.0 if req.start_delay is None else req.start_delay, robust=req.robust,
        scene_yaml=req.scene_yaml, replan_at=req.replan_at,
    )  # fmt: skip


def request_plan(req: PlanRequest, timeout: float = 300.0, out: FsPath | None = None) -> str:
    """Send ``req`` to ``/planner/plan_grasp`` and return the planner's one-line answer.

    Raises
    ------
    DualGraspError
        No planner within ``timeout`` s, no answer within it, or the planner's refusal (its message).
    """
    import rclpy
    from dual_grasp_msgs.srv import PlanGrasp
    from rclpy.signals import SignalHandlerOptions

    from dual_grasp.nodes.convert import msg_to_plan
    from dual_grasp.nodes.interfaces import PLAN_SERVICE

    if req.path is not None and not req.path.is_file():
        raise ConfigError("--path", f"{req.path} is not a file")
    if req.start_delay is not None and not req.start_delay >= 0:
        raise ConfigError("--start-delay", f"must be >= 0 s, got {req.start_delay}")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("dual_grasp_request")
        client = node.create_client(PlanGrasp, PLAN_SERVICE)
        t_end = time.monotonic() + timeout
        if not client.wait_for_service(timeout_sec=timeout):
            raise DualGraspError(f"no {PLAN_SERVICE} within {timeout:g} s: is planner_node running, with the same "
                                 "ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE?")
        future = client.call_async(request_msg(req))
        while not future.done():
            if time.monotonic() > t_end:
                raise DualGraspError(f"no answer from {PLAN_SERVICE} within {timeout:g} s (raise --timeout)")
            rclpy.spin_once(node, timeout_sec=0.1)
        resp = future.result()
        if not resp.success:
            raise DualGraspError(f"planner: {resp.message}")
        if out is not None:
            out.parent.mkdir(parents=True, exist_ok=True)
            msg_to_plan(resp.plan).write_json(out)
        return resp.message
    finally:
        rclpy.try_shutdown()
