"""``dual-grasp demo`` end to end: in one process (lockstep and realtime) and as processes.

Interrupting a run (SIGINT, SIGTERM, SIGKILL) is tested in test_robustness_demo.py. Short runs: the
3d1 motion planned with 20 intervals, 0.2-0.3 s of hold. The in-process run's bag is read with
rosbags and its ε (eqs 36-37) and slip are recomputed here from the raw messages.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
pytest.importorskip("dual_grasp_msgs")

from rosbags.highlevel import AnyReader  # noqa: E402

from dual_grasp.app.demo import DemoOptions, run_demo  # noqa: E402
from dual_grasp.cli import main as cli_main  # noqa: E402
from dual_grasp.model.kinematics import Arm  # noqa: E402
from dual_grasp.model.plan import Plan  # noqa: E402

FAST = dict(motion="3d1", intervals=20)
HOLD = 0.3  # s, of the in-process lockstep run
PERIOD = 0.002  # s, the fake hardware's step
TOPICS = {"/clock", "/dual_grasp/plan", "/sim/object_pose"} | {
    f"/{s}/{t}" for s in ("left", "right") for t in
    ("joint_states", "force_torque_sensor_broadcaster/wrench", "forward_velocity_controller/commands",
     "admittance/state", "io_and_status_controller/robot_program_running",
     "speed_scaling_state_broadcaster/speed_scaling")} | {
    f"/sim/{s}/{t}" for s in ("left", "right") for t in ("contact_wrench", "pad_pose")}


def _stamp(m) -> float:
    return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec


def _read(bag: Path) -> tuple[dict[str, list], dict[str, list[int]]]:
    msgs: dict[str, list] = {}
    logs: dict[str, list[int]] = {}
    with AnyReader([bag]) as r:
        for conn, t, raw in r.messages(connections=[c for c in r.connections if c.topic in TOPICS]):
            msgs.setdefault(conn.topic, []).append(r.deserialize(raw, conn.msgtype))
            logs.setdefault(conn.topic, []).append(t)
    return msgs, logs


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    """The in-process demo on the ideal profile: both arms stamp their readings with the sim time, so the
    reference calculations below can match messages of different topics by stamp (the ur10e profile's runs
    are tested through the console script, test_entry_points_demo.py, and by hand, test_by_hand.py)."""
    return run_demo(DemoOptions(out=tmp_path_factory.mktemp("demo"), hold=HOLD, fidelity="ideal", **FAST))


def test_in_process_bag_has_every_topic_in_order(in_process):
    res = in_process
    assert res.report.is_file() and res.plots and res.plan_file.is_file()
    assert {k: res.recorded.get(k) for k in res.published} == res.published  # nothing lost
    msgs, logs = _read(res.bag)
    assert set(msgs) == TOPICS
    for topic, t in logs.items():
        assert np.all(np.diff(t) >= 0), topic  # log times monotone
    for topic in ("/sim/object_pose", "/sim/left/contact_wrench", "/left/joint_states"):
        assert np.all(np.diff([_stamp(m) for m in msgs[topic]]) > 0), topic  # one message per step
    assert res.metrics.aborts == 0


def _expected_steps(out: Path, plan: Plan, hold: float) -> int:
    """2 ms steps from the plan's stamping to the first step at or after s = 1 plus the hold: the
    start delay (params.yaml the demo wrote for the planner), t_e (plan.json) and the hold."""
    params = yaml.safe_load((out / "params.yaml").read_text(encoding="utf-8"))
    start_delay = params["planner_node"]["ros__parameters"]["start_delay"]
    return math.ceil(round((start_delay + plan.t_e + hold) / PERIOD, 6))


def _assert_gapless(stamps: list[float], count: int, topic: str) -> None:
    """``count`` messages, one per 2 ms step: no step lost, none repeated."""
    assert len(stamps) == count, topic
    np.testing.assert_allclose(np.diff(stamps), PERIOD, atol=1e-6, err_msg=topic)


def test_in_process_lockstep_records_exactly_one_message_per_step(in_process):
    """Every ground-truth topic has one message per 2 ms step of pre-squeeze, execution and hold."""
    res = in_process
    count = _expected_steps(res.out, Plan.read_json(res.plan_file), HOLD)
    msgs, _ = _read(res.bag)
    for topic in ("/sim/object_pose", "/sim/left/contact_wrench", "/sim/right/contact_wrench"):
        _assert_gapless([_stamp(m) for m in msgs[topic]], count, topic)
    assert res.recorded["/clock"] == count


def test_in_process_realtime_is_paced_by_the_wall_clock_and_completes(tmp_path):
    """--realtime in one process: the fake hardware's spin() steps every node's callbacks between
    deadlines, through execution, hold and release. How closely it keeps the wall clock, and whether one
    thread keeps up with every callback of every node (no message lost, no controller abort), depends on the
    host: benchmarks/timing_bench.py and benchmarks/demo_bench.py measure it."""
    hold = 0.2
    res = run_demo(DemoOptions(out=tmp_path, hold=hold, realtime=True, **FAST))
    assert res.report.is_file() and (tmp_path / "metrics.json").is_file()
    msgs, _ = _read(res.bag)
    poses = np.array([_stamp(m) for m in msgs["/sim/object_pose"]])
    steps = np.diff(poses) / PERIOD
    # sim time in whole 2 ms steps (float stamps near 1.8e9 s resolve ~0.2 µs)
    assert np.all(steps > 0.99) and np.allclose(steps, np.round(steps), atol=1e-3)
    t_start = _stamp(msgs["/dual_grasp/plan"][-1])
    assert poses[-1] >= t_start + res.t_e + hold - 1e-6, "ran through the execution and the hold"


def test_analyze_reproduces_eps_and_slip_from_raw_messages(in_process, tmp_path):
    res = in_process
    assert cli_main(["analyze", str(res.bag), "--out", str(tmp_path)]) == 0
    msgs, _ = _read(res.bag)
    plan = Plan.read_json(res.plan_file)
    t0 = _stamp(msgs["/dual_grasp/plan"][-1])
    pose_t = np.array([_stamp(m) for m in msgs["/sim/object_pose"]]) - t0
    R_0b, p_0b = {}, {}
    for t, m in zip(pose_t, msgs["/sim/object_pose"], strict=True):
        q = m.pose.orientation
        x, y, z, w = q.x, q.y, q.z, q.w
        R_0b[round(t, 4)] = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        p_0b[round(t, 4)] = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
    for side in ("left", "right"):
        fn = []
        for m in msgs[f"/sim/{side}/contact_wrench"]:
            t = round(_stamp(m) - t0, 4)
            if 0.0 <= t <= plan.t_e:
                f0 = np.array([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z])
                fn.append(abs((R_0b[t] @ plan.params.R_bl)[:, 2] @ f0))
        f_mod = np.abs(getattr(plan.samples, f"f_{side}")[:, 2])
        eps_max = (max(fn) - f_mod.max()) / f_mod.max() * 100
        eps_med = (np.mean(fn) - f_mod.mean()) / f_mod.mean() * 100
        q = res.metrics.palms[side]
        assert q.eps_max == pytest.approx(eps_max, abs=0.05) and q.eps_med == pytest.approx(eps_med, abs=0.05)
        assert abs(q.eps_med) < 3.0 and abs(q.eps_max) < 10.0
        arm = Arm(plan.robots[side].base, plan.robots[side].tool, side)
        rel = []
        for m in msgs[f"/{side}/joint_states"]:
            t = round(_stamp(m) - t0, 4)
            if t >= 0.0 and t in R_0b:
                T_b = np.eye(4)
                T_b[:3, :3], T_b[:3, 3] = R_0b[t], p_0b[t]
                rel.append(np.linalg.inv(T_b) @ arm.fk(np.asarray(m.position[:6])))
        d_mm = max(np.linalg.norm(r[:3, 3] - rel[0][:3, 3]) for r in rel) * 1e3
        d_deg = max(np.degrees(np.arccos(np.clip(0.5 * (np.trace(rel[0][:3, :3].T @ r[:3, :3]) - 1), -1, 1)))
                    for r in rel)
        assert q.slip_mm == pytest.approx(d_mm, abs=0.02) and q.slip_deg == pytest.approx(d_deg, abs=0.02)


def test_processes_execute_a_plan_over_dds(tmp_path):
    """Each node its own process, lockstep over DDS: the recorder (started before the plan, stopped after the
    hold) has one ground-truth message per step from its first to its last, and every controller topic."""
    hold = 0.2
    res = run_demo(DemoOptions(out=tmp_path, hold=hold, processes=True, **FAST))
    assert res.metrics.aborts == 0 and len(res.metrics.palms) == 2
    assert all(abs(q.eps_med) < 3.0 for q in res.metrics.palms.values())
    assert set(TOPICS) <= set(res.recorded), set(TOPICS) - set(res.recorded)
    msgs, _ = _read(res.bag)
    t_end = _stamp(msgs["/dual_grasp/plan"][-1]) + res.t_e + hold  # the simulator steps before the plan too
    for topic in ("/sim/object_pose", "/sim/left/contact_wrench", "/sim/right/contact_wrench"):
        stamps = [_stamp(m) for m in msgs[topic]]
        _assert_gapless(stamps, round((stamps[-1] - stamps[0]) / PERIOD) + 1, topic)
        assert stamps[-1] >= t_end - 1e-6, (topic, stamps[-1], t_end)  # through the hold
    logs = sorted((tmp_path / "logs").glob("*.log"))
    assert len(logs) == 5


def test_bad_input_is_one_line_exit_2(tmp_path, capsys):
    assert cli_main(["demo", "--path", str(tmp_path / "missing.yaml"), "--out", str(tmp_path)]) == 2
    assert cli_main(["demo", "--motion", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("dual-grasp demo: error:") for e in err)
