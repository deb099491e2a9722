"""Topic and service names of the package, in one place (docs/design.md, "ROS interfaces").

The UR driver's topic names under the ``left``/``right`` namespaces, so the same controllers drive real
robots, plus the plan topic, the planning service and the simulator's ground truth. Plain strings: the
nodes (through :mod:`dual_grasp.nodes.interfaces`, which adds the QoS), the recording's analysis and the
application layer all read them from here.
"""

from __future__ import annotations

PLAN_TOPIC = "/dual_grasp/plan"  # GraspPlan; header.stamp = the time at which s = 0 is executed
PLAN_SERVICE = "/planner/plan_grasp"  # PlanGrasp
CLOCK_TOPIC = "/clock"
OBJECT_POSE_TOPIC = "/sim/object_pose"  # PoseStamped, F_0, ground truth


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


def pad_pose_topic(side: str) -> str:
    """geometry_msgs/PoseStamped: the pad's contact face in F_0 (truth; true slip without the pad's deflection)."""
    return f"/sim/{side}/pad_pose"


def program_running_topic(side: str) -> str:
    """std_msgs/Bool, transient local: the external-control program is running (io_and_status_controller)."""
    return f"/{side}/io_and_status_controller/robot_program_running"


def speed_scaling_topic(side: str) -> str:
    """std_msgs/Float64: the speed scaling in use, 1.0 = 100 % (speed_scaling_state_broadcaster)."""
    return f"/{side}/speed_scaling_state_broadcaster/speed_scaling"


DRIVER_SERVICES = {"zero_ftsensor": "io_and_status_controller/zero_ftsensor",
                   "hand_back_control": "io_and_status_controller/hand_back_control",
                   "stop": "dashboard_client/stop", "play": "dashboard_client/play"}


def driver_service(side: str, name: str) -> str:
    """std_srvs/Trigger services of one arm's driver, by short name (a key of :data:`DRIVER_SERVICES`)."""
    return f"/{side}/{DRIVER_SERVICES[name]}"
