"""Topic and service names of the package, in one place (docs/design.md, "ROS interfaces").

The UR driver's topic names under the ``left``/``right`` namespaces, so the same controllers drive real
robots, plus the plan topic, the planning service and the simulator's ground truth. Plain strings: the
nodes (through :mod:`dual_grasp.nodes.interfaces`, which adds the QoS), the recording's analysis and the
application layer all read them from here.
"""

from __future__ import annotations

from collections.abc import Callable

PLAN_TOPIC = "/dual_grasp/plan"  # GraspPlan; header.stamp = the time at which s = 0 is executed
PLAN_SERVICE = "/planner/plan_grasp"  # PlanGrasp
CLOCK_TOPIC = "/clock"
OBJECT_POSE_TOPIC = "/sim/object_pose"  # PoseStamped, F_0, ground truth


SideTopic = Callable[[str], str]


def _per_side(template: str, doc: str) -> SideTopic:
    """The topic name of one arm, ``template`` with ``{side}`` = "left" | "right"."""

    def topic(side: str) -> str:
        return template.format(side=side)

    topic.__doc__ = doc
    return topic


joint_states_topic = _per_side("/{side}/joint_states", "sensor_msgs/JointState of one arm (joint_state_broadcaster).")
wrench_topic = _per_side("/{side}/force_torque_sensor_broadcaster/wrench",
                         "geometry_msgs/WrenchStamped of one arm's wrist F/T sensor (force_torque_sensor_broadcaster).")
command_topic = _per_side("/{side}/forward_velocity_controller/commands",
                          "std_msgs/Float64MultiArray of 6 joint velocities (forward_velocity_controller).")
state_topic = _per_side("/{side}/admittance/state", "dual_grasp_msgs/AdmittanceState of one controller.")
contact_wrench_topic = _per_side("/sim/{side}/contact_wrench", "geometry_msgs/WrenchStamped: the palm's total "
                                 "wrench on the box, F_0, about the contact centre (truth).")
pad_pose_topic = _per_side("/sim/{side}/pad_pose", "geometry_msgs/PoseStamped: the pad's contact face in F_0 (truth; "
                           "true slip without the pad's deflection).")
program_running_topic = _per_side("/{side}/io_and_status_controller/robot_program_running", "std_msgs/Bool, "
                                  "transient local: the external-control program is running (io_and_status).")
speed_scaling_topic = _per_side("/{side}/speed_scaling_state_broadcaster/speed_scaling", "std_msgs/Float64: the speed "
                                "scaling in use, 1.0 = 100 % (speed_scaling_state_broadcaster).")

DRIVER_SERVICES = {"zero_ftsensor": "io_and_status_controller/zero_ftsensor",
                   "hand_back_control": "io_and_status_controller/hand_back_control",
                   "stop": "dashboard_client/stop", "play": "dashboard_client/play"}


def driver_service(side: str, name: str) -> str:
    """std_srvs/Trigger services of one arm's driver, by short name (a key of :data:`DRIVER_SERVICES`)."""
    return f"/{side}/{DRIVER_SERVICES[name]}"
