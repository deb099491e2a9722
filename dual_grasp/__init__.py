"""dual_grasp: force- and time-optimal dual-arm unilateral cooperative grasping (Di Leva et al. 2024)."""

__version__ = "0.1.0"
