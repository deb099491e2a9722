"""The ROS interfaces of the nodes: topic and service names (:mod:`dual_grasp.topics`) and their QoS.

Every node and the demo take names and QoS from here, never from another node.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from dual_grasp.topics import (
    CLOCK_TOPIC,
    OBJECT_POSE_TOPIC,
    PLAN_SERVICE,
    PLAN_TOPIC,
    command_topic,
    contact_wrench_topic,
    driver_service,
    joint_states_topic,
    pad_pose_topic,
    program_running_topic,
    speed_scaling_topic,
    state_topic,
    wrench_topic,
)

__all__ = ["CLOCK_TOPIC", "LATCHED_QOS", "OBJECT_POSE_TOPIC", "PLAN_QOS", "PLAN_SERVICE", "PLAN_TOPIC",
           "SERVICE_QOS", "command_topic", "contact_wrench_topic", "driver_service", "joint_states_topic",
           "pad_pose_topic", "program_running_topic", "speed_scaling_topic", "state_topic", "wrench_topic"]

# one latched plan for late joiners (a controller started after the planner still gets it)
PLAN_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
# deep enough for a burst of concurrent requests (a queue of 10 dropped half of 20 calls, measured)
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=64, reliability=ReliabilityPolicy.RELIABLE)
# the driver's robot_program_running: transient local, so a controller started later still knows
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
