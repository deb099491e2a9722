"""``dual-grasp demo`` through its console script, as a user runs it: the summary it prints, the files it
says it wrote, the video of ``--video``, and ``--realtime --processes``.

Short runs: the 3d1 motion planned with 12 intervals, 0.1 s of hold. Every wait has a deadline.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import offscreen_gl_missing
from mcap.reader import make_reader

pytest.importorskip("rclpy")

BIN = Path(sys.executable).parent
FAST = ["--motion", "3d1", "--intervals", "12", "--hold", "0.1"]
VIDEO_FPS = 25.0  # frames per s of sim time (docs: demo --video)
DEADLINE = 240.0  # s per demo run


def _demo(out: Path, *extra: str) -> subprocess.CompletedProcess:
    exe = BIN / "dual-grasp"
    assert exe.is_file(), f"console script dual-grasp not installed beside {sys.executable}"
    return subprocess.run([str(exe), "demo", *FAST, "--out", str(out), *extra], capture_output=True, text=True,
                          timeout=DEADLINE, cwd=out.parent)


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    """One lockstep demo in one process; with --video wherever the GL library is installed."""
    out = tmp_path_factory.mktemp("demo") / "run"
    video = [] if offscreen_gl_missing() else ["--video"]
    return out, _demo(out, *video)


def _written(stdout: str, out: Path) -> list[Path]:
    """The files the demo says it wrote: 'wrote A, B, C' and then one indented name per line."""
    lines = stdout.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("wrote "))
    files = [Path(f) for f in lines[k][len("wrote "):].split(", ")]
    for line in lines[k + 1:]:
        if not line.startswith("  "):
            break
        files.append(out / line.strip().split(":")[0])
    return files


def test_demo_prints_the_tables_and_wrote_what_it_says(lockstep_run):
    """Exit 0; the summary has the run's Table 1, Table 2 and Table 3 rows (a row per palm), and every
    file named in 'wrote ...' exists: the plan, the bag, the report and the plots."""
    out, r = lockstep_run
    assert r.returncode == 0, r.stderr[-3000:]
    lines = r.stdout.splitlines()
    for table in ("Table 1", "Table 2", "Table 3"):
        assert sum(line.startswith(table) for line in lines) == 1, (table, r.stdout)
    k = next(i for i, line in enumerate(lines) if line.startswith("Table 3"))
    assert [lines[k + 1].split()[0], lines[k + 2].split()[0]] == ["left", "right"], r.stdout
    files = _written(r.stdout, out)
    assert {f.name for f in files} >= {"plan.json", "run.mcap", "report.md"}
    assert sum(f.suffix == ".png" for f in files) >= 1, files
    missing = [f for f in files if not f.is_file()]
    assert not missing, missing


def test_demo_video_has_one_frame_per_period_of_the_run(lockstep_run):
    """--video: run.mp4 is a valid MP4 with the frames and size the demo reports, covering at least the
    recorded run (pre-squeeze, execution and hold) at 25 frames per sim second."""
    if (missing := offscreen_gl_missing()) is not None:
        pytest.skip(missing)
    imageio = pytest.importorskip("imageio.v2")
    out, r = lockstep_run
    assert r.returncode == 0, r.stderr[-3000:]
    line = next(x for x in r.stdout.splitlines() if x.strip().startswith("run.mp4:"))
    words = line.split()
    frames, (width, height) = int(words[1]), map(int, words[3].split("×"))
    video = out / "run.mp4"
    assert video.read_bytes()[4:8] == b"ftyp"
    reader = imageio.get_reader(video)
    try:
        assert reader.count_frames() == frames
        assert reader.get_meta_data()["fps"] == pytest.approx(VIDEO_FPS)
        assert reader.get_data(0).shape == (height, width, 3)
    finally:
        reader.close()
    plan = json.loads((out / "plan.json").read_text(encoding="utf-8"))
    params = yaml.safe_load((out / "params.yaml").read_text(encoding="utf-8"))
    recorded = params["planner_node"]["ros__parameters"]["start_delay"] + plan["t_e"] + 0.1
    assert frames >= recorded * VIDEO_FPS, (frames, recorded)


def test_demo_realtime_processes_runs_and_its_verdict_is_its_exit_code(tmp_path):
    """--realtime --processes: every node its own process on the wall clock. It runs to the end, records every
    node's log and the bag, and its exit code is its verdict: 0 with metrics.json's ``verdict.held`` true, 3
    with it false and the reasons printed. Whether the box is held here depends on the host's scheduling (on
    this VM the simulator's loop sees 10-80 ms host stalls, and a controller aborts on a 20 ms silence), so the
    hold rate is measured by benchmarks/demo_bench.py, not asserted; the lockstep runs assert the hold."""
    out = tmp_path / "rt"
    r = _demo(out, "--realtime", "--processes")
    assert r.returncode in (0, 3), r.stdout[-2000:] + r.stderr[-2000:]
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["verdict"]["held"] == (r.returncode == 0), m["verdict"]
    assert m["verdict"]["text"] in r.stdout
    assert set(m["palms"]) == {"left", "right"} and all(q["samples"] > 0 for q in m["palms"].values())
    assert (out / "run.mcap").is_file() and len(list((out / "logs").glob("*.log"))) == 5


def test_demo_kill_fault_kills_one_controller_and_the_run_still_ends(tmp_path):
    """--fault kill:left@1.0 with --realtime --processes: the demo SIGKILLs admittance_left 1 s into the plan and
    says so; the run goes on to its end (the killed node is not a failure of the demo) and is judged as usual.
    (What the other controller then does is the controllers' job: the left arm keeps its last command.)"""
    out = tmp_path / "kill"
    r = _demo(out, "--realtime", "--processes", "--fault", "kill:left@1.0")
    assert r.returncode in (0, 3), r.stdout[-2000:] + r.stderr[-2000:]
    assert "fault kill:left@1: admittance_left killed (SIGKILL) at t = " in r.stderr
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["verdict"]["held"] == (r.returncode == 0)



def test_demo_pause_fault_stops_both_controllers_together_and_at_most_one_arm_is_stopped(tmp_path):
    """--fault pause:left@1+30ms --fault pause:right@1+30ms: both controllers SIGSTOPped together and continued
    together, as a host that starves both. Whatever they then find, they must not stop each other's arms (each
    arm braking on its own lets the box fall): at most one of them calls the other's hand_back_control, and the
    box is between the palms at the end."""
    out = tmp_path / "pause"
    r = _demo(out, "--realtime", "--processes", "--fault", "pause:left@1+30ms", "--fault", "pause:right@1+30ms")
    assert r.returncode in (0, 3), r.stdout[-2000:] + r.stderr[-2000:]
    names = "admittance_left, admittance_right"
    assert f"pause:left@1+30ms, pause:right@1+30ms: {names} paused (SIGSTOP) at t = " in r.stderr
    assert f"pause:left@1+30ms, pause:right@1+30ms: {names} continued (SIGCONT) after " in r.stderr
    calls = [side for side in ("left", "right")
             if re.search(r"controller silent: called \S+ to stop its arm",
                          (out / "logs" / f"admittance_{side}.log").read_text(encoding="utf-8"))]
    assert len(calls) <= 1, calls
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert m["verdict"]["held"] == (r.returncode == 0)
    said = [line for side in ("left", "right")
            for line in (out / "logs" / f"admittance_{side}.log").read_text(encoding="utf-8").splitlines()
            if line.startswith(("[WARN]", "[ERROR]")) or "STOPPING" in line or "HOLDING" in line]
    slips = {side: round(q["slip_mm"], 2) for side, q in m["palms"].items()}
    assert max(slips.values()) < 5.0, f"{slips}; {m['verdict']['text']}; the controllers said:\n" + "\n".join(said)


def test_demo_pause_and_kill_need_realtime_processes(tmp_path):
    for kind in ("kill:left@1", "pause:left@1+30ms"):
        r = _demo(tmp_path / "x", "--fault", kind)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert f"error: --fault: {kind.split(':')[0]} needs --realtime --processes" in r.stderr, r.stderr


def test_demo_across_processes_ends_when_the_simulator_hangs(tmp_path):
    """A simulator that is alive but silent (SIGSTOP once it has the plan, as a hung process) ends the run within
    SILENT_RUN s: one line naming it, exit 2, the recording finalised, every node stopped. Before, the
    execution's deadline was computed from the realtime stamps (about 10^10 s) and the demo waited for ever."""
    out = tmp_path / "hung"
    exe = BIN / "dual-grasp"
    demo = subprocess.Popen([str(exe), "demo", *FAST, "--realtime", "--processes", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        # the simulator has the plan (whatever the controllers then do on this host, its silence is what counts)
        log, end = out / "logs" / "fake_hardware_node.log", time.monotonic() + DEADLINE
        while not (log.is_file() and "the support lets go" in log.read_text(encoding="utf-8")):
            assert demo.poll() is None and time.monotonic() < end, "the simulator never got the plan"
            time.sleep(0.05)
        sim = subprocess.run(["pgrep", "-P", str(demo.pid), "-f", "fake_hardware_node"], capture_output=True,
                             text=True, check=True).stdout.split()
        assert len(sim) == 1, sim
        t_stop = time.monotonic()
        os.kill(int(sim[0]), signal.SIGSTOP)
        _, err = demo.communicate(timeout=DEADLINE)
    finally:
        if demo.poll() is None:
            demo.kill()
    assert demo.returncode == 2, err[-2000:]
    line = [x for x in err.splitlines() if "no controller state for 10 s" in x]
    assert len(line) == 1 and "the simulator or a controller hangs" in line[0], err[-2000:]
    assert time.monotonic() - t_stop < DEADLINE
    with open(out / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0
    # no node left running (each has the run's params file on its command line)
    assert subprocess.run(["pgrep", "-f", str(out / "params.yaml")], capture_output=True).returncode == 1
