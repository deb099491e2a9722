"""``dual-grasp demo --robust --mass-change FACTOR@T`` end to end in one process: the simulated box becomes 20 %
heavier, the demo asks the planner node for a re-plan through its service, both admittance nodes switch to it at
its stamp, the recording holds both plans and the analysis judges the executed (spliced) plan; bad input ends in
one line naming the flag, exit 2. Short: 3d1 with 20 intervals, 0.2 s of hold, the default ur10e profile."""

from __future__ import annotations

import re

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("dual_grasp_msgs")

from dual_grasp.analysis.run import load_run  # noqa: E402
from dual_grasp.app.demo_types import REPLAN_REACTION  # noqa: E402
from dual_grasp.cli import main as cli_main  # noqa: E402
from dual_grasp.model.plan import Plan  # noqa: E402
from dual_grasp.recording.bag import read_bag  # noqa: E402
from dual_grasp.topics import PLAN_TOPIC  # noqa: E402

T_MASS = 0.5  # s after s = 0


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("switch_demo")
    with pytest.MonkeyPatch.context() as mp:  # the summary as printed (capsys is per test, this runs once)
        lines: list[str] = []
        mp.setattr("builtins.print", lambda *a, **k: lines.append(" ".join(map(str, a))))
        code = cli_main(["demo", "--motion", "3d1", "--intervals", "20", "--hold", "0.2", "--robust",
                         "--mass-change", f"1.2@{T_MASS}", "--out", str(out)])
    return code, "\n".join(lines), out


def test_the_demo_replans_after_the_mass_change_and_both_controllers_switch_at_its_stamp(run):
    code, text, out = run
    t_switch = T_MASS + REPLAN_REACTION["lockstep"]
    line = next(x for x in text.splitlines() if x.startswith("re-plan: "))
    assert re.search(rf"box mass x1\.2 at t = {T_MASS:g} s; re-plan from t = {t_switch:.3f} s solved in [0-9.]+ s",
                     line), line
    assert f"switched: left at t = {t_switch:.3f} s, right at t = {t_switch:.3f} s" in line, line
    assert code == 0 and "box held: yes" in text and "recording: no message lost" in text


def test_the_recording_holds_both_plans_and_the_analysis_judges_the_executed_one(run):
    _, _, out = run
    plans = read_bag(out / "run.mcap", [PLAN_TOPIC]).messages[PLAN_TOPIC]
    assert len(plans) == 2
    first, replan = Plan.read_json(out / "plan.json"), Plan.read_json(out / "replan.json")
    t_switch = T_MASS + REPLAN_REACTION["lockstep"]
    data = load_run(out / "run.mcap")  # the recorded plans alone: time zero and the splice from the bag
    assert data.switched_at == [pytest.approx(t_switch, abs=1e-6)]
    assert data.plan.t_e == pytest.approx(t_switch + replan.t_e, abs=1e-6) != pytest.approx(first.t_e, abs=1e-3)
    assert data.plan.params.mass == first.params.mass and data.plan.robust  # the run's plan, the re-plan spliced in
    assert replan.extras["replanned_from"]["at"] == pytest.approx(t_switch)
    assert replan.params.mass == pytest.approx(1.2 * first.params.mass)


@pytest.mark.parametrize(("flags", "says"), [
    (["--mass-change", "1.2"], "--mass-change: '1.2' is not FACTOR@T"),
    (["--mass-change", "1.2@x", "--robust"], "--mass-change: '1.2@x' is not FACTOR@T"),
    (["--mass-change", "1.2@1"], "--mass-change: a box 20% heavier needs --robust"),
])
def test_a_bad_mass_change_is_one_line_naming_the_flag_exit_2(flags, says, tmp_path, capsys):
    code = cli_main(["demo", *flags, "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and says in err, err
    assert not (tmp_path / "run").exists()


def test_a_replan_that_arrives_after_its_stamp_is_refused_and_reported(tmp_path, capfd, monkeypatch):
    """No reaction time: the re-plan is stamped at the mass change itself, so it reaches the controllers after its
    stamp; both refuse it, the robust plan goes on (and holds the heavier box), the analysis splices nothing."""
    monkeypatch.setitem(REPLAN_REACTION, "lockstep", 0.0)
    out = tmp_path / "late"
    code = cli_main(["demo", "--motion", "3d1", "--intervals", "20", "--hold", "0.2", "--robust",
                     "--mass-change", f"1.2@{T_MASS}", "--out", str(out)])
    text = capfd.readouterr().out  # capfd: the EventsExecutor's faulthandler needs a real stderr
    line = next(x for x in text.splitlines() if x.startswith("re-plan: "))
    late = r"NOT \(it arrived [0-9.]+ ms after its stamp"
    assert re.search(rf"switched: left {late} .*\), right {late}", line), line
    data = load_run(out / "run.mcap")
    assert data.switched_at == [] and data.plan.t_e == pytest.approx(Plan.read_json(out / "plan.json").t_e)
    assert code == 0 and "box held: yes" in text
