"""``dual-grasp preflight``: against a live fake_hardware_node in realtime (a healthy cell passes with exit 0; nothing
running, one driver down, a wrong wrench frame_id, a stalled wrench stream and a stopped program each fail their own
rows, with exit 1), and the judging of every row on measurements made up here.

The live runs share two cores with other test suites, so they judge rates and stamp ages with loose limits (what was
measured is printed in the table); the default limits (490 Hz, 50 ms) are checked on the made-up measurements.
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from dual_grasp.app.preflight import FAIL, INFO, PASS, SERVICES, ArmMeasurement, PreflightOptions, Stream, evaluate
from dual_grasp.errors import ConfigError
from dual_grasp.model.scene import SIDES
from dual_grasp.nodes.convert import joint_names

BIN = Path(sys.executable).parent
# a loaded machine: the fake at normal priority gave 442-497 Hz here (and 494-500 Hz at SCHED_FIFO 50); the default
# limits, and a stall or a clock offset in the stamp-age rows, are judged on made-up measurements below
LOOSE = ["--min-rate", "100", "--max-stamp-age", "0.5"]
ALL_ROWS = {"joint_states rate", "joint_states stamp age", "joint names", "wrench rate", "wrench stamp age",
            "wrench frame_id", "F/T at rest", "program running", "speed scaling", "services"}


def _start(log: Path, script: str, *args: str) -> subprocess.Popen[bytes]:
    with open(log, "wb") as out:
        return subprocess.Popen([str(BIN / script), "--ros-args", *args], stdout=out, stderr=subprocess.STDOUT)


def _hardware(tmp_path: Path, *params: str) -> subprocess.Popen[bytes]:
    """fake_hardware_node in realtime at normal priority (the test machine grants no SCHED_FIFO), streaming."""
    log = tmp_path / "hw.log"
    ros = ["-p", "mode:=realtime", "-p", "realtime_priority:=0", "-p", "cpu_dma_latency:=-1"]
    p = _start(log, "fake_hardware_node", *ros, *[a for kv in params for a in ("-p", kv)])
    end = time.monotonic() + 120.0
    while "streaming at rest" not in log.read_text(errors="replace"):
        assert p.poll() is None and time.monotonic() < end, log.read_text(errors="replace")
        time.sleep(0.1)
    return p


def _stop(*procs: subprocess.Popen[bytes]) -> None:
    for p in procs:
        p.terminate()
    for p in procs:
        p.wait(30)


def _preflight(*args: str, timeout: float = 10.0) -> tuple[int, str, set[tuple[str, str]]]:
    """Exit code, stdout and the (side, row) of every line saying what to fix."""
    proc = subprocess.run([str(BIN / "dual-grasp"), "preflight", "--timeout", f"{timeout:g}", *LOOSE, *args],
                          capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr, proc.stderr
    fixes = {(m[1], m[2]) for m in re.finditer(r"^(left|right): ([^:]+): \S", proc.stdout, re.M)}
    return proc.returncode, proc.stdout, fixes


@pytest.fixture()
def healthy(tmp_path: Path) -> Iterator[subprocess.Popen[bytes]]:
    p = _hardware(tmp_path)
    try:
        yield p
    finally:
        _stop(p)


def test_a_healthy_cell_passes_and_the_controllers_are_checked_on_request(tmp_path: Path, healthy) -> None:
    code, out, fixes = _preflight()
    assert code == 0 and not fixes, out
    assert out.count("after zero_ftsensor") == 2 and "preflight: PASS" in out, out  # it says it zeroed
    assert re.search(r"joint_states rate +\d+\.\d Hz received, \d+\.\d Hz stamped", out), out
    assert "not running" in out and out.count(" INFO") == 2, out  # no controller yet: information only
    code, out, fixes = _preflight("--controllers")
    assert code == 1 and fixes == {("left", "controller"), ("right", "controller")}, out
    ctrls = [_start(tmp_path / f"{s}.log", "admittance_node", "-r", f"__node:=admittance_{s}", "-p", f"side:={s}",
                    "-p", "trigger:=joint_states") for s in SIDES]
    try:
        code, out, fixes = _preflight("--controllers", timeout=30.0)
        assert code == 0 and not fixes, out
        assert out.count("running (") == 2, out
    finally:
        _stop(*ctrls)


def test_nothing_running_fails_every_row_of_both_arms() -> None:
    code, out, fixes = _preflight(timeout=1.0)
    assert code == 1, out
    assert fixes == {(s, r) for s in SIDES for r in ALL_ROWS}, out
    assert "nobody publishes /left/joint_states: start the left arm's UR driver" in out, out


@pytest.mark.parametrize(("params", "failing"), [
    pytest.param(["drivers:=left"], {("right", r) for r in ALL_ROWS}, id="one driver down"),
    pytest.param(["fault:=frame:left"], {("left", "wrench frame_id")}, id="wrong frame_id"),
    pytest.param(["fault:=stall_wrench:left@0+1000", "fault_clock:=startup"],
                 {("left", r) for r in ("wrench rate", "wrench stamp age", "wrench frame_id", "F/T at rest")},
                 id="stalled wrench stream"),
    pytest.param(["fault:=program_stop:right@0", "fault_clock:=startup"], {("right", "program running")},
                 id="program not running"),
])
def test_a_faulty_cell_fails_its_own_rows(tmp_path: Path, params: list[str], failing: set[tuple[str, str]]) -> None:
    hw = _hardware(tmp_path, *params)
    try:  # a process started just after another left is found after one 3 s announcement period in ~40 % of runs
        code, out, fixes = _preflight(timeout=6.0)
    finally:
        _stop(hw)
    assert code == 1 and fixes == failing, out


def test_a_bad_option_is_one_line_and_exit_2() -> None:
    proc = subprocess.run([str(BIN / "dual-grasp"), "preflight", "--window", "0"], capture_output=True, text=True,
                          timeout=60)
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert proc.returncode == 2 and lines == ["dual-grasp preflight: error: --window: must be a number > 0.1, got 0"]


# ---------------------------------------------------------------------------------- judging, without a graph
T0 = 1_800_000_000.0  # s, system time of the window's start


def _stream(rate: float = 500.0, latency: float = 0.001, until: float = 1.0) -> Stream:
    stamp = T0 + np.arange(0.0, until, 1.0 / rate)
    return Stream(1, stamp + latency, stamp)


def _healthy(side: str = "left") -> ArmMeasurement:
    rng = np.random.default_rng(0)
    return ArmMeasurement(side=side, window=(T0, T0 + 1.0), joint_states=_stream(), wrench=_stream(),
                          joint_names=tuple(joint_names(side)),
                          wrenches=rng.normal(0.0, 1.0, (500, 6)) * [1, 1, 1, 0.03, 0.03, 0.03] + [0.3, 0, 0, 0, 0, 0],
                          frame_ids=(f"{side}_tool0_controller",), zero=(True, "zero_ftsensor: done"),
                          program_running=True, speed_scaling=1.0, services=dict.fromkeys(SERVICES, True))


def _failing(m: ArmMeasurement, opts: PreflightOptions | None = None) -> dict[str, str]:
    return {r.name: r.fix for r in evaluate(m, opts or PreflightOptions()) if r.status == FAIL}


def test_a_healthy_measurement_passes_every_row() -> None:
    rows = evaluate(_healthy(), PreflightOptions())
    assert {r.name for r in rows} == ALL_ROWS | {"controller"}
    assert all(r.status == PASS for r in rows if r.name != "controller")
    assert [r.status for r in rows if r.name == "controller"] == [INFO]
    assert all(r.fix for r in evaluate(_healthy(), PreflightOptions(controllers=True)) if r.status == FAIL)


@pytest.mark.parametrize(("change", "rows", "says"), [
    ({"joint_states": _stream(rate=480.0)}, {"joint_states rate"}, "below 490 Hz"),
    ({"wrench": _stream(until=0.5)}, {"wrench rate", "wrench stamp age"}, "stalled: its newest message is 0.502 s"),
    ({"wrench": _stream(latency=2.0)}, {"wrench stamp age"}, "stamped +2.000 s off this PC's clock"),
    ({"joint_names": tuple(joint_names("left"))[:5]}, {"joint names"}, "left_wrist_3_joint missing"),
    ({"frame_ids": ("left_tool0",)}, {"wrench frame_id"}, "before 3.8.0"),
    ({"zero": (False, "zero_ftsensor: failed")}, {"F/T at rest"}, "zero_ftsensor failed"),
    ({"zero": None}, {"F/T at rest"}, "no /left/io_and_status_controller/zero_ftsensor"),
    ({"wrenches": np.tile([0.0, 0.0, -6.0, 0.0, 0.0, 0.0], (500, 1))}, {"F/T at rest"}, "payload"),
    ({"wrenches": np.random.default_rng(1).normal(0.0, 4.0, (500, 6)) * [1, 1, 1, 0, 0, 0]}, {"F/T at rest"},
     "spreads"),
    ({"program_running": False}, {"program running"}, "press play"),
    ({"speed_scaling": 0.5}, {"speed scaling"}, "speed slider to 100 %"),
    ({"services": {**dict.fromkeys(SERVICES, True), "play": False}}, {"services"}, "/left/dashboard_client/play"),
])
def test_each_row_fails_on_its_own_fault_and_says_what_to_fix(change: dict, rows: set[str], says: str) -> None:
    failing = _failing(dataclasses.replace(_healthy(), **change))
    assert set(failing) == rows and any(says in fix for fix in failing.values()), failing


def test_the_controller_row_is_required_only_with_controllers() -> None:
    m = _healthy()
    assert "controller" not in _failing(m)
    assert set(_failing(m, PreflightOptions(controllers=True))) == {"controller"}
    running = dataclasses.replace(m, controller=_stream(rate=100.0))
    assert not _failing(running, PreflightOptions(controllers=True))


def test_the_limits_are_options() -> None:
    slow = dataclasses.replace(_healthy(), joint_states=_stream(rate=300.0), frame_ids=("left_palm",))
    assert set(_failing(slow)) == {"joint_states rate", "wrench frame_id"}
    assert not _failing(slow, PreflightOptions(min_rate=250.0, frame_id="{side}_palm"))


@pytest.mark.parametrize(("field", "value", "says"), [
    ("timeout", 0.0, "--timeout: must be a number > 0"), ("window", 0.05, "--window: must be a number > 0.1"),
    ("min_rate", float("nan"), "--min-rate"), ("max_stamp_age", -1.0, "--max-stamp-age"),
    ("frame_id", " ", "--frame-id: must name a frame"),
])
def test_bad_options_name_the_flag(field: str, value: object, says: str) -> None:
    with pytest.raises(ConfigError, match=f"^{re.escape(says)}"):
        PreflightOptions(**{field: value})


# ------------------------------------------------------------------- config/real_arms.yaml, as ros2 run reads it
def test_the_real_arms_params_file_sets_declared_parameters_of_every_node(tmp_path: Path, monkeypatch) -> None:
    """Each section of config/real_arms.yaml is a node's name, and each of its keys a parameter that node declares
    (rclpy ignores a key no node declares: a typo would pass silently), with the value the node then has; no
    fake_hardware_node in it."""
    import rclpy
    import yaml

    from dual_grasp.nodes.admittance_node import AdmittanceNode
    from dual_grasp.nodes.planner_node import PlannerNode
    from dual_grasp.nodes.recorder_node import RecorderNode
    from dual_grasp.resources import config_path

    file = config_path("real_arms.yaml")
    sections = yaml.safe_load(file.read_text(encoding="utf-8"))
    assert set(sections) == {"planner_node", "admittance_left", "admittance_right", "recorder"}
    monkeypatch.chdir(tmp_path)  # the recorder's output is relative
    rclpy.init(args=["--ros-args", "--params-file", str(file)])
    nodes = []
    try:
        nodes = [PlannerNode(), AdmittanceNode(name="admittance_left"), AdmittanceNode(name="admittance_right"),
                 RecorderNode()]
        for node in nodes:
            params = sections[node.get_name()]["ros__parameters"]
            for key, value in params.items():
                assert node.has_parameter(key), f"{node.get_name()}: {key} is not a parameter of the node"
                assert node.get_parameter(key).value == value, (node.get_name(), key)
            assert params["use_sim_time"] is False
        assert [n.side for n in nodes[1:3]] == ["left", "right"]
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
