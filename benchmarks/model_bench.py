"""Speed of the math core (dual_grasp.model): grasp forces + friction, FK + Jacobian, all-branch IK.

Run: ``PYTHONPATH=. python benchmarks/model_bench.py`` (no ROS needed or touched). Prints the machine
and the median of several runs for each item, next to its target.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from dual_grasp.model.grasp import contact_forces, friction_ratio
from dual_grasp.model.kinematics import Arm
from dual_grasp.model.palms import palm_motion
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import load_scene


def median_time(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    """Median over ``repeat`` runs of the mean wall time of ``number`` calls, s."""
    fn()  # warm caches and lazy imports outside the timing
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t0) / number)
    return statistics.median(runs)


def report(label: str, seconds: float, unit: str, target: float) -> None:
    scale = {"ms": 1e3, "us": 1e6}[unit]
    value = seconds * scale
    verdict = "ok" if value <= target else "SLOW"
    print(f"  {label:<52s} {value:9.2f} {unit}   (target <= {target:g} {unit}: {verdict})")


def main() -> None:
    print("dual_grasp model benchmark")
    print(f"  machine : {platform.uname().system} {platform.uname().release} {platform.machine()}, "
          f"processor {platform.processor() or 'n/a'}, {os.cpu_count()} CPUs")
    print(f"  python {platform.python_version()}, numpy {np.__version__}, pinocchio {pin.__version__}")

    scene = load_scene()
    path = motion_path("6d1")
    n = 10_000
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, n)
    sd, sdd = rng.uniform(0, 0.5, n), rng.uniform(-1, 1, n)
    motion = path.motion(s, sd, sdd)
    fp = rng.uniform(20, 40, n)

    def forces_and_friction() -> None:
        cf = contact_forces(scene, motion, fp)
        friction_ratio(cf, scene, "limit_surface")
        friction_ratio(cf, scene, "paper")

    print(f"results (median of 7 runs; {n} samples where vectorised):")
    report(f"path.motion, {n} samples", median_time(lambda: path.motion(s, sd, sdd), 10), "ms", 20)
    report(f"contact forces + both friction models, {n} samples", median_time(forces_and_friction, 10), "ms", 20)
    report(f"palm_motion (one side), {n} samples", median_time(lambda: palm_motion(scene, "left", motion), 10),
           "ms", 20)

    arm = Arm.from_setup(scene.left)
    q = scene.left.home_q.copy()
    T = arm.fk(q)
    report("FK + Jacobian (fk_jacobian), per call", median_time(lambda: arm.fk_jacobian(q), 20_000), "us", 10)
    report("FK then Jacobian (fk + jacobian), per call",
           median_time(lambda: (arm.fk(q), arm.jacobian(q)), 20_000), "us", 10)
    report("IK, all 8 branches, per call", median_time(lambda: arm.ik(T), 5_000), "us", 50)
    report("IK nearest a reference posture, per call", median_time(lambda: arm.ik_nearest(T, q), 5_000), "us", 60)
    if "rclpy" in sys.modules:
        raise SystemExit("model benchmark imported rclpy: the math core must stay ROS-free")


if __name__ == "__main__":
    main()
