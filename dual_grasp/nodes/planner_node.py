"""planner_node: the grasp planner as a ROS 2 service (parameters in, messages out).

Service ``/planner/plan_grasp`` (dual_grasp_msgs/srv/PlanGrasp) plans for a shipped motion
or an inline path YAML and answers with the plan; with ``publish`` it also publishes it on
``/dual_grasp/plan`` (transient-local, reliable, depth 1: a controller started later still
gets the last plan), stamped with the time at which s = 0 is to be executed.

A request may carry its own scene (``scene_yaml``: inline scene YAML, e.g. a new mass estimate)
and may re-plan (``replan_at`` ≥ 0): the new plan starts at the state of the node's last
published plan at that time (same path, f_p mode, friction model and weights unless the request
sets them), is stamped with that plan's stamp + ``replan_at`` (``start_delay`` is ignored) and
ends at the path's end (``plan_grasp(..., start=...)``).

Planning runs on a second thread of a MultiThreadedExecutor, so the node keeps answering:
a request that arrives while a plan is being made gets ``success = false, "busy: ..."`` at
once. Planner errors (DualGraspError) become ``success = false`` with their one-line message.

Parameters (read once at start-up; ``config/planner.yaml``):
``scene_file`` ('' = shipped config/scene.yaml), ``fp_mode`` ('variable'),
``friction_model`` ('' = scene default), ``k1``/``k2`` (negative = scene default),
``intervals`` (0 = planner default), ``start_delay`` (s, for requests that leave it unset, i.e. negative;
3.5), ``gains_file`` (the controllers' gains, '' = shipped), ``max_iter`` (IPOPT iteration limit); see
:data:`PARAMS`. A start delay shorter than the controllers' ``presqueeze_time`` is refused (the node's
at start-up, a request's with ``success = false``): the controllers would squeeze to f_p(0) in a jump.

Requests are bounded so that one cannot exhaust memory or time (docs/robustness.md, row 12):
``path_yaml`` and ``scene_yaml`` at most ``MAX_PATH_YAML`` bytes each, at most ``MAX_CONTROL_POINTS`` control points,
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
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time as RclTime

from dual_grasp.control.gains import load_gains
from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.model.friction import FRICTION_MODELS
from dual_grasp.model.path import Path, motion_path
from dual_grasp.model.plan import FP_MODES
from dual_grasp.model.scene import Scene, load_scene, scene_from_dict
from dual_grasp.nodes._runner import run_node
from dual_grasp.nodes.convert import plan_to_msg
from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_SERVICE, PLAN_TOPIC, SERVICE_QOS
from dual_grasp.nodes.params import NodeParam, declare
from dual_grasp.planning import Plan, PlanOptions, plan_grasp
from dual_grasp.planning.planner import MAX_INTERVALS, Start, start_at

NODE_NAME = "planner_node"
MAX_PATH_YAML = 64 * 1024  # bytes of an inline path YAML
MAX_CONTROL_POINTS = 200  # per path; the shipped paths have 8-12
PARAMS = (
    NodeParam("scene_file", "", "scene YAML file; '' = the shipped config/scene.yaml"),
    NodeParam("gains_file", "", "the controllers' gains YAML, for their pre-squeeze time; '' = shipped"),
    NodeParam("fp_mode", "variable", "default f_p mode", choices=FP_MODES),
    NodeParam("friction_model", "", "default friction model; '' = the scene's", choices=("", *FRICTION_MODELS)),
    NodeParam("k1", -1.0, "weight of f_p in the cost (eq 29a); negative = the scene's", "1/N"),
    NodeParam("k2", -1.0, "weight of the jerk in the cost (eq 29a); negative = the scene's"),
    NodeParam("intervals", 0, "shooting intervals N; 0 = the planner's default", low=0, high=MAX_INTERVALS),
    NodeParam("start_delay", 3.5, "from a request to the execution start (s = 0), for requests that leave it "
              "unset; at least the controllers' pre-squeeze", "s", low=0.0, high=3600.0),
    NodeParam("max_iter", 1000, "IPOPT iteration limit", low=1, high=100000),
)


@dataclass(frozen=True)
class Defaults:
    """The node's parameters, validated: what a request gets for the fields it leaves empty."""

    fp_mode: str
    friction_model: str | None
    k1: float | None
    k2: float | None
    intervals: int | None
    start_delay: float
    presqueeze_time: float  # s, the controllers' pre-squeeze: no plan may start sooner
    max_iter: int


@dataclass(frozen=True)
class Request:
    """A PlanGrasp request resolved against the node defaults (and, for a re-plan, the last plan)."""

    label: str  # motion name or 'path_yaml:<name>', for messages
    path: Path
    fp_mode: str
    options: PlanOptions
    start_delay: float
    publish: bool
    scene: Scene
    start: Start | None = None  # re-plan from this state of the last published plan
    stamp: Time | None = None  # a re-plan's stamp: the last plan's + replan_at


def inline_yaml(field: str, text: str, smaller: str) -> object:
    """A request's inline YAML, read with the safe loader after a size check.

    Raises
    ------
    ConfigError
        Naming ``field`` when the text exceeds ``MAX_PATH_YAML`` bytes (``smaller`` says what to send
        instead) or is not YAML.
    """
    size = len(text.encode("utf-8"))
    if size > MAX_PATH_YAML:
        raise ConfigError(field, f"is {size} bytes, more than {MAX_PATH_YAML}; {smaller}")
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(field, f"not valid YAML ({str(exc).splitlines()[0]})") from None


class PlannerNode(Node):
    """Serves ``/planner/plan_grasp`` and publishes plans on ``/dual_grasp/plan``."""

    NODE_NAME = NODE_NAME

    def __init__(self, parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__(NODE_NAME, parameter_overrides=parameter_overrides)
        self.defaults = self._read_defaults()
        self.scene: Scene = load_scene(str(self.get_parameter("scene_file").value) or None)
        self._busy = threading.Lock()
        self._busy_with = ""
        self._busy_since = 0.0
        self._last: tuple[Plan, Time] | None = None  # the last published plan and its stamp
        self.plan_pub = self.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
        self.create_service(PlanGrasp, PLAN_SERVICE, self._on_plan_grasp, qos_profile=SERVICE_QOS,
                            callback_group=ReentrantCallbackGroup())
        self.get_logger().info(
            f"scene {self.scene.source}; defaults fp_mode={self.defaults.fp_mode}, "
            f"friction_model={self.defaults.friction_model or self.scene.friction_model}; serving {PLAN_SERVICE}"
        )

    # ------------------------------------------------------------------ parameters
    def _read_defaults(self) -> Defaults:
        v = declare(self, PARAMS)
        presqueeze = load_gains(str(v["gains_file"]) or None).presqueeze_time
        start_delay = float(v["start_delay"])
        if start_delay < presqueeze:
            raise ConfigError("start_delay", f"{start_delay:g} s leaves less than the controllers' {presqueeze:g} s "
                                             f"pre-squeeze (presqueeze_time of the gains); use >= {presqueeze:g} s")
        k1, k2, intervals = float(v["k1"]), float(v["k2"]), int(v["intervals"])
        return Defaults(
            fp_mode=str(v["fp_mode"]), friction_model=str(v["friction_model"]) or None, k1=k1 if k1 >= 0 else None,
            k2=k2 if k2 >= 0 else None, intervals=intervals or None, start_delay=start_delay,
            presqueeze_time=presqueeze, max_iter=int(v["max_iter"]),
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
            plan = plan_grasp(req.scene, req.path, req.fp_mode, req.options, progress=self.get_logger().info,
                              start=req.start)  # fmt: skip
            stamp = req.stamp or (self.get_clock().now() + Duration(seconds=req.start_delay)).to_msg()
            response.plan = plan_to_msg(plan, stamp)
            response.success = True
            response.message = self._summary(req, plan, stamp)
            if req.publish:
                self.plan_pub.publish(response.plan)
                self._last = (plan, stamp)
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
        for name in ("k1", "k2", "start_delay", "replan_at"):
            if not math.isfinite(getattr(request, name)):
                raise ConfigError(name, f"must be a finite number, got {getattr(request, name)!r}")
        scene = self._scene(request.scene_yaml)
        if request.replan_at >= 0:
            return self._replan(request, scene)
        if request.motion.strip():
            path, label = motion_path(request.motion.strip()), request.motion.strip()
        elif request.path_yaml.strip():
            doc = inline_yaml("path_yaml", request.path_yaml, f"send a path of at most {MAX_CONTROL_POINTS} control "
                              "points")  # fmt: skip
            path = Path.from_dict(doc, "path_yaml")
            label = f"path_yaml:{path.name}"
            if len(path.position_control_points) > MAX_CONTROL_POINTS:
                raise ConfigError("path_yaml", f"has {len(path.position_control_points)} control points, more than "
                                  f"{MAX_CONTROL_POINTS}; simplify the path")
        else:
            raise ConfigError("motion", "give a shipped motion name, or an inline path YAML in path_yaml")
        if 0 <= request.start_delay < d.presqueeze_time:
            raise ConfigError("start_delay", f"{request.start_delay:g} s leaves less than the controllers' "
                                             f"{d.presqueeze_time:g} s pre-squeeze; use >= {d.presqueeze_time:g} s, "
                                             f"or leave it unset (-1) for the node's {d.start_delay:g} s")
        if request.intervals < 0:
            raise ConfigError("intervals", f"must be >= 0 (0 = node default), got {request.intervals}")
        options = PlanOptions(
            friction_model=request.friction_model or d.friction_model,
            k1=request.k1 if request.k1 >= 0 else d.k1,
            k2=request.k2 if request.k2 >= 0 else d.k2,
            intervals=request.intervals or d.intervals, max_iter=d.max_iter, robust=request.robust,
        )  # fmt: skip
        start_delay = request.start_delay if request.start_delay >= 0 else d.start_delay
        return Request(label, path, request.fp_mode or d.fp_mode, options, start_delay, request.publish, scene)

    def _scene(self, text: str) -> Scene:
        """The request's inline scene (``scene_yaml``), or the node's when it is empty."""
        if not text.strip():
            return self.scene
        doc = inline_yaml("scene_yaml", text, "send only the scene's own sections")
        if not isinstance(doc, dict):
            raise ConfigError("scene_yaml", "must be a scene YAML mapping (box, palms, friction, robots, limits)")
        try:
            return scene_from_dict(doc, "scene_yaml")
        except ConfigError as exc:
            raise ConfigError("scene_yaml", str(exc)) from None

    def _replan(self, request: PlanGrasp.Request, scene: Scene) -> Request:
        """A re-plan from the last published plan at ``replan_at``, stamped at its stamp + replan_at."""
        if self._last is None:
            raise ConfigError("replan_at", "no plan has been published yet to re-plan from; send a fresh request "
                              "(replan_at < 0) with publish true first")  # fmt: skip
        old, stamp = self._last
        if request.path_yaml.strip() or request.motion.strip() not in ("", old.motion):
            raise ConfigError("motion", f"a re-plan follows the last published plan's path ({old.motion!r}); leave "
                              "motion and path_yaml empty")  # fmt: skip
        if request.intervals:
            raise ConfigError("intervals", "a re-plan keeps the last plan's remaining intervals; leave it 0")
        start = start_at(old, request.replan_at, "replan_at")
        p = old.params
        options = PlanOptions(
            friction_model=request.friction_model or p.friction_model, k1=request.k1 if request.k1 >= 0 else p.k1,
            k2=request.k2 if request.k2 >= 0 else p.k2, max_iter=self.defaults.max_iter,
        )  # fmt: skip
        new_stamp = (RclTime.from_msg(stamp) + Duration(seconds=request.replan_at)).to_msg()
        return Request(f"{old.motion} from T = {request.replan_at:.3f} s", Path.from_dict(old.path, "last plan"),
                       request.fp_mode or old.fp_mode, options, 0.0, request.publish, scene, start, new_stamp)

    def _summary(self, req: Request, plan: Plan, stamp: Time) -> str:
        where = f"; published on {PLAN_TOPIC}" if req.publish else ""
        if plan.params.friction_model == "paper":  # its conditions are separate: a flat palm's coupled limit is not
            where += "; paper friction model: the flat palm's coupled (limit-surface) limit is not checked"
        return (
            f"planned {req.label} ({plan.fp_mode} f_p, {plan.params.friction_model}"
            f"{', robust' if plan.robust else ''}): t_e = {plan.t_e:.3f} s, "
            f"{len(plan.samples)} samples, {plan.solver.iterations} iterations in {plan.solver.wall_time_s:.2f} s; "
            f"starts at {stamp.sec}.{stamp.nanosec:09d}{where}"
        )


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``planner_node [--ros-args --params-file FILE -p name:=value]``."""
    return run_node(PlannerNode, args, executor=lambda: MultiThreadedExecutor(num_threads=2))
