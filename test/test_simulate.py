"""``dual-grasp simulate``: a plan executed in the ROS-free closed loop, analysed with the same code as
``dual-grasp analyze`` (report.md, metrics.json, plots) plus the closed loop's own slip and cone figures."""

from __future__ import annotations

import json

import pytest

from dual_grasp.analysis.verdict import EXIT_NOT_HELD
from dual_grasp.cli import main
from dual_grasp.model.path import motion_path
from dual_grasp.model.scene import SIDES, load_scene
from dual_grasp.planning import PlanOptions, plan_grasp


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    plan = plan_grasp(load_scene(), motion_path("3d1"), "constant", PlanOptions(intervals=16, refine=False))
    f = tmp_path_factory.mktemp("plan") / "plan.json"
    plan.write_json(f)
    return f


@pytest.fixture(scope="module")
def run(plan_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "run"
    assert main(["simulate", "--plan", str(plan_file), "--out", str(out), "--hold", "0.3"]) == 0
    return out


def _verdicts(out):
    """The verdict as metrics.json, report.md (its top line) and summary.txt (its second line) hold it."""
    m = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    report = (out / "report.md").read_text(encoding="utf-8").splitlines()
    summary = (out / "summary.txt").read_text(encoding="utf-8").splitlines()
    return m, report[2], summary[1]


def test_simulate_writes_report_metrics_summary_and_plots(run, capsys):
    plots = [f"3d1_constant_limit_surface_{k}.png" for k in ("palm_forces", "net_force", "joint_ratios")]
    for name in ("report.md", "metrics.json", "summary.txt", *plots):
        assert (run / name).is_file() and (run / name).stat().st_size > 0, name
    m = json.loads((run / "metrics.json").read_text(encoding="utf-8"))
    cl = m["closed_loop"]
    assert cl["aborted"] == 0.0 and cl["inside_cone"] == 1.0
    assert cl["slip_mm"] < 5.0
    m, top, line = _verdicts(run)
    v = m["verdict"]
    assert v["held"] is True, v
    assert line == v["text"] and top == "**Box held: yes** — " + "; ".join(v["reasons"]) + "."
    assert max(m["palms"][side]["true_slip_mm"] for side in SIDES) == pytest.approx(cl["slip_mm"])
    for side in SIDES:
        palm = m["palms"][side]
        assert palm["outside_cone"] == 0 and palm["cone_samples"] > palm["samples"]  # the hold is in the window
    assert m["t_e_achieved"] == pytest.approx(m["t_e"], abs=0.02)  # EXECUTING -> HOLDING from the state series
    for side in SIDES:
        palm = m["palms"][side]
        assert palm["source"] == f"/sim/{side}/contact_wrench"
        # the analysis (from the converted time series) and the closed loop's own metrics agree on eq 36-38
        assert palm["eps_max"] == pytest.approx(cl[f"eps_max_{side}"], abs=0.05)
        assert palm["eps_med"] == pytest.approx(cl[f"eps_med_{side}"], abs=0.05)
        assert abs(palm["eps_med"]) < 5.0
    summary = (run / "summary.txt").read_text(encoding="utf-8")
    assert [ln.split()[0] for ln in summary.splitlines()[3:5]] == list(SIDES)
    assert "Table 3" in (run / "report.md").read_text(encoding="utf-8")


def test_a_paper_friction_plan_is_not_held_and_every_file_says_so(tmp_path, capsys):
    """--friction paper bounds sliding and torsion apart; the flat palm's coupled limit is exceeded and the box slips.

    The summary's cone counts are the report's (same window, same ratio): they cannot disagree.
    """
    plan = plan_grasp(load_scene(), motion_path("3d1"), "constant",
                      PlanOptions(intervals=16, refine=False, friction_model="paper"))
    f = tmp_path / "plan.json"
    plan.write_json(f)
    assert main(["simulate", "--plan", str(f), "--out", str(tmp_path / "run"), "--hold", "0.5"]) == EXIT_NOT_HELD
    printed = capsys.readouterr().out
    m, top, line = _verdicts(tmp_path / "run")
    v = m["verdict"]
    assert v["held"] is False
    assert any("slipped" in r or "friction cone" in r for r in v["reasons"]), v
    assert line == v["text"] and top == "**Box held: NO** — " + "; ".join(v["reasons"]) + "."
    assert v["text"] in printed.splitlines()
    summary = (tmp_path / "run" / "summary.txt").read_text(encoding="utf-8")
    rows = {ln.split()[0]: ln.split() for ln in summary.splitlines()[3:5]}
    for side in SIDES:
        palm = m["palms"][side]
        assert rows[side][-3:] == [str(palm["outside_cone"]), "/", str(palm["cone_samples"])]
        assert f"| {side} | {palm['friction_max']:.3f} | {palm['outside_cone']} | {palm['cone_samples']} |" in \
            (tmp_path / "run" / "report.md").read_text(encoding="utf-8")


@pytest.mark.parametrize(("args", "message"), [
    (["--plan", "missing.json"], "missing.json: cannot read plan"),
    (["--hold", "-1"], "--hold: must be >= 0 s"),
])
def test_simulate_bad_input_is_one_line_and_exit_2(plan_file, tmp_path, capsys, args, message):
    argv = ["simulate", "--plan", str(plan_file), "--out", str(tmp_path / "run"), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dual-grasp simulate: error: ") and message in err, err
