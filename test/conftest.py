"""Test set-up shared by every test module.

DDS must stay on loopback (PLATFORM.md) and concurrent test runs on one machine must not
see each other's nodes, so this runs before any test module imports rclpy: it confines
discovery to localhost and picks a fresh ROS domain for this pytest run. Subprocesses
started by the tests inherit both.
"""

from __future__ import annotations

import ctypes.util
import os
import random
from collections.abc import Iterator

import pytest

from dual_grasp.control.gains import AdmittanceGains, load_gains
from dual_grasp.model.path import Path
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import Scene, load_scene

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 200))


def offscreen_gl_missing() -> str | None:
    """Why offscreen rendering cannot work here, or None: only the absence of the back-end's library
    (``MUJOCO_GL``, default egl) counts. With the library present, rendering must work, so a broken
    renderer fails its tests instead of skipping them."""
    backend = os.environ.get("MUJOCO_GL", "egl").strip().lower()
    library = {"egl": "EGL", "osmesa": "OSMesa"}.get(backend)
    if library is not None and ctypes.util.find_library(library) is None:
        return f"lib{library} is not installed (MUJOCO_GL={backend})"
    return None


@pytest.fixture(scope="session")
def scene() -> Scene:
    """The shipped scene (config/scene.yaml); frozen, so one for the whole run."""
    return load_scene()


@pytest.fixture(scope="session")
def gains() -> AdmittanceGains:
    """The shipped admittance gains (config/admittance.yaml); frozen."""
    return load_gains()


@pytest.fixture
def ros() -> Iterator[None]:
    """An rclpy context for one test (rclpy imported here, after the DDS settings above)."""
    rclpy = pytest.importorskip("rclpy")
    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


SHORT_PATH = {
    "name": "short6d", "degree": 4,
    "position_control_points": [[0.6, 0.0, 0.4], [0.65, 0.05, 0.45], [0.6, 0.1, 0.5], [0.6, 0.05, 0.6],
                                [0.55, 0.0, 0.65]],
    "angle_control_points": [[0, 0, 0], [0.1, 0, 0.05], [0.2, 0.1, 0.1], [0.15, 0.1, 0.2], [0.1, 0.05, 0.2]],
}  # fmt: skip
"""A short 6D path: controller tests that need a real plan but not a long run."""


@pytest.fixture(scope="session")
def short_plan(scene: Scene) -> Plan:
    """A real plan of :data:`SHORT_PATH` (variable f_p, 12 intervals), solved once per run."""
    from dual_grasp.planning import PlanOptions, plan_grasp

    return plan_grasp(scene, Path.from_dict(SHORT_PATH), "variable", PlanOptions(intervals=12))
