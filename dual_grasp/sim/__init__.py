"""MuJoCo fake hardware (two UR10e, padded palms, F/T sensors, the box) and the ROS-free closed loop."""

from dual_grasp.sim.mjcf import SimParams, build_mjcf
from dual_grasp.sim.simulator import Readings, Simulator, SimulatorWarning

__all__ = ["Readings", "SimParams", "Simulator", "SimulatorWarning", "build_mjcf"]
