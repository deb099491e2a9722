"""Robustness row 9 (docs/robustness.md): ``dual-grasp demo`` killed mid-run.

SIGINT (Ctrl-C) and SIGTERM must stop the run and finalise the MCAP, and after SIGKILL the file must
be readable up to its last complete chunk with ``dual-grasp recover``.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rosbags.highlevel import AnyReader  # noqa: E402

from dual_grasp.cli import main as cli_main  # noqa: E402
from dual_grasp.recording.bag import is_finalised  # noqa: E402

PERIOD = 0.002  # s, one simulator step
STATE_PERIOD = 5 * PERIOD  # s, AdmittanceState is published every 5th step (the demo's state_decimation)


class StderrLines:
    """Reads a process's stderr on a thread, so that waiting for a line has a deadline."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self._new = threading.Condition()
        self._thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self._thread.start()

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stderr:
            with self._new:
                self.lines.append(line)
                self._new.notify_all()

    def wait_for(self, match: Callable[[str], bool], timeout: float) -> bool:
        """True once a line matches, False at the deadline."""
        with self._new:
            return self._new.wait_for(lambda: any(match(x) for x in self.lines), timeout=timeout)

    def text(self, timeout: float = 10.0) -> str:
        """All of stderr, after the process has closed it."""
        self._thread.join(timeout)
        assert not self._thread.is_alive(), "stderr still open"
        return "".join(self.lines)


def _demo_until_presqueeze(out: Path) -> tuple[subprocess.Popen, StderrLines]:
    # the ideal profile: readings stamped with the sim time, so the counts below can be taken per 2 ms step
    cmd = [sys.executable, "-m", "dual_grasp.cli", "demo", "--motion", "3d1", "--intervals", "12",
           "--fidelity", "ideal", "--out", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = StderrLines(p)
    # progress lines (not a terminal: one per 10 %)
    if not err.wait_for(lambda line: "presqueeze" in line and "%" in line, timeout=120):
        p.kill()
        p.wait(timeout=10)
        pytest.fail("no pre-squeeze progress within 120 s:\n" + err.text())
    return p, err


def _topics(bag: Path) -> dict[str, int]:
    with AnyReader([bag]) as r:
        return {c.topic: c.msgcount for c in r.connections}


def _messages(bag: Path, topic: str) -> list:
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(connections=conns)]


def _stamp(m: object) -> float:
    return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec


def _stamps(bag: Path, topic: str) -> np.ndarray:
    return np.array([_stamp(m) for m in _messages(bag, topic)])


def _assert_one_per_period(stamps: np.ndarray, period: float, topic: str) -> None:
    """The count is exactly the span over the period, plus one: nothing lost, nothing repeated."""
    assert len(stamps) == round((stamps[-1] - stamps[0]) / period) + 1, topic
    np.testing.assert_allclose(np.diff(stamps), period, atol=1e-6, err_msg=topic)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_row9_signal_mid_demo_finalises_the_bag(tmp_path, sig):
    """The run stops, says at which sim time, and the finalised bag has every step up to then (gapless)
    and then at least the 5 steps after the interruption, whose last commands to both arms are zero."""
    p, reader = _demo_until_presqueeze(tmp_path)
    try:
        time.sleep(0.5)
        p.send_signal(sig)
        p.wait(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    err = reader.text()
    assert p.returncode == 130, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("dual-grasp demo: interrupted at t = "), err
    t_stop = float(last.split("t = ")[1].split()[0])  # s of sim time, to 0.01 s
    bag = tmp_path / "run.mcap"
    assert is_finalised(bag)
    poses = _stamps(bag, "/sim/object_pose")
    _assert_one_per_period(poses, PERIOD, "/sim/object_pose")
    assert len(poses) >= round(t_stop / PERIOD) - 0.005 / PERIOD + 5, (len(poses), t_stop)
    for side in ("left", "right"):
        commands = _messages(bag, f"/{side}/forward_velocity_controller/commands")
        assert list(commands[-1].data) == [0.0] * 6, f"{side} arm not stopped"


def test_row9_sigkill_mid_demo_is_recoverable_to_the_last_chunk(tmp_path, capsys):
    """After SIGKILL, recover gives a gapless prefix of the run: one pose per step and one controller
    state per 5 steps (plus one at each state change), from the first to the last recovered one."""
    p, reader = _demo_until_presqueeze(tmp_path)
    try:
        time.sleep(1.5)  # > the writer's 0.5 s chunk period: closed chunks exist
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    reader.text()
    bag = tmp_path / "run.mcap"
    assert not is_finalised(bag)
    fixed = tmp_path / "fixed.mcap"
    assert cli_main(["recover", str(bag), "--out", str(fixed)]) == 0
    assert "messages recovered" in capsys.readouterr().out
    assert is_finalised(fixed)
    poses = _stamps(fixed, "/sim/object_pose")
    assert len(poses) > 1, "the closed chunks hold steps"
    _assert_one_per_period(poses, PERIOD, "/sim/object_pose")
    states = _messages(fixed, "/left/admittance/state")
    stamps = np.array([_stamp(m) for m in states])
    on_grid = np.isclose(np.round(stamps / STATE_PERIOD) * STATE_PERIOD, stamps, atol=1e-6)
    _assert_one_per_period(stamps[on_grid], STATE_PERIOD, "/left/admittance/state every 5th step")
    for k in np.flatnonzero(~on_grid):  # and in between only on a state change (the first: IDLE -> PRESQUEEZE)
        assert k == 0 or states[k].state != states[k - 1].state, stamps[k]
