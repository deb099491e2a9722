"""``dual-grasp analyze`` on bags synthesised from a plan with known forces and a known palm drift.

The test computes ε (eqs 36-38) and the slip itself from the raw arrays it wrote and compares them
with the report; the analysis runs in a subprocess where rclpy and the ROS message packages cannot
be imported (it must work where no ROS is installed).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dual_grasp.model.kinematics import UR10E_JOINT_NAMES, Arm
from dual_grasp.model.palms import TOOL_MASS
from dual_grasp.model.path import motion_path, rot_xyz
from dual_grasp.model.scene import load_scene
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.recording.bag import BagWriter
from dual_grasp.recording.schemas import message_definition

pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402
from dual_grasp_msgs.msg import AdmittanceState  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from dual_grasp.nodes.convert import plan_to_msg  # noqa: E402

T0_NS = 100_000_000_000  # execution start (plan header.stamp), sim time
DT_NS = 2_000_000
SCALE = {"left": lambda tau: 1.0 + 0.1 * np.sin(2 * np.pi * tau), "right": lambda tau: 1.05 + 0.0 * tau}
NO_ROS = ("import sys\nfor m in ('rclpy', 'geometry_msgs', 'sensor_msgs', 'std_msgs', 'dual_grasp_msgs'):\n"
          "    sys.modules[m] = None\nfrom dual_grasp.cli import main\nsys.exit(main(sys.argv[1:]))\n")


_DTYPES = {"double": np.float64, "float": np.float32, "int32": np.int32, "uint32": np.uint32, "int8": np.int8,
           "uint8": np.uint8, "int64": np.int64, "uint64": np.uint64, "boolean": np.bool_, "octet": np.uint8}
_STORE = get_typestore(Stores.EMPTY)


def _to_rosbags(value, ftype: str):
    """An rclpy message value → the rosbags typestore's (messages built from the recorder's schemas)."""
    inner = ftype[9:-1] if ftype.startswith("sequence<") else ftype.split("[")[0]
    is_seq = ftype.startswith("sequence<") or ftype.endswith("]")
    if "/" in inner:
        pkg, name = inner.split("/")
        typ = f"{pkg}/msg/{name}"
        if typ not in _STORE.types:
            _STORE.register(get_types_from_msg(message_definition(typ), typ))
        conv = lambda m: _STORE.types[typ](**{k: _to_rosbags(getattr(m, k), t)  # noqa: E731
                                             for k, t in m.get_fields_and_field_types().items()})
        return [conv(m) for m in value] if is_seq else conv(value)
    if is_seq and inner in _DTYPES:
        return np.asarray(value, dtype=_DTYPES[inner])
    return list(value) if is_seq else value


def cdr(msg) -> bytes:
    """CDR bytes of an rclpy message, serialized by rosbags (rclpy's serialize_message pads some types)."""
    pkg, name = type(msg).__module__.split(".")[0], type(msg).__name__
    obj = _to_rosbags(msg, f"{pkg}/{name}")
    return bytes(_STORE.serialize_cdr(obj, f"{pkg}/msg/{name}"))


@pytest.fixture(scope="module")
def plan():
    return plan_grasp(load_scene(), motion_path("3d1"), "constant", PlanOptions(intervals=20))


def _interp(t: np.ndarray, ts: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, ts, x[:, k]) for k in range(x.shape[1])], axis=1)


def _stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


PAD_CREEP = 1.2e-3  # m, the left pad's slip on the box over the motion (ground-truth bag)


def synthesize(plan, file: Path, *, ground_truth: bool) -> dict:
    """Write a bag; returns the raw arrays the test uses for its own figures."""
    s, p = plan.samples, plan.params
    stamps = T0_NS + np.arange(-100, int(plan.t_e / 0.002) + 150) * DT_NS
    t = (stamps - T0_NS) * 1e-9
    tau = np.clip(t / plan.t_e, 0.0, 1.0)
    R0b = rot_xyz(_interp(t, s.t, s.theta))
    r = _interp(t, s.t, s.r)
    R0l = R0b @ p.R_bl
    raw: dict = {"t": t, "R0b": R0b, "r": r}
    w = BagWriter(file)
    topics = {"/dual_grasp/plan": "dual_grasp_msgs/msg/GraspPlan"}
    for side in ("left", "right"):
        topics |= {f"/{side}/joint_states": "sensor_msgs/msg/JointState",
                   f"/{side}/force_torque_sensor_broadcaster/wrench": "geometry_msgs/msg/WrenchStamped",
                   f"/{side}/admittance/state": "dual_grasp_msgs/msg/AdmittanceState"}
        if ground_truth:
            topics[f"/sim/{side}/contact_wrench"] = "geometry_msgs/msg/WrenchStamped"
            topics[f"/sim/{side}/pad_pose"] = "geometry_msgs/msg/PoseStamped"
    if ground_truth:
        topics["/sim/object_pose"] = "geometry_msgs/msg/PoseStamped"
    for name, typ in topics.items():
        w.add_topic(name, typ)
    w.write("/dual_grasp/plan", cdr(plan_to_msg(plan, _stamp(T0_NS))), T0_NS - 500 * DT_NS)
    for side in ("left", "right"):
        frames = plan.robots[side]
        arm = Arm(frames.base, frames.tool, side)
        q = _interp(t, s.t, getattr(s, f"q_{side}"))
        qd = _interp(t, s.t, getattr(s, f"qd_{side}")) * ((t >= 0) & (t <= plan.t_e))[:, None]
        if side == "left":  # a known drift of the left palm: joints 2 and 6 creep after the start
            q[:, 1] += 2e-4 * np.clip(t, 0, None)
            q[:, 5] += 3e-3 * np.clip(t, 0, None)
        f_l = _interp(t, s.t, getattr(s, f"f_{side}")) * SCALE[side](tau)[:, None]  # F_l, known
        f0 = np.einsum("nij,nj->ni", R0l, f_l)
        Tp = np.array([arm.fk(qi) for qi in q])
        a = np.gradient(np.gradient(Tp[:, :3, 3], t, axis=0), t, axis=0)
        # environment on tool, palm frame, less what the tool's inertia takes (the sensor sits above the palm)
        ft = -np.einsum("nji,nj->ni", Tp[:, :3, :3], f0 + TOOL_MASS * a)
        raw[side] = {"q": q, "f_l": f_l, "Tp": Tp}
        names = [f"{side}_{j}" for j in UR10E_JOINT_NAMES]
        for k, ns in enumerate(stamps.tolist()):
            js = JointState(name=names, position=q[k].tolist(), velocity=qd[k].tolist())
            js.header.stamp = _stamp(ns)
            w.write(f"/{side}/joint_states", cdr(js), ns)
            m = WrenchStamped()
            m.header.stamp = _stamp(ns)
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = ft[k].tolist()
            w.write(f"/{side}/force_torque_sensor_broadcaster/wrench", cdr(m), ns)
            if ground_truth:
                m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = f0[k].tolist()
                w.write(f"/sim/{side}/contact_wrench", cdr(m), ns)
        for ns, state in ((T0_NS - 200 * DT_NS, "PRESQUEEZE"), (T0_NS, "EXECUTING"),
                          (T0_NS + int(plan.t_e * 1e9) + 2 * DT_NS, "HOLDING")):
            a = AdmittanceState(side=side, state_name=state, reason="test")
            a.header.stamp = _stamp(ns)
            w.write(f"/{side}/admittance/state", cdr(a), ns)
    if ground_truth:
        qx = Rotation.from_matrix(R0b).as_quat()
        for k, ns in enumerate(stamps.tolist()):
            m = PoseStamped()
            m.header.stamp = _stamp(ns)
            m.pose.position.x, m.pose.position.y, m.pose.position.z = r[k].tolist()
            o = m.pose.orientation
            o.x, o.y, o.z, o.w = qx[k].tolist()
            w.write("/sim/object_pose", cdr(m), ns)
        # the pads' contact faces at 100 Hz, as the fake hardware publishes them: 0.1 m off the box centre along
        # its y, the left one sliding PAD_CREEP along the box's x from t = 0 on, the right one stuck
        for side, y in (("left", -0.1), ("right", 0.1)):
            for k in range(0, len(stamps), 5):
                creep = PAD_CREEP * min(max(t[k], 0.0) / plan.t_e, 1.0) if side == "left" else 0.0
                pad = R0b[k] @ np.array([creep, y, 0.0]) + r[k]
                m = PoseStamped()
                m.header.stamp = _stamp(int(stamps[k]))
                m.pose.position.x, m.pose.position.y, m.pose.position.z = pad.tolist()
                o = m.pose.orientation
                o.x, o.y, o.z, o.w = qx[k].tolist()
                w.write(f"/sim/{side}/pad_pose", cdr(m), int(stamps[k]))
    w.close()
    return raw


def _analyze(bag: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", NO_ROS, "analyze", str(bag), "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=120)


def expected_eps(plan, raw: dict, side: str) -> tuple[float, float]:
    m = (raw["t"] >= 0) & (raw["t"] <= plan.t_e)
    exp = np.abs(raw[side]["f_l"][m, 2])
    mod = np.abs(getattr(plan.samples, f"f_{side}")[:, 2])
    return ((exp.max() - mod.max()) / mod.max() * 100, (exp.mean() - mod.mean()) / mod.mean() * 100)


def test_analyze_ground_truth_bag(plan, tmp_path: Path) -> None:
    bag = tmp_path / "run.mcap"
    raw = synthesize(plan, bag, ground_truth=True)
    r = _analyze(bag, tmp_path / "out")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    report = (tmp_path / "out" / "report.md").read_text()
    assert "Table 3" in report and "/sim/left/contact_wrench" in report
    for side in ("left", "right"):
        e_max, e_med = expected_eps(plan, raw, side)
        got = m["palms"][side]
        assert got["source"] == f"/sim/{side}/contact_wrench"
        assert got["eps_max"] == pytest.approx(e_max, abs=1e-6)
        assert got["eps_med"] == pytest.approx(e_med, abs=1e-6)
        assert f"{e_max:+.1f}" in report
    assert m["palms"]["right"]["eps_med"] == pytest.approx(5.0, abs=1e-3)  # constant 1.05 scale
    # slip: palm pose relative to the object, from the test's own FK, against t = 0
    for side in ("left", "right"):
        keep = raw["t"] >= 0
        Tb = np.repeat(np.eye(4)[None], keep.sum(), axis=0)
        Tb[:, :3, :3], Tb[:, :3, 3] = raw["R0b"][keep], raw["r"][keep]
        rel = np.linalg.inv(Tb) @ raw[side]["Tp"][keep]
        d = np.linalg.norm(rel[:, :3, 3] - rel[0, :3, 3], axis=1).max() * 1e3
        dR = np.einsum("ji,njk->nik", rel[0, :3, :3], rel[:, :3, :3])
        ang = np.degrees(np.arccos(np.clip((np.trace(dR, axis1=1, axis2=2) - 1) / 2, -1, 1)).max())
        assert m["palms"][side]["slip_mm"] == pytest.approx(d, rel=1e-3, abs=1e-3)
        assert m["palms"][side]["slip_deg"] == pytest.approx(ang, rel=1e-3, abs=1e-3)
    assert m["palms"]["left"]["slip_deg"] > 0.3 and m["palms"]["right"]["slip_mm"] < 0.05
    # true slip: the recorded pads against the recorded box
    assert m["palms"]["left"]["true_slip_mm"] == pytest.approx(PAD_CREEP * 1e3, rel=1e-6)
    assert m["palms"]["right"]["true_slip_mm"] < 1e-6 and m["palms"]["left"]["true_slip_deg"] < 1e-4
    # friction: forces are scaled plan forces, so the ratio is the plan's |f_T|/(μ|f_N|) (< 1)
    fl = plan.samples.f_left
    ratio_plan = np.max(np.hypot(fl[:, 0], fl[:, 1]) / (plan.params.mu * np.abs(fl[:, 2])))
    assert m["palms"]["left"]["friction_max"] == pytest.approx(ratio_plan, rel=0.02)
    assert m["palms"]["left"]["outside_cone"] == 0
    # Table 1 achieved from the ground-truth pose against the plan's maxima
    p = m["planned"]
    assert m["kinematics_source"] == "/sim/object_pose"
    assert m["rd_max"] == pytest.approx(p["rd_max"], rel=0.03)
    assert m["omega_max"] == pytest.approx(p["omega_max"], rel=0.03, abs=0.02)
    assert m["rdd_max"] == pytest.approx(p["rdd_max"], rel=0.1)
    assert m["t_e_achieved"] == pytest.approx(plan.t_e + 0.004, abs=1e-6)
    assert [x[2] for x in m["transitions"] if x[1] == "left"] == ["PRESQUEEZE", "EXECUTING", "HOLDING"]
    # one verdict, the same in metrics.json, at the top of report.md and printed
    v = m["verdict"]
    assert v["held"] is True and v["text"].startswith("box held: yes (")
    assert report.splitlines()[2] == "**Box held: yes** — " + "; ".join(v["reasons"]) + "."
    assert v["text"] in r.stdout.splitlines()
    assert m["slip_flags"] == {side: {"onsets": 0, "flagged_s": 0.0, "first_t": None} for side in ("left", "right")}
    assert "controller slip flag (its F/T friction estimate, not ground truth): left never set" in report
    for k in ("palm_forces", "net_force", "joint_ratios"):
        f = f"3d1_constant_{plan.params.friction_model}_{k}.png"
        assert (tmp_path / "out" / f).stat().st_size > 10_000


def test_analyze_ft_only_bag_with_plan_file(plan, tmp_path: Path) -> None:
    """No simulator topics: forces from the F/T wrench via FK, F_l from the planned orientation."""
    bag = tmp_path / "ft.mcap"
    raw = synthesize(plan, bag, ground_truth=False)
    plan_file = tmp_path / "plan.json"
    plan.write_json(plan_file)
    r = _analyze(bag, tmp_path / "out", "--plan", str(plan_file))
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["kinematics_source"] == "plan" and m["plan_source"] == "--plan"
    for side in ("left", "right"):
        e_max, e_med = expected_eps(plan, raw, side)
        assert m["palms"][side]["source"] == f"/{side}/force_torque_sensor_broadcaster/wrench"
        # the tool's inertia is added back at the palm acceleration the analysis differentiates from the joint
        # states (Savitzky-Golay) and the test by central differences: left out, eps_max would be 0.12 % off
        assert m["palms"][side]["eps_max"] == pytest.approx(e_max, abs=2e-3)
        assert m["palms"][side]["eps_med"] == pytest.approx(e_med, abs=2e-3)
        assert m["palms"][side]["slip_mm"] is None
    msk = (raw["t"] >= 0) & (raw["t"] <= plan.t_e)
    model = _interp(raw["t"][msk], plan.samples.t, plan.samples.f_left + plan.samples.f_right)
    err = raw["left"]["f_l"][msk] + raw["right"]["f_l"][msk] - model
    assert m["net_force_rms"] == pytest.approx(np.sqrt(np.mean(err**2, axis=0)).tolist(), abs=1e-4)
    assert m["verdict"]["held"] is True
    assert "palm-to-box motion not checked (no object pose recorded)" in m["verdict"]["reasons"]


def test_analyze_tool_mass_sets_the_inertia_added_back(plan, tmp_path: Path) -> None:
    """``--tool-mass 0`` leaves the synthesized tool inertia in the F/T forces; a negative mass is a one-line error."""
    bag = tmp_path / "ft.mcap"
    raw = synthesize(plan, bag, ground_truth=False)
    plan_file = tmp_path / "plan.json"
    plan.write_json(plan_file)
    r = _analyze(bag, tmp_path / "out", "--plan", str(plan_file), "--tool-mass", "0")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    e_max, _ = expected_eps(plan, raw, "left")
    assert abs(m["palms"]["left"]["eps_max"] - e_max) > 0.05, "the tool's inertia is left in the forces"
    r = _analyze(bag, tmp_path / "bad", "--plan", str(plan_file), "--tool-mass", "-1")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--tool-mass" in r.stderr


def test_analyze_bad_input_one_line_exit_2(tmp_path: Path) -> None:
    r = _analyze(tmp_path / "missing.mcap", tmp_path / "out")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "missing.mcap" in r.stderr
    empty = tmp_path / "empty.mcap"
    BagWriter(empty).close()
    r = _analyze(empty, tmp_path / "out")
    assert r.returncode == 2 and "--plan" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_recorded_plan_is_read_as_msg_to_plan_reads_it(plan, tmp_path: Path) -> None:
    """One reader (recording.plan_msg) for rclpy and rosbags messages: exact round trip, the same errors."""
    from dual_grasp.analysis.run import load_run

    good = tmp_path / "good.mcap"
    w = BagWriter(good)
    w.add_topic("/dual_grasp/plan", "dual_grasp_msgs/msg/GraspPlan")
    w.write("/dual_grasp/plan", cdr(plan_to_msg(plan, _stamp(T0_NS))), T0_NS)
    w.close()
    got = load_run(good).plan
    for k in ("t", "theta", "q_left", "qd_right", "f_left", "t_right_N"):
        assert np.array_equal(getattr(got.samples, k), getattr(plan.samples, k)), k
    msg = plan_to_msg(plan, _stamp(T0_NS))
    msg.left_trajectory.joint_names = msg.left_trajectory.joint_names[:5]
    bad = tmp_path / "bad.mcap"
    w = BagWriter(bad)
    w.add_topic("/dual_grasp/plan", "dual_grasp_msgs/msg/GraspPlan")
    w.write("/dual_grasp/plan", cdr(msg), T0_NS)
    w.close()
    r = _analyze(bad, tmp_path / "out")
    assert r.returncode == 2 and "left_trajectory.joint_names: must name 6 joints, got 5" in r.stderr, r.stderr


def test_object_kinematics_known_motion() -> None:
    """Savitzky-Golay |ṙ|, |r̈|, |ω|, |ω̇| of a pose with known rates: r = (0.1t², 0, 0), R = Rz(1.5t + 0.2t²)·Rx(0.3)."""
    from dual_grasp.analysis.run import object_kinematics

    t = np.arange(0.0, 2.0, 0.002)
    T = np.repeat(np.eye(4)[None], len(t), axis=0)
    T[:, 0, 3] = 0.1 * t**2
    Rx = Rotation.from_euler("x", 0.3).as_matrix()
    T[:, :3, :3] = Rotation.from_euler("z", (1.5 * t + 0.2 * t**2)[:, None]).as_matrix() @ Rx
    k = object_kinematics(t, T)
    inner = slice(50, -50)
    assert np.allclose(k["rd"][inner], 0.2 * k["t"][inner], atol=1e-6)
    assert np.allclose(k["rdd"][inner], 0.2, atol=1e-6)
    assert np.allclose(k["omega"][inner], 1.5 + 0.4 * k["t"][inner], atol=1e-5)
    assert np.allclose(k["omegad"][inner], 0.4, atol=1e-3)
