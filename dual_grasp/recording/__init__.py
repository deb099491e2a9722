"""Recording infrastructure: rosbag2-compatible MCAP writing and reading, message schemas.

Used by ``recorder_node`` (writing), ``dual-grasp analyze``/``replay``/``recover`` (reading).
Needs mcap/rosbags only, no rclpy.
"""
