"""README's by-hand recipe, followed literally: every node as its console script, a plan asked for with
``dual-grasp request``, Ctrl-C for each node. And the mistakes a new user makes on the way: a missing or
broken params file, a node name without a section, a start that leaves no time for the pre-squeeze.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from dual_grasp.resources import config_path

BY_HAND = str(config_path("by_hand.yaml"))
BIN = Path(sys.executable).parent


def _start(name: str, log: Path, *args: str) -> subprocess.Popen[bytes]:
    with open(log, "wb") as out:
        return subprocess.Popen([str(BIN / name), *args], stdout=out, stderr=subprocess.STDOUT, cwd=log.parent)


def _wait_for(log: Path, text: str, timeout: float, procs: list[subprocess.Popen[bytes]] | None = None) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in log.read_text(errors="replace"):
            return
        for p in procs or []:
            assert p.poll() is None, f"{p.args[0]} exited with {p.returncode} before {text!r}:\n{log.read_text()}"
        time.sleep(0.1)
    pytest.fail(f"no {text!r} in {log.name} within {timeout:.0f} s:\n{log.read_text()[-3000:]}")


def _stop(p: subprocess.Popen[bytes], sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
    p.send_signal(sig)
    try:
        return p.wait(timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        pytest.fail(f"{p.args[0]} ignored {signal.Signals(sig).name} for {timeout:.0f} s")


def _one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert proc.returncode == 2, (proc.returncode, lines)
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    return lines[0]


@pytest.fixture()
def graph(tmp_path: Path) -> Iterator[dict[str, subprocess.Popen[bytes]]]:
    """The five nodes of the recipe, started from the shipped config/by_hand.yaml in ``tmp_path``."""
    ros = ["--ros-args", "--params-file", BY_HAND]
    procs = {
        "recorder": _start("recorder_node", tmp_path / "recorder.log", *ros),
        "hw": _start("fake_hardware_node", tmp_path / "hw.log", *ros),
        "left": _start("admittance_node", tmp_path / "left.log", *ros, "-r", "__node:=admittance_left"),
        "right": _start("admittance_node", tmp_path / "right.log", *ros, "-r", "__node:=admittance_right"),
        "planner": _start("planner_node", tmp_path / "planner.log", *ros, "-p", "intervals:=12"),
    }
    try:
        yield procs
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()


def test_the_recipe_runs_a_grasp_and_every_node_stops_cleanly(tmp_path: Path, graph) -> None:
    """Plan requested from the command line with the node's start delay; the controllers log their phases up to
    HOLDING; Ctrl-C ends each node with exit 0, no traceback and no FATAL, the recorder with a finalised bag."""
    req = subprocess.run([str(BIN / "dual-grasp"), "request", "--motion", "6d1", "--out", str(tmp_path / "plan.json")],
                         capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert req.returncode == 0, req.stderr
    assert req.stdout.startswith("planned 6d1") and "starts at 3.5" in req.stdout, req.stdout  # the node's 3.5 s
    assert (tmp_path / "plan.json").is_file()
    for side in ("left", "right"):
        _wait_for(tmp_path / f"{side}.log", "HOLDING at t = ", 300.0, list(graph.values()))
    assert _stop(graph["recorder"]) == 0
    codes = {name: _stop(p, signal.SIGINT if name != "hw" else signal.SIGTERM) for name, p in graph.items()
             if name != "recorder"}
    assert codes == {"hw": 0, "left": 0, "right": 0, "planner": 0}
    for log in tmp_path.glob("*.log"):
        text = log.read_text(errors="replace")
        assert "Traceback" not in text and "FATAL" not in text, f"{log.name}:\n{text[-3000:]}"
    left = (tmp_path / "left.log").read_text()
    phases = [ph for ph in ("IDLE at", "PRESQUEEZE at", "EXECUTING at", "HOLDING at") if ph in left]
    assert phases == ["IDLE at", "PRESQUEEZE at", "EXECUTING at", "HOLDING at"], left
    assert left.index("PRESQUEEZE at t = 0.50") < left.index("EXECUTING at t = 3.50"), left  # stamps of the arm's clock
    assert "zero velocity commanded" in left.splitlines()[-1]
    assert "wrote runs/by_hand/run.mcap" in (tmp_path / "recorder.log").read_text()
    analyze = subprocess.run([str(BIN / "dual-grasp"), "analyze", "runs/by_hand/run.mcap", "--out", "runs/by_hand"],
                             capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert analyze.returncode == 0, analyze.stderr
    assert (tmp_path / "runs/by_hand/report.md").is_file()


def test_a_start_shorter_than_the_presqueeze_is_refused_by_the_planner_and_the_controllers(tmp_path, graph) -> None:
    req = subprocess.run([str(BIN / "dual-grasp"), "request", "--motion", "6d1", "--start-delay", "1.0"],
                         capture_output=True, text=True, timeout=300)
    line = _one_line_error(req)
    assert "start_delay: 1 s leaves less than the controllers' 3 s pre-squeeze" in line, line
    # a plan published by someone else with too short a start: each controller stays IDLE and says why
    code = ("import rclpy, time\n"
            "from builtin_interfaces.msg import Time\n"
            "from dual_grasp.model.path import motion_path\n"
            "from dual_grasp.model.scene import load_scene\n"
            "from dual_grasp.nodes.convert import plan_to_msg\n"
            "from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC\n"
            "from dual_grasp.planning import PlanOptions, plan_grasp\n"
            "from dual_grasp_msgs.msg import GraspPlan\n"
            "plan = plan_grasp(load_scene(), motion_path('6d1'), 'constant', PlanOptions(intervals=12))\n"
            "rclpy.init(); n = rclpy.create_node('late_plan')\n"
            "pub = n.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)\n"
            "pub.publish(plan_to_msg(plan, Time(sec=1)))\n"
            "time.sleep(5.0)\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300, capture_output=True)
    for side in ("left", "right"):
        _wait_for(tmp_path / f"{side}.log", "plan refused, staying IDLE: it starts in", 60.0)
        assert "PRESQUEEZE" not in (tmp_path / f"{side}.log").read_text()


def test_request_without_a_planner_is_one_line() -> None:
    proc = subprocess.run([str(BIN / "dual-grasp"), "request", "--motion", "6d1", "--timeout", "1"],
                          capture_output=True, text=True, timeout=60,
                          env={**os.environ, "ROS_DOMAIN_ID": "231"})  # a domain with no planner
    assert "no /planner/plan_grasp within 1 s: is planner_node running" in _one_line_error(proc)


@pytest.mark.parametrize("node", ["planner_node", "admittance_node", "fake_hardware_node", "recorder_node"])
def test_a_missing_params_file_is_one_line(node: str, tmp_path: Path) -> None:
    proc = subprocess.run([str(BIN / node), "--ros-args", "--params-file", str(tmp_path / "nope.yaml")],
                          capture_output=True, text=True, timeout=60)
    line = _one_line_error(proc)
    assert f"--params-file: {tmp_path / 'nope.yaml'}: cannot read params file (No such file or directory)" in line, line


def test_a_broken_params_file_names_line_and_column(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("admittance_node:\n  ros__parameters:\n    side: [left\n", encoding="utf-8")
    proc = subprocess.run([str(BIN / "admittance_node"), "--ros-args", "--params-file", str(f)],
                          capture_output=True, text=True, timeout=60)
    assert f"--params-file: {f}: not valid YAML (line 4, column 1: " in _one_line_error(proc)


def test_a_node_without_a_section_warns_and_names_the_sections(tmp_path: Path) -> None:
    """admittance_node started without ``-r __node:=...``: the file's sections are admittance_left/right."""
    log = tmp_path / "ctrl.log"
    p = _start("admittance_node", log, "--ros-args", "--params-file", BY_HAND)
    try:
        _wait_for(log, "no section for node 'admittance_node'", 60.0, [p])
        assert "sections: admittance_left, admittance_right, fake_hardware_node, planner_node, recorder" in \
            log.read_text()
    finally:
        assert _stop(p) == 0


@pytest.mark.parametrize(("args", "expected"), [
    (["-p", "side:=middle"], "side: must be 'left' | 'right', got 'middle'"),
    (["-p", "state_decimation:=0"], "state_decimation: must be 1 ... 500, got 0"),
    (["-p", "watchdog:=maybe"], "watchdog: must be true or false (true | false), got 'maybe'"),
])
def test_a_bad_controller_parameter_is_one_line(args: list[str], expected: str) -> None:
    proc = subprocess.run([str(BIN / "admittance_node"), "--ros-args", *args], capture_output=True, text=True,
                          timeout=60)
    line = _one_line_error(proc)
    assert line.endswith(expected) and "[admittance_node]" in line, line
