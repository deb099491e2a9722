"""fake_hardware_node: the MuJoCo simulator (dual_grasp.sim) behind the UR ROS 2 driver topics.

On the first ``/dual_grasp/plan`` it builds the scene with the arms at the plan's q(0) and the box
on its support at the plan's start pose; the support is removed when the sim clock reaches the
plan's stamp (s = 0, i.e. after the controllers' pre-squeeze). Every 2 ms step it publishes
``/clock``, ``/<side>/joint_states``, ``/<side>/force_torque_sensor_broadcaster/wrench`` (UR-driver
convention, frame ``<side>_palm``), ``/sim/object_pose`` and ``/sim/<side>/contact_wrench``
(palm on object, F_0, about the contact point), and takes
``/<side>/forward_velocity_controller/commands``.

Modes (parameter ``mode``): ``lockstep`` — sim time, one step as soon as both controllers have
answered the last readings (run the controllers with ``use_sim_time:=true trigger:=joint_states``);
``realtime`` — a 500 Hz wall-clock timer steps with the latest commands.
Parameters: ``mode``, ``scene_file`` ('' = shipped).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from dual_grasp_msgs.msg import GraspPlan
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.model.kinematics import UR10E_DH
from dual_grasp.model.path import rot_xyz
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.nodes._runner import run_node
from dual_grasp.nodes.convert import joint_names, msg_to_plan
from dual_grasp.nodes.planner_node import PLAN_QOS, PLAN_TOPIC
from dual_grasp.sim.simulator import Readings, Simulator

MODES = ("lockstep", "realtime")


def _stamp(t: float) -> Time:
    sec = int(np.floor(t))
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


class FakeHardwareNode(Node):
    """Thin ROS adapter around :class:`dual_grasp.sim.Simulator`."""

    def __init__(self, parameter_overrides: list[Parameter] | None = None) -> None:
        super().__init__("fake_hardware_node", parameter_overrides=parameter_overrides)
        self.mode = self.declare_parameter("mode", "lockstep").value
        if self.mode not in MODES:
            raise ConfigError("mode", f"must be one of {MODES}, got {self.mode!r}")
        self.scene = load_scene(self.declare_parameter("scene_file", "").value or None)
        self.sim: Simulator | None = None
        self.t_release = np.inf
        self._qd = {s: np.zeros(6) for s in SIDES}
        self._answered = {s: False for s in SIDES}
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_js = {s: self.create_publisher(JointState, f"/{s}/joint_states", qos_profile_sensor_data)
                       for s in SIDES}
        self.pub_ft = {s: self.create_publisher(WrenchStamped, f"/{s}/force_torque_sensor_broadcaster/wrench",
                                                qos_profile_sensor_data) for s in SIDES}
        self.pub_cw = {s: self.create_publisher(WrenchStamped, f"/sim/{s}/contact_wrench", 10) for s in SIDES}
        self.pub_pose = self.create_publisher(PoseStamped, "/sim/object_pose", 10)
        for s in SIDES:
            self.create_subscription(Float64MultiArray, f"/{s}/forward_velocity_controller/commands",
                                     lambda msg, s=s: self._on_command(s, msg), 10)
        self.create_subscription(GraspPlan, PLAN_TOPIC, self._on_plan, PLAN_QOS)
        self._names = {s: joint_names(s) for s in SIDES}
        if self.mode == "realtime":
            self.create_timer(0.002, self._step)
        else:
            self.create_timer(0.05, self._kick)  # re-publish while a controller has not answered yet
        self.pub_clock.publish(Clock(clock=_stamp(0.0)))

    def _on_plan(self, msg: GraspPlan) -> None:
        if self.sim is not None:
            return
        try:
            plan = msg_to_plan(msg)
        except DualGraspError as exc:
            self.get_logger().error(f"plan rejected: {exc}")
            return
        smp = plan.samples
        box = np.eye(4)
        box[:3, :3] = rot_xyz(smp.theta[0])
        box[:3, 3] = smp.r[0]
        self.sim = Simulator(self.scene, UR10E_DH, box, smp.q_left[0], smp.q_right[0])
        self.t_release = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.get_logger().info(f"scene built for {plan.motion!r}; support removed at t = {self.t_release:.3f} s")
        self._publish(self.sim.readings())

    def _on_command(self, side: str, msg: Float64MultiArray) -> None:
        qd = np.asarray(msg.data, dtype=float)
        self._qd[side] = qd if qd.shape == (6,) and np.all(np.isfinite(qd)) else np.zeros(6)
        self._answered[side] = True
        if self.mode == "lockstep" and all(self._answered.values()):
            self._step()

    def _kick(self) -> None:
        if self.sim is not None and not all(self._answered.values()):
            self._publish(self.sim.readings())

    def _step(self) -> None:
        if self.sim is None:
            return
        for s in SIDES:
            self._answered[s] = False
        if self.sim.supported and self.sim.t >= self.t_release:
            self.sim.release_support()
        self._publish(self.sim.step(self._qd["left"], self._qd["right"]))

    def _publish(self, r: Readings) -> None:
        stamp = _stamp(r.t)
        self.pub_clock.publish(Clock(clock=stamp))
        for s in SIDES:  # wrenches first: a controller stepping on its joint state sees fresh wrenches
            self.pub_ft[s].publish(_wrench_msg(stamp, f"{s}_palm", r.wrench[s]))
            self.pub_cw[s].publish(_wrench_msg(stamp, "world", r.contact_wrench[s]))
        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = "world"
        p = r.object_pose
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(x) for x in p[:3, 3])
        w, x, y, z = _quat(p[:3, :3])
        pose.pose.orientation.w, pose.pose.orientation.x = w, x
        pose.pose.orientation.y, pose.pose.orientation.z = y, z
        self.pub_pose.publish(pose)
        for s in SIDES:
            js = JointState()
            js.header.stamp = stamp
            js.name = self._names[s]
            js.position = [float(v) for v in r.q[s]]
            js.velocity = [float(v) for v in r.qd[s]]
            self.pub_js[s].publish(js)


def _wrench_msg(stamp: Time, frame: str, w: np.ndarray) -> WrenchStamped:
    m = WrenchStamped()
    m.header.stamp = stamp
    m.header.frame_id = frame
    f, t = m.wrench.force, m.wrench.torque
    f.x, f.y, f.z = float(w[0]), float(w[1]), float(w[2])
    t.x, t.y, t.z = float(w[3]), float(w[4]), float(w[5])
    return m


def _quat(R: np.ndarray) -> tuple[float, float, float, float]:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``fake_hardware_node --ros-args -p mode:=lockstep``."""
    return run_node(FakeHardwareNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
