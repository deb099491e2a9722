"""``dual-grasp campaign``: reproducible draws, runs on a LocalCluster and on a separately started ``dask scheduler``
and ``dask worker``, a SIGKILL half-way and its resumption, the report's slip rate, and bad input.

Every run is the real closed loop on a short motion (3d1, a few seconds each); the control case is the same plan
with its squeeze held at 20 N, which drops the box (true slip of centimetres) where the plan holds it.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import binomtest

from dual_grasp.analysis.campaign_report import CampaignInfo, clopper_pearson, write_campaign_report
from dual_grasp.app.campaign import DEFAULT_SEED_RANGE, CampaignStore, draw_params, parse_vary, row_schema, run_sample
from dual_grasp.app.closed_loop import with_constant_fp
from dual_grasp.cli import main
from dual_grasp.model.path import motion_path
from dual_grasp.model.plan import Plan
from dual_grasp.planning import PlanOptions, plan_grasp

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
VARY = ["--vary", "mass=1.9:2.1", "--vary", "mu=0.5:0.5317", "--vary", "fp_scale=0.98:1.02"]


@pytest.fixture(scope="module")
def plans(tmp_path_factory, scene):
    plan = plan_grasp(scene, motion_path("3d1"), "constant", PlanOptions(intervals=16, refine=False))
    d = tmp_path_factory.mktemp("plans")
    plan.write_json(d / "plan.json")
    with_constant_fp(plan, 20.0).write_json(d / "weak.json")
    return d / "plan.json", d / "weak.json"


def _args(plan: Path, out: Path, samples: int, *extra: str) -> list[str]:
    return ["campaign", "--plan", str(plan), "--samples", str(samples), "--seed", "7", *VARY, "--hold", "0.2",
            "--out", str(out), *extra]


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}


def _rows(out: Path) -> list[dict]:
    return pq.read_table(out / "samples.parquet").to_pylist()


def _without_wall(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ------------------------------------------------------------------------------------------ draws (pure)
def test_a_samples_draws_depend_on_the_seed_and_its_index_only(scene):
    a = [parse_vary(t) for t in ("mass=1.8:2.2", "seed=3:5", "fidelity=ur10e,ideal", "cmd_latency=0.002:0.008")]
    b = [parse_vary(t) for t in ("cmd_latency=0.002:0.008", "mass=1.8:2.2", "fidelity=ur10e,ideal", "seed=3:5",
                                 "e_y=-0.01:0.01")]
    draws = [draw_params(a, 11, i, scene) for i in range(400)]
    for i in (0, 17, 399):  # the same sample whatever the order of the flags or another key added
        other = draw_params(b, 11, i, scene)
        assert {k: v for k, v in other.items() if k != "e_y"} == {k: v for k, v in draws[i].items() if k != "e_y"}
    assert draw_params(a, 12, 0, scene) != draws[0]
    mass = np.array([d["mass"] for d in draws])
    assert 1.8 <= mass.min() and mass.max() <= 2.2 and abs(mass.mean() - 2.0) < 0.02  # uniform: σ/√n ≈ 0.006
    assert {d["seed"] for d in draws} == {3, 4, 5}  # both ends included
    assert {d["fidelity"] for d in draws} == {"ur10e", "ideal"}
    assert {d["mu"] for d in draws} == {scene.mu}  # not varied: the scene's
    plain = [draw_params([], 11, i, scene)["seed"] for i in range(50)]  # without --vary seed: one per sample
    assert len(set(plain)) == 50 and all(0 <= s < DEFAULT_SEED_RANGE for s in plain)


def test_clopper_pearson_is_the_exact_interval():
    for k, n in ((0, 200), (3, 200), (7, 20), (20, 20)):
        ci = binomtest(k, n).proportion_ci(0.95, method="exact")
        assert clopper_pearson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-9)
    assert clopper_pearson(0, 200)[1] == pytest.approx(1 - 0.025 ** (1 / 200))  # 1.83 %


# ------------------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("flags, names", [
    (["--vary", "mass=2.2:1.8"], "inverted range"),
    (["--vary", "mass=2:2"], "empty range"),
    (["--vary", "mass="], "empty range"),
    (["--vary", "mass=1.8:"], "empty range"),
    (["--vary", "colour=1:2"], "valid keys: mass, e_x"),
    (["--vary", "mass=-1:2"], "box.mass"),
    (["--vary", "mass=0"], "box.mass"),
    (["--vary", "mu=0:0.5"], "friction.mu"),
    (["--vary", "mu=-0.5"], "friction.mu"),
    (["--vary", "e_x=0.02:0.07"], "leaves the"),
    (["--vary", "stamp_gap=2e-5:1e-4", "--vary", "stamp_gap_spread=1e-5:2.5e-5"], "--vary stamp_gap, stamp_gap_spread"),
    (["--vary", "cmd_latency=0:2"], "--vary cmd_latency"),
    (["--vary", "fp_scale=0:1"], "fp_scale"),
    (["--vary", "seed=0.5:3"], "not an integer"),
    (["--vary", "fidelity=ur5"], "unknown profile"),
    (["--vary", "mass=1:2", "--vary", "mass=2:3"], "given twice"),
    (["--samples", "0"], "--samples"),
])
def test_bad_input_is_one_line_and_exit_2(plans, tmp_path, capsys, flags, names):
    args = ["campaign", "--plan", str(plans[0]), "--samples", "3", "--out", str(tmp_path / "c"), *flags]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dual-grasp campaign: error: ") and names in err[0], err
    assert not (tmp_path / "c").exists()  # checked before anything is written


def test_a_plan_of_another_schema_is_refused(plans, tmp_path, capsys):
    other = tmp_path / "other.json"
    other.write_text(plans[0].read_text(encoding="utf-8").replace("dual_grasp.plan/1", "dual_grasp.plan/0"),
                     encoding="utf-8")
    assert main(_args(other, tmp_path / "c", 2)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--plan" in err[0] and "schema" in err[0], err


def test_an_unreachable_scheduler_is_one_line_within_the_timeout(plans, tmp_path, capsys):
    t0 = time.monotonic()
    rc = main(_args(plans[0], tmp_path / "c", 2, "--scheduler", f"tcp://127.0.0.1:{_free_port()}", "--timeout", "2"))
    assert rc == 2 and time.monotonic() - t0 < 15
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scheduler" in err[0] and "within 2 s" in err[0], err
    assert not (tmp_path / "c").exists()


def test_another_campaign_in_the_directory_is_refused(plans, tmp_path, capsys):
    out = tmp_path / "c"
    out.mkdir()
    (out / "campaign.json").write_text('{"schema": "dual_grasp.campaign/1", "seed": 99}', encoding="utf-8")
    assert main(_args(plans[0], out, 2)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "seed 99 there, 7 here" in err[0], err


def test_the_campaign_does_not_load_ros():
    code = ("import sys, dual_grasp.cli, dual_grasp.app.campaign; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'dual_grasp_msgs')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True,
                         env=_env())
    assert out.stdout.strip() == "[]"


# ------------------------------------------------------------------------------------------ runs
def test_local_cluster_campaign_against_a_control_plan(plans, tmp_path, capsys, scene):
    out = tmp_path / "c"
    assert main(_args(plans[0], out, 1, "--compare", str(plans[1]), "--workers", "2")) == 0
    rows = _rows(out)
    assert [(r["plan"], r["sample"]) for r in rows] == [("compare", 0), ("plan", 0)]
    vary = [parse_vary(t) for t in VARY[1::2]]
    for r in rows:
        assert r["error"] == "" and r["wall_s"] > 0
        assert {k: r[k] for k in ("mass", "mu", "fp_scale", "seed")} == {
            k: draw_params(vary, 7, r["sample"], scene)[k] for k in ("mass", "mu", "fp_scale", "seed")}
        # the plan holds the box; the same plan squeezing 20 N drops it
        assert r["slipped"] == (r["plan"] == "compare")
        assert r["slip_mm"] > 20.0 if r["plan"] == "compare" else r["slip_mm"] < 2.0
    assert not (out / "parts").exists()
    report = (out / "report.md").read_text(encoding="utf-8")
    for f in ("slip_vs_mass.png", "slip_vs_mu.png", "slip_vs_fp_scale.png"):
        assert (out / f).stat().st_size > 10_000 and f"]({f})" in report
    assert not (out / "slip_vs_seed.png").exists()  # the per-sample seed is not a parameter to plot against
    lo, hi = binomtest(1, 1).proportion_ci(0.95, method="exact")
    assert f"| compare | {plans[1]} | 1 | 1 | 1 | 100.0 % | {100 * lo:.1f} % – {100 * hi:.1f} % | 0 | 0 |" in report
    printed = capsys.readouterr().out
    assert "(2 rows: 2 run now, 0 done before)" in printed and "plan (" in printed
    # re-run: nothing left to run, nothing changes
    assert main(_args(plans[0], out, 1, "--compare", str(plans[1]))) == 0
    assert "(2 rows: 0 run now, 2 done before)" in capsys.readouterr().out
    assert _rows(out) == rows
    # more samples: only the new ones run, the first keep their rows
    assert main(_args(plans[0], out, 2, "--compare", str(plans[1]))) == 0
    assert "(4 rows: 2 run now, 2 done before)" in capsys.readouterr().out
    grown = _rows(out)
    assert [(r["plan"], r["sample"]) for r in grown] == [("compare", 0), ("compare", 1), ("plan", 0), ("plan", 1)]
    assert [grown[0], grown[2]] == rows


def test_a_failing_sample_is_a_row_with_its_error(plans, scene, gains, tmp_path):
    params = {**draw_params([], 7, 0, scene), "mass": -1.0}  # past the flag checks, as a broken worker could
    row = run_sample("plan", 0, params, Plan.read_json(plans[0]), scene, gains, 0.2)
    assert row["error"].startswith("ConfigError: box.mass: must be > 0") and row["slip_mm"] is None
    store = CampaignStore(tmp_path, row_schema([]))
    store.start({"schema": "test"})
    store.add(row)
    store.compact()
    assert store.rows() == [row]
    info = CampaignInfo(plans={"plan": str(plans[0])}, made_for={"plan": "3d1"}, scene="shipped", seed=7, samples=1,
                        hold=0.2, varied=[])
    report, plots = write_campaign_report(store.rows(), info, tmp_path)
    text = report.read_text(encoding="utf-8")
    assert "| plan | 0 | ConfigError: box.mass: must be > 0" in text and "| plan | " in text and plots == []


@pytest.fixture(scope="module")
def resumed(plans, tmp_path_factory):
    """A 3-sample campaign SIGKILLed (process group: campaign and its workers) after its first rows, then re-run."""
    out = tmp_path_factory.mktemp("killed") / "c"
    cmd = [str(BIN / "dual-grasp"), *_args(plans[0], out, 3, "--workers", "2")]
    proc = subprocess.Popen(cmd, env=_env(), start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 300
        while not list((out / "parts").glob("*.parquet")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read().decode()
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stdout.close()
    before = {r["sample"]: r for f in (out / "parts").glob("*.parquet") for r in pq.read_table(f).to_pylist()}
    again = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    return before, _rows(out), again.stdout


def test_a_killed_campaign_resumes_without_repeating_or_losing_a_sample(resumed):
    before, rows, printed = resumed
    assert 1 <= len(before) < 3
    assert [r["sample"] for r in rows] == [0, 1, 2]
    for i, r in before.items():  # kept as written before the kill, wall time included: not run again
        assert rows[i] == r
    assert f"(3 rows: {3 - len(before)} run now, {len(before)} done before)" in printed
    assert all(r["error"] == "" and not r["slipped"] for r in rows)


def test_a_campaign_on_a_dask_scheduler_and_worker_processes(plans, tmp_path, resumed):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path / "logs"
    logs.mkdir()
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=_env(), stdout=subprocess.DEVNULL,
                              stderr=(logs / "scheduler.log").open("w"), start_new_session=True)]
    try:
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard"], env=_env(), stdout=subprocess.DEVNULL,
                                      stderr=(logs / "worker.log").open("w"), start_new_session=True))
        out = tmp_path / "c"
        run = subprocess.run([str(BIN / "dual-grasp"), *_args(plans[0], out, 1, "--scheduler", address,
                                                              "--timeout", "60")],
                             env=_env(), capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr + "".join(f.read_text() for f in logs.iterdir())
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
    rows = _rows(out)
    # the same samples as the 2-worker LocalCluster run that was killed and resumed: the same rows
    assert _without_wall(rows) == _without_wall(resumed[1][:1])
