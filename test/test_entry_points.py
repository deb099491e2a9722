"""The console scripts run as a user runs them: ``dual-grasp plan`` and its options, ``dual-grasp recover``'s
error path, and ``admittance_node`` from start to SIGINT (the demo's: test_entry_points_demo.py).

Each command is the script pip installed beside this interpreter (``.venv/bin/<name>``), started as a
subprocess; every wait has a deadline.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

BIN = Path(sys.executable).parent
N = 12  # shooting intervals: the smallest problem that plans 3d1 (~1-2 s)
PLAN_DEADLINE = 240.0  # s, for all the plan runs together (they run at once on a shared 2-core machine)


def script(name: str) -> str:
    """The installed console script ``name`` (fails the test when it is not installed)."""
    exe = BIN / name
    assert exe.is_file(), f"console script {name} not installed beside {sys.executable}"
    return str(exe)


# ------------------------------------------------------------------------------ dual-grasp plan
VARIANTS: dict[str, list[str]] = {
    "default": [],
    "cold": ["--cold"],
    "uniform": ["--uniform"],
    "paper": ["--friction", "paper"],
    "weights": ["--k1", "5", "--k2", "0.02"],
}


@pytest.fixture(scope="module")
def plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[subprocess.CompletedProcess, dict]]:
    """``dual-grasp plan --motion 3d1 --intervals 12`` with each option of VARIANTS, all started at once;
    per variant the finished process and the plan.json it wrote."""
    out = tmp_path_factory.mktemp("plans")
    procs = {name: subprocess.Popen([script("dual-grasp"), "plan", "--motion", "3d1", "--intervals", str(N),
                                     "--out", str(out / f"{name}.json"), *extra],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=out)
             for name, extra in VARIANTS.items()}
    deadline = time.monotonic() + PLAN_DEADLINE
    done: dict[str, tuple[subprocess.CompletedProcess, dict]] = {}
    try:
        for name, p in procs.items():
            stdout, stderr = p.communicate(timeout=max(deadline - time.monotonic(), 1.0))
            res = subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)
            assert p.returncode == 0, f"{name}: exit {p.returncode}\n{stderr}"
            done[name] = (res, json.loads((out / f"{name}.json").read_text(encoding="utf-8")))
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    return done


def test_plan_writes_the_plan_it_reports(plans):
    """Exit 0; stdout names the file it wrote and prints the Table 1/2 row of that plan."""
    res, plan = plans["default"]
    assert "wrote " in res.stdout and "default.json" in res.stdout
    lines = res.stdout.splitlines()
    header = next(line.split() for line in lines if line.startswith("motion "))
    row = next(line.split() for line in lines if line.startswith("3d1 "))
    assert row[1:3] == ["variable", "limit_surface"]
    assert float(row[header.index("t_e")]) == pytest.approx(plan["t_e"], abs=0.005)  # 2 decimals
    assert plan["solver"]["success"] and plan["solver"]["intervals"] == N
    assert plan["params"]["friction_model"] == "limit_surface"
    assert (plan["params"]["k1"], plan["params"]["k2"]) == (10.0, 0.01)  # the shipped scene's weights
    assert plan["samples"]["s"][0] == pytest.approx(0.0, abs=1e-9)
    assert plan["samples"]["s"][-1] == pytest.approx(1.0, abs=1e-6)


def test_plan_friction_paper_is_the_model_of_the_plan(plans):
    res, plan = plans["paper"]
    assert plan["params"]["friction_model"] == "paper"
    row = next(line for line in res.stdout.splitlines() if line.startswith("3d1 "))
    assert row.split()[2] == "paper"


def test_plan_k1_k2_are_the_weights_of_the_plan(plans):
    """--k1/--k2 replace the scene's weights of eq 29a, and the optimum moves with them."""
    _, plan = plans["weights"]
    assert (plan["params"]["k1"], plan["params"]["k2"]) == (5.0, 0.02)
    assert plan["objective"] != pytest.approx(plans["default"][1]["objective"], rel=1e-3)


def test_plan_cold_start_reaches_the_same_optimum_by_another_route(plans):
    """--cold starts IPOPT from the plain guess instead of the convex bound: other iterates, the same
    uniform-grid optimum. The free-switching-time refinement that follows is nonconvex and picks its local
    optimum on rounding-level differences of its start (here 1400.51 from the bound, 1409.69 from the cold
    guess: docs/planner.md, "Speed"), so the final plans agree to 1 % and both improve on that optimum."""
    _, cold = plans["cold"]
    _, warm = plans["default"]
    assert cold["solver"]["success"]
    assert cold["solver"]["iterations"] != warm["solver"]["iterations"]
    uniform = [next(st for st in plan["extras"]["timing"]["stages"] if st["stage"] == "uniform grid")
               for plan in (cold, warm)]
    assert uniform[0]["iterations"] != uniform[1]["iterations"]
    assert uniform[0]["objective"] == pytest.approx(uniform[1]["objective"], rel=1e-8)
    assert cold["objective"] == pytest.approx(warm["objective"], rel=1e-2)
    assert max(cold["objective"], warm["objective"]) < uniform[0]["objective"]


def test_plan_uniform_skips_the_refinement(plans):
    """--uniform keeps the uniform time grid: no free-switching-time solve, and a worse objective than
    the refined plan (refinement only ever keeps a better one)."""
    res, uniform = plans["uniform"]
    _, refined = plans["default"]
    assert "free switching times" not in res.stdout and "free switching times" in plans["default"][0].stdout
    assert uniform["objective"] > refined["objective"] * (1 + 1e-4)
    assert uniform["t_e"] > refined["t_e"]


# ------------------------------------------------------------------------------ dual-grasp recover
def test_recover_of_a_file_that_is_not_an_mcap_is_one_line_exit_2(tmp_path):
    """A text file given as the bag: one error line naming it, exit code 2, no traceback."""
    bad = tmp_path / "notes.mcap"
    bad.write_text("not a recording\n", encoding="utf-8")
    r = subprocess.run([script("dual-grasp"), "recover", str(bad), "--out", str(tmp_path / "fixed.mcap")],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dual-grasp recover: error: "), r.stderr
    assert str(bad) in lines[0] or bad.name in lines[0], lines[0]


# ------------------------------------------------------------------------------ admittance_node
class Lines:
    """Collects a process's stderr on a thread, so that waiting for a line has a deadline."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self._cv = threading.Condition()
        self._thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self._thread.start()

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stderr:
            with self._cv:
                self.lines.append(line)
                self._cv.notify_all()

    def wait_for(self, match: Callable[[str], bool], timeout: float) -> bool:
        with self._cv:
            return self._cv.wait_for(lambda: any(match(x) for x in self.lines), timeout=timeout)

    def text(self, timeout: float = 10.0) -> str:
        self._thread.join(timeout)
        return "".join(self.lines)




def test_admittance_node_takes_a_plan_and_stops_cleanly_on_sigint(ros, tmp_path):
    """``admittance_node --ros-args -p side:=left`` starts, loads a plan published on /dual_grasp/plan
    (transient local, as the planner does), and on SIGINT commands zero velocity and exits 0."""
    import rclpy
    from builtin_interfaces.msg import Time
    from dual_grasp_msgs.msg import GraspPlan

    from dual_grasp.app.closed_loop import hold_plan
    from dual_grasp.model.scene import load_scene
    from dual_grasp.nodes.convert import plan_to_msg
    from dual_grasp.nodes.interfaces import PLAN_QOS, PLAN_TOPIC

    node = rclpy.create_node("entry_point_probe")
    pub = node.create_publisher(GraspPlan, PLAN_TOPIC, PLAN_QOS)
    plan = hold_plan(load_scene(), np.array([0.6, 0.0, 0.4]), np.zeros(3), 30.0, duration=0.2)
    start = node.get_clock().now().nanoseconds * 1e-9 + 30.0  # well after the pre-squeeze time
    pub.publish(plan_to_msg(plan, Time(sec=int(start), nanosec=int(start % 1 * 1e9))))
    p = subprocess.Popen([script("admittance_node"), "--ros-args", "-p", "side:=left"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    err = Lines(p)
    try:
        loaded = err.wait_for(lambda line: f"plan {plan.motion!r} loaded" in line, timeout=60)
        assert loaded, "no 'plan loaded' within 60 s:\n" + "".join(err.lines)
        p.send_signal(signal.SIGINT)
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
        node.destroy_node()
    text = err.text()
    assert p.returncode == 0, text
    assert "Traceback" not in text, text
    assert "zero velocity commanded (node shutting down)" in text, text
