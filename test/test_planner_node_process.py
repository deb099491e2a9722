"""planner_node as a user starts it: its console script in a subprocess, over DDS.

``planner_node --ros-args --params-file config/planner.yaml -p intervals:=12`` is called
through PlanGrasp from this process; SIGINT and SIGTERM end it cleanly with exit code 0,
a bad parameter with exit code 2 and one log line naming it.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from dual_grasp_msgs.srv import PlanGrasp
from rclpy.node import Node

from dual_grasp.nodes.interfaces import PLAN_SERVICE as SERVICE
from dual_grasp.resources import config_path

N = 12


def _script(name: str) -> str:
    found = shutil.which(name, path=str(Path(sys.executable).parent)) or shutil.which(name)
    assert found, f"console script {name} is not installed (pip install -e . or make venv)"
    return found


def _start(tmp_path: Path, *ros_args: str) -> tuple[subprocess.Popen[bytes], Path]:
    log = tmp_path / "planner_node.log"
    env = dict(os.environ, PYTHONFAULTHANDLER="1")  # SIGABRT dumps every thread's stack into the log
    with open(log, "wb") as out:
        proc = subprocess.Popen(
            [_script("planner_node"), "--ros-args", *ros_args], stdout=out, stderr=subprocess.STDOUT, env=env
        )
    return proc, log


def _exit_code(proc: subprocess.Popen[bytes], log: Path, timeout: float) -> int:
    """Exit code of ``proc``; if it hangs, fail with the stacks it was stuck in."""
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        proc.wait(timeout=10)
        pytest.fail(f"planner_node still running {timeout:.0f} s after the signal; its log:\n{log.read_text()[-6000:]}")


@pytest.fixture
def client() -> Iterator[tuple[Node, object]]:
    rclpy.init()
    node = Node("planner_process_test_client")
    try:
        yield node, node.create_client(PlanGrasp, SERVICE)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_console_script_serves_plan_grasp_and_exits_cleanly(tmp_path, client, sig):
    node, cli = client
    params = str(config_path("planner.yaml"))
    proc, log = _start(tmp_path, "--params-file", params, "-p", f"intervals:={N}", "-p", "fp_mode:=constant")
    try:
        assert cli.wait_for_service(timeout_sec=60.0), f"no {SERVICE}; log:\n{log.read_text()}"
        future = cli.call_async(PlanGrasp.Request(motion="6d1", publish=False))
        rclpy.spin_until_future_complete(node, future, timeout_sec=120.0)
        assert future.done(), f"no answer; log:\n{log.read_text()}"
        resp = future.result()
        assert resp.success, resp.message
        # -p overrides the params file; the params file / node default gives the rest
        assert resp.plan.intervals == N and resp.plan.fp_mode == "constant"
        assert resp.plan.friction_model == "limit_surface"
        proc.send_signal(sig)
        assert _exit_code(proc, log, 30.0) == 0, log.read_text()
        assert "Traceback" not in log.read_text()
    finally:
        _stop(proc)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["-p", "fp_mode:=sometimes"], "fp_mode: must be 'constant' | 'variable', got 'sometimes'"),
        (["-p", "scene_file:=/nonexistent/scene.yaml"], "/nonexistent/scene.yaml: cannot read scene file"),
        (["-p", "intervals:=-1"], "intervals: must be 0 ... 1000, got -1"),
        (["-p", "k1:=heavy"], "k1: must be a number (a finite number), got 'heavy'"),
        (["-p", "start_delay:=1.0"], "start_delay: 1 s leaves less than the controllers' 3 s pre-squeeze"),
    ],
)
def test_bad_parameter_exits_2_with_one_line(tmp_path, args, expected):
    proc, log = _start(tmp_path, *args)
    try:
        code = _exit_code(proc, log, 60.0)
    finally:
        _stop(proc)
    text = log.read_text()
    assert code == 2, text
    errors = [line for line in text.splitlines() if "[ERROR]" in line]
    assert len(errors) == 1 and expected in errors[0], text
    assert "Traceback" not in text
