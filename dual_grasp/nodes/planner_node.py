"""planner_node: the grasp planner as a ROS 2 service (parameters in, messages out).

Service ``/planner/plan_grasp`` (dual_grasp_msgs/srv/PlanGrasp) plans for a shipped motion
or an inline path YAML and answers with the plan; with ``publish`` it also publishes it on
``/dual_grasp/plan`` (transient-local, reliable, depth 1: a controller started later still
gets the last plan), stamped with the time at which s = 0 is to be executed.

Planning runs on a second thread of a MultiThreadedExecutor, so the node keeps answering:
a request that arrives while a plan is being made gets ``success = false, "busy: ..."`` at
once. Planner errors (DualGraspError) become ``success = false`` with their one-line message.

Parameters (read once at start-up; ``config/planner.yaml``):
``scene_file`` ('' = shipped config/scene.yaml), ``fp_mode`` ('variable'),
``friction_model`` ('' = scene default), ``k1``/``k2`` (negative = scene default),
``intervals`` (0 = planner default), ``start_delay`` (s, for requests with a negative one),
``max_iter`` (IPOPT iteration limit).

Requests are bounded so that one cannot exhaust memory or time (docs/robustness.md, row 12):
``path_yaml`` at most ``MAX_PATH_YAML`` bytes, at most ``MAX_CONTROL_POINTS`` control points,
``intervals`` at most ``MAX_INTERVALS``; YAML is read with the safe loader only.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass

import yaml
from builtin_interfaces.msg import Time
from dual_grasp_msgs.msg import GraspPlan
from dual_grasp_msgs.srv import PlanGrasp
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.model.friction import FRICTION_MODELS
from dual_grasp.model.path import Path, motion_path
from dual_grasp.model.plan import FP_MODES
from dual_grasp.model.scene import Scene, load_scene
from dual_grasp.nodes._runner import run_node
from dual_grasp.nodes.convert import plan_to_msg
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_SERVICE, PLAN_TOPIC, SERVICE_QOS
from dual_grasp.planning import Plan, PlanOptions, plan_grasp
from dual_grasp.planning.planner import MAX_INTERVALS

NODE_NAME = "planner_node"
MAX_PATH_YAML = 64 * 1024  # bytes of an inline path YAML
MAX_CONTROL_POINTS = 200  # per path; the shipped paths have 8-12


@dataclass(frozen=True)
class Defaults:
    """The node's parameters, validated: what a request gets for the fields it leaves empty."""

    fp_mode: str
    friction_model: str | None
    k1: float | None
    k2: float | None
    intervals: int | None
    start_delay: float
    max_iter: int


@dataclass(frozen=True)
class Request:
    """A PlanGrasp request resolved against the node defaults."""

    label: str  # motion name or 'path_yaml:<name>', for messages
    path: Path
    fp_mode: str
    options: PlanOptions
    start_delay: float
    publish: bool


class PlannerNode(Node):
    """Serves ``/planner/plan_grasp`` and publishes plans on ``/dual_grasp/plan``."""

    def __init__(self, parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, parameter_overrides=parameter_overrides)
        self.scene: Scene = load_scene(self._param("scene_file", "", "scene YAML file; '' = shipped default") or None)
        self.defaults = self._read_defaults()
        self._busy = threading.Lock()
        self._busy_with = ""
        self._busy_since = 0.0
        self.plan_pub = self.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        self.create_service(PlanGrasp, PLAN_SERVICE, self._on_plan_grasp, qos_profile=SERVICE_QOS,
                            callback_group=ReentrantCallbackGroup())
        self.get_logger().info(
            f"scene {self.scene.source}; defaults fp_mode={self.defaults.fp_mode}, "
            f"friction_model={self.defaults.friction_model or self.scene.friction_model}; serving {PLAN_SERVICE}"
        )

    # ------------------------------------------------------------------ parameters
    def _param(self, name: str, default: float | int | str, description: str) -> float | int | str:
        descriptor = ParameterDescriptor(description=description, read_only=True)
        try:
            return self.declare_parameter(name, default, descriptor).value
        except InvalidParameterTypeException:
            raise ConfigError(name, f"must be of type {type(default).__name__} (e.g. {default!r})") from None

    def _read_defaults(self) -> Defaults:
        fp_mode = str(self._param("fp_mode", "variable", f"default f_p mode: {' | '.join(FP_MODES)}"))
        friction = str(self._param("friction_model", "", f"{' | '.join(FRICTION_MODELS)}; '' = scene default"))
        k1 = float(self._param("k1", -1.0, "weight of f_p in the cost (eq 29a), 1/N; negative = scene default"))
        k2 = float(self._param("k2", -1.0, "weight of u^T u in the cost (eq 29a); negative = scene default"))
        intervals = int(self._param("intervals", 0, "shooting intervals N; 0 = planner default"))
        start_delay = float(self._param("start_delay", 1.0, "s from a request to the execution start"))
        max_iter = int(self._param("max_iter", 1000, "IPOPT iteration limit"))
        if fp_mode not in FP_MODES:
            raise ConfigError("fp_mode", f"must be one of {', '.join(FP_MODES)}, got {fp_mode!r}")
        if friction and friction not in FRICTION_MODELS:
            raise ConfigError("friction_model", f"must be '' or one of {', '.join(FRICTION_MODELS)}, got {friction!r}")
        for name, v in (("k1", k1), ("k2", k2), ("start_delay", start_delay)):
            if not math.isfinite(v):
                raise ConfigError(name, f"must be a finite number, got {v!r}")
        if not 0 <= intervals <= MAX_INTERVALS:
            raise ConfigError("intervals", f"must be >= 0 (0 = planner default), <= {MAX_INTERVALS}; got {intervals}")
        if max_iter < 1:
            raise ConfigError("max_iter", f"the IPOPT iteration limit must be >= 1, got {max_iter}")
        if start_delay < 0:
            raise ConfigError("start_delay", f"must be >= 0 s, got {start_delay}")
        return Defaults(
            fp_mode=fp_mode, friction_model=friction or None, k1=k1 if k1 >= 0 else None,
            k2=k2 if k2 >= 0 else None, intervals=intervals or None, start_delay=start_delay, max_iter=max_iter,
        )  # fmt: skip

    # ------------------------------------------------------------------ service
    def _on_plan_grasp(self, request: PlanGrasp.Request, response: PlanGrasp.Response) -> PlanGrasp.Response:
        if not self._busy.acquire(blocking=False):
            response.success = False
            response.message = (
                f"busy: planning {self._busy_with} since {time.time() - self._busy_since:.1f} s ago; "
                "retry when it has finished"
            )
            return response
        self._busy_with, self._busy_since = request.motion or "path_yaml", time.time()
        try:
            req = self.resolve(request)
            plan = plan_grasp(self.scene, req.path, req.fp_mode, req.options, progress=self.get_logger().info)
            stamp = (self.get_clock().now() + Duration(seconds=req.start_delay)).to_msg()
            response.plan = plan_to_msg(plan, stamp)
            response.success = True
            response.message = self._summary(req, plan, stamp)
            if req.publish:
                self.plan_pub.publish(response.plan)
        except DualGraspError as exc:
            response.success = False
            response.message = str(exc).splitlines()[0]
        except Exception as exc:  # a bug must not take the service down: report it, keep serving
            self.get_logger().error(traceback.format_exc())
            response.success = False
            response.message = f"internal error: {type(exc).__name__}: {exc}".splitlines()[0]
        finally:
            self._busy_with = ""
            self._busy.release()
        if response.success:
            self.get_logger().info(response.message)
        else:  # rclpy ties a severity to each call site: one site per level
            self.get_logger().warning(response.message)
        return response

    def resolve(self, request: PlanGrasp.Request) -> Request:
        """Check a request and fill its empty fields from the node defaults.

        Raises
        ------
        ConfigError
            Naming the request field that is wrong.
        """
        d = self.defaults
        if request.motion.strip():
            path, label = motion_path(request.motion.strip()), request.motion.strip()
        elif request.path_yaml.strip():
            if len(request.path_yaml.encode("utf-8")) > MAX_PATH_YAML:
                raise ConfigError("path_yaml", f"is {len(request.path_yaml.encode('utf-8'))} bytes, more than "
                                  f"{MAX_PATH_YAML}; send a path of at most {MAX_CONTROL_POINTS} control points")
            try:
                doc = yaml.safe_load(request.path_yaml)
            except yaml.YAMLError as exc:
                raise ConfigError("path_yaml", f"not valid YAML ({str(exc).splitlines()[0]})") from None
            path = Path.from_dict(doc, "path_yaml")
            label = f"path_yaml:{path.name}"
            if len(path.position_control_points) > MAX_CONTROL_POINTS:
                raise ConfigError("path_yaml", f"has {len(path.position_control_points)} control points, more than "
                                  f"{MAX_CONTROL_POINTS}; simplify the path")
        else:
            raise ConfigError("motion", "give a shipped motion name, or an inline path YAML in path_yaml")
        for name in ("k1", "k2", "start_delay"):
            if not math.isfinite(getattr(request, name)):
                raise ConfigError(name, f"must be a finite number, got {getattr(request, name)!r}")
        if request.intervals < 0:
            raise ConfigError("intervals", f"must be >= 0 (0 = node default), got {request.intervals}")
        options = PlanOptions(
            friction_model=request.friction_model or d.friction_model,
            k1=request.k1 if request.k1 >= 0 else d.k1,
            k2=request.k2 if request.k2 >= 0 else d.k2,
            intervals=request.intervals or d.intervals, max_iter=d.max_iter,
        )  # fmt: skip
        start_delay = request.start_delay if request.start_delay >= 0 else d.start_delay
        return Request(label, path, request.fp_mode or d.fp_mode, options, start_delay, request.publish)

    def _summary(self, req: Request, plan: Plan, stamp: Time) -> str:
        where = f"; published on {PLAN_TOPIC}" if req.publish else ""
        return (
            f"planned {req.label} ({plan.fp_mode} f_p, {plan.params.friction_model}): t_e = {plan.t_e:.3f} s, "
            f"{len(plan.samples)} samples, {plan.solver.iterations} iterations in {plan.solver.wall_time_s:.2f} s; "
            f"starts at {stamp.sec}.{stamp.nanosec:09d}{where}"
        )


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``planner_node [--ros-args --params-file FILE -p name:=value]``."""
    return run_node(PlannerNode, args, executor=lambda: MultiThreadedExecutor(num_threads=2))
