"""dual_grasp: ament_python package, installable by colcon (ROS 2 Jazzy) and by pip (PyPI wheels)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "dual_grasp"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/config/paths", sorted(glob("config/paths/*.yaml"))),
    ],
    # Run-time dependencies come from package.xml (rosdep) or requirements/*.txt (pip): ROS
    # packages carry no pip metadata on an apt install, so listing them here would break it.
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="dual_grasp maintainers",
    maintainer_email="dual-grasp@example.com",
    description="Force- and time-optimal dual-arm unilateral cooperative grasping (ROS 2 Jazzy)",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "dual-grasp = dual_grasp.cli:main",
            "planner_node = dual_grasp.nodes.planner_node:main",
            "admittance_node = dual_grasp.nodes.admittance_node:main",
            "fake_hardware_node = dual_grasp.nodes.fake_hardware_node:main",
            "recorder_node = dual_grasp.nodes.recorder_node:main",
        ],
    },
)
