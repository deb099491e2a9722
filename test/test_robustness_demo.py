"""Robustness row 9 (issue 7, docs/robustness.md): ``dual-grasp demo`` killed mid-run.

SIGINT (Ctrl-C) and SIGTERM must stop the run and finalise the MCAP, and after SIGKILL the file must
be readable up to its last complete chunk with ``dual-grasp recover``.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from rosbags.highlevel import AnyReader  # noqa: E402

from dual_grasp.cli import main as cli_main  # noqa: E402
from dual_grasp.recording.bag import is_finalised  # noqa: E402


def _demo_until_presqueeze(out: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "dual_grasp.cli", "demo", "--motion", "3d1", "--intervals", "12", "--out", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    for line in p.stderr:  # progress lines (not a terminal: one per 10 %)
        if "presqueeze" in line and "%" in line or time.monotonic() > deadline:
            break
    return p


def _topics(bag: Path) -> dict[str, int]:
    with AnyReader([bag]) as r:
        return {c.topic: c.msgcount for c in r.connections}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_row9_signal_mid_demo_finalises_the_bag(tmp_path, sig):
    p = _demo_until_presqueeze(tmp_path)
    try:
        time.sleep(0.5)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith("dual-grasp demo: interrupted at t = "), err
    bag = tmp_path / "run.mcap"
    assert is_finalised(bag) and _topics(bag)["/sim/object_pose"] > 0


def test_row9_sigkill_mid_demo_is_recoverable_to_the_last_chunk(tmp_path, capsys):
    p = _demo_until_presqueeze(tmp_path)
    try:
        time.sleep(1.5)  # > the writer's 0.5 s chunk period: closed chunks exist
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    bag = tmp_path / "run.mcap"
    assert not is_finalised(bag)
    fixed = tmp_path / "fixed.mcap"
    assert cli_main(["recover", str(bag), "--out", str(fixed)]) == 0
    assert "messages recovered" in capsys.readouterr().out
    assert is_finalised(fixed)
    counts = _topics(fixed)
    assert counts["/sim/object_pose"] > 0 and counts["/left/admittance/state"] > 0
