"""Robustness rows 1-4 and 12 (docs/robustness.md): bad files and impossible requests.

Every case goes through the entry point a user runs, ``dual-grasp plan`` (``cli.main``, and
once the installed console script as a subprocess), with the real loaders and planner: exit
code 2, exactly one line on stderr naming the key and what to change, and no plan written.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path as FsPath

import pytest
import yaml

from dual_grasp.cli import main as cli_main
from dual_grasp.errors import ConfigError, PhysicsError, ReachabilityError
from dual_grasp.model.path import Path, load_path
from dual_grasp.model.scene import load_scene, scene_from_dict
from dual_grasp.planning import PlanOptions, plan_grasp
from dual_grasp.resources import config_path

GOOD_PATH = {
    "name": "bad", "degree": 2,
    "position_control_points": [[0.6, 0.0, 0.4], [0.6, 0.05, 0.45], [0.6, 0.1, 0.5], [0.6, 0.1, 0.55]],
    "angle_control_points": [[0.0, 0.0, 0.0]] * 4,
}  # fmt: skip


def _scene_dict() -> dict:
    return yaml.safe_load(config_path("scene.yaml").read_text(encoding="utf-8"))


def _write(tmp_path: FsPath, name: str, data: object) -> FsPath:
    f = tmp_path / name
    f.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return f


def _plan_cli(capsys: pytest.CaptureFixture[str], tmp_path: FsPath, *args: str) -> tuple[int, str]:
    """Run ``dual-grasp plan ARGS --out plan.json``: exit code and the single stderr line."""
    out = tmp_path / "plan.json"
    code = cli_main(["plan", *args, "--out", str(out)])
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    assert not out.exists(), "a failed plan must not leave a file behind"
    return code, err[0]


def _path_with(**changes: object) -> dict:
    d = {**GOOD_PATH, **changes}
    return {k: v for k, v in d.items() if v is not _DELETE}


_DELETE = object()

# (path YAML, key the message names, words saying what to change)
BAD_PATHS = {
    "missing key": (_path_with(degree=_DELETE), "degree", "add it"),
    "wrong type": (_path_with(degree="four"), "degree", "integer"),
    "NaN": (_path_with(position_control_points=[[0.6, 0, 0.4], [float("nan"), 0, 0], [0, 0, 0], [0, 0, 0]]),
            "position_control_points[1]", "finite"),
    "inf": (_path_with(angle_control_points=[[0, 0, 0], [0, float("inf"), 0], [0, 0, 0], [0, 0, 0]]),
            "angle_control_points[1]", "finite"),
    "unequal counts": (_path_with(angle_control_points=[[0, 0, 0]] * 3), "angle_control_points", "same count"),
    "degree too high": (_path_with(degree=4), "degree", "lower the degree or add control points"),
    "non-monotone knots": (_path_with(degree=1, knots=[0, 0, 0.7, 0.3, 1, 1]), "knots",
                           "must be non-decreasing; sort them"),
    "unknown key": (_path_with(colour="red"), "colour", "allowed:"),
    "not a mapping": ([1, 2, 3], "", "must be a mapping"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_PATHS))
def test_row1_bad_path_yaml_is_one_line_exit_2(case, tmp_path, capsys):
    data, key, hint = BAD_PATHS[case]
    bad = _write(tmp_path, "bad.yaml", data)
    code, line = _plan_cli(capsys, tmp_path, "--path", str(bad), "--intervals", "8")
    assert code == 2
    assert line.startswith("dual-grasp plan: error: ")
    assert f"{key}:" in line or str(bad) in line, line
    assert hint in line, line


# (scene change as a function of the YAML dict, key the message names, what to change)
BAD_SCENES = {
    "missing key": (lambda d: d["box"].pop("mass"), "box.mass", "add it"),
    "wrong type": (lambda d: d["box"].update(mass="heavy"), "box.mass", "must be a number"),
    "NaN": (lambda d: d["friction"].update(mu=float("nan")), "friction.mu", "finite"),
    "inf": (lambda d: d.update(gravity=float("inf")), "gravity", "finite"),
    "unknown key": (lambda d: d["box"].update(colour="brown"), "box.colour", "allowed here"),
    "short vector": (lambda d: d["limits"].update(qd_max=[1.0, 1.0]), "limits.qd_max", "6 numbers"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_SCENES))
def test_row1_bad_scene_yaml_is_one_line_exit_2(case, tmp_path, capsys):
    change, key, hint = BAD_SCENES[case]
    d = _scene_dict()
    change(d)
    bad = _write(tmp_path, "scene.yaml", d)
    code, line = _plan_cli(capsys, tmp_path, "--motion", "3d1", "--scene", str(bad), "--intervals", "8")
    assert code == 2 and f"{key}:" in line and hint in line, line


def test_row1_console_script_subprocess(tmp_path):
    bad = _write(tmp_path, "bad.yaml", _path_with(degree=_DELETE))
    exe = FsPath(sys.executable).with_name("dual-grasp")
    proc = subprocess.run([str(exe), "plan", "--path", str(bad), "--out", str(tmp_path / "p.json")],
                          capture_output=True, text=True, timeout=120, env=os.environ.copy())
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [f"dual-grasp plan: error: degree: missing key in {bad}; "
                                        "add it (config/paths/*.yaml show the format)"]


# (scene change, error type, key or quantity named, the bound it states)
IMPOSSIBLE = {
    "fp_max below static minimum": ({"limits": {"fp_max": 20.0}}, PhysicsError, "limits.fp_max", "27.9 N"),
    "mu = 0": ({"friction": {"mu": 0.0}}, ConfigError, "friction.mu", "with μ ≤ 0 no squeeze"),
    "mu < 0": ({"friction": {"mu": -0.3}}, ConfigError, "friction.mu", "must be > 0"),
    "mass = 0": ({"box": {"mass": 0.0}}, ConfigError, "box.mass", "weight m_b·g"),
    "mass < 0": ({"box": {"mass": -2.0}}, ConfigError, "box.mass", "must be > 0"),
    "contact radius = 0": ({"contact": {"radius": 0.0}}, ConfigError, "contact.radius", "μ_t* = (2/3)·μ*·R"),
    "e_x beyond the palm": ({"box": {"com_offset": [0.08, 0.0]}}, ConfigError, "box.com_offset",
                            "keep |offset| + contact.radius <= 0.100 m"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(IMPOSSIBLE))
def test_row2_physically_impossible_request_explains_the_bound(case, tmp_path, capsys):
    change, exc_type, key, bound = IMPOSSIBLE[case]
    d = _scene_dict()
    for section, values in change.items():
        d[section].update(values)
    with pytest.raises(exc_type) as err:
        plan_grasp(scene_from_dict(d), Path.from_dict(GOOD_PATH), "variable", PlanOptions(intervals=8))
    msg = str(err.value)
    assert key in msg and bound in msg and "\n" not in msg, msg
    code, line = _plan_cli(capsys, tmp_path, "--path", str(_write(tmp_path, "p.yaml", GOOD_PATH)),
                           "--scene", str(_write(tmp_path, "s.yaml", d)), "--intervals", "8")
    assert code == 2 and msg in line


UNREACHABLE = {
    "out of reach": ([[0.6, 0.0, 0.4], [1.5, 0.0, 1.5], [2.5, 0.0, 2.5]], "out of reach"),
    "through a singularity": ([[0.6, 0.0, 0.4], [0.6, 0.0, 0.9], [0.6, 0.0, 1.6]], "near singularity"),
}


@pytest.mark.parametrize("case", list(UNREACHABLE))
def test_row3_unreachable_path_names_robot_s_and_pose(case, tmp_path, capsys):
    points, what = UNREACHABLE[case]
    d = {"name": "far", "degree": 2, "position_control_points": points, "angle_control_points": [[0, 0, 0]] * 3}
    with pytest.raises(ReachabilityError) as err:
        plan_grasp(load_scene(), Path.from_dict(d), "variable", PlanOptions(intervals=8))
    e = err.value
    assert e.robot in ("left", "right") and 0.0 <= e.s <= 1.0
    msg = str(e)
    assert msg.startswith(f"{e.robot} robot at s = {e.s:.3f}: ") and what in msg and "pose x=" in msg, msg
    code, line = _plan_cli(capsys, tmp_path, "--path", str(_write(tmp_path, "far.yaml", d)), "--intervals", "8")
    assert code == 2 and line.endswith(msg)


def test_row4_ipopt_iteration_limit_exits_2_with_status_and_no_plan(tmp_path, capsys):
    code, line = _plan_cli(capsys, tmp_path, "--motion", "3d1", "--intervals", "8", "--max-iter", "2")
    assert code == 2
    assert "solver status Maximum_Iterations_Exceeded" in line and "IPOPT did not converge" in line


def test_row4_bad_iteration_limit_is_a_config_error(tmp_path, capsys):
    code, line = _plan_cli(capsys, tmp_path, "--motion", "3d1", "--max-iter", "0")
    assert code == 2 and "max_iter:" in line


PYTHON_TAG = "!!python/object/apply:os.system ['touch {marker}']\n"


def test_row12_python_yaml_tags_are_rejected(tmp_path):
    marker = tmp_path / "executed"
    path_file = _write(tmp_path, "evil_path.yaml", PYTHON_TAG.format(marker=marker))
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_path(path_file)
    scene = yaml.safe_dump(_scene_dict()).replace("gravity: 9.81", f"gravity: {PYTHON_TAG.format(marker=marker)}")
    with pytest.raises(ConfigError, match="not valid YAML.*python/object"):
        load_scene(_write(tmp_path, "evil_scene.yaml", scene))
    assert not marker.exists()
