"""The ROS interfaces of the package in one place: topic and service names, and their QoS.

Names follow DESIGN.md ("ROS interfaces"): the UR driver's topic names under the ``left``/``right``
namespaces, so the same controllers drive real robots, plus the plan topic, the planning service and
the simulator's ground truth. Every node and the demo take names from here, never from another node.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

PLAN_TOPIC = "/dual_grasp/plan"  # GraspPlan; header.stamp = the time at which s = 0 is executed
PLAN_SERVICE = "/planner/plan_grasp"  # PlanGrasp
CLOCK_TOPIC = "/clock"
OBJECT_POSE_TOPIC = "/sim/object_pose"  # PoseStamped, F_0, ground truth

# one latched plan for late joiners (a controller started after the planner still gets it)
PLAN_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
# deep enough for a burst of concurrent requests (a queue of 10 dropped half of 20 calls, measured)
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=64, reliability=ReliabilityPolicy.RELIABLE)


def joint_states_topic(side: str) -> str:
    """sensor_msgs/JointState of one arm (joint_state_broadcaster)."""
    return f"/{side}/joint_states"


def wrench_topic(side: str) -> str:
    """geometry_msgs/WrenchStamped of one arm's wrist F/T sensor (force_torque_sensor_broadcaster)."""
    return f"/{side}/force_torque_sensor_broadcaster/wrench"


def command_topic(side: str) -> str:
    """std_msgs/Float64MultiArray of 6 joint velocities (forward_velocity_controller)."""
    return f"/{side}/forward_velocity_controller/commands"


def state_topic(side: str) -> str:
    """dual_grasp_msgs/AdmittanceState of one controller."""
    return f"/{side}/admittance/state"


def contact_wrench_topic(side: str) -> str:
    """geometry_msgs/WrenchStamped: the palm's total wrench on the box, F_0, about the contact centre (truth)."""
    return f"/sim/{side}/contact_wrench"
