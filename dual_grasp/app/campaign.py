"""``dual-grasp campaign``: many closed-loop runs of a plan, each on a box and fake hardware drawn at random, on Dask.

A sample is one run of :func:`~dual_grasp.app.closed_loop.run_closed_loop`: the controllers on the scene the plan
was made for, the simulated box (mass with the inertia scaled by it, COM offset e_x/e_y, μ), the common-mode
scale error of both F/T sensors and the fake hardware (sensor seed, profile, any driver parameter) drawn from
``--vary KEY=LO:HI``. Each key of each sample has its own random stream, numpy's generator seeded with
(campaign seed, sample index, key): a sample's parameters depend on nothing else, not on the number of
workers, the order in which samples finish, nor the other keys; a ``--compare`` plan runs on the same samples.

Samples run on dask.distributed: a LocalCluster of single-threaded worker processes (dask's nanny starts them
with OMP/MKL/OpenBLAS at one thread), or the workers of a running scheduler (``--scheduler tcp://HOST:PORT``).

The campaign directory (``--out``) holds ``campaign.json`` (the definition), ``samples.parquet`` (one row per
finished sample) and, while a run is going, ``parts/``: each sample's row is written there the moment it
finishes, as its own Parquet file under a temporary name and then renamed (a rename is atomic, so a killed run
leaves complete part files and at worst a stray temporary one, which is ignored). At the end the parts are
merged into a new samples.parquet, which replaces the old one by a rename, and only then are they removed; a
reader takes samples.parquet and the parts, one row per (plan, sample). A re-run with the same definition runs
only the samples that have no row. A sample that fails is a row with its error.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import itertools
import json
import logging
import math
import os
import time
import uuid
import zlib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from dual_grasp.analysis.campaign_report import CampaignInfo, VariedParam, slip_rates, slipped, write_campaign_report
from dual_grasp.app.closed_loop import run_closed_loop
from dual_grasp.app.progress import Progress
from dual_grasp.control.admittance import State
from dual_grasp.control.gains import AdmittanceGains, load_gains
from dual_grasp.errors import ConfigError
from dual_grasp.model.plan import Plan
from dual_grasp.model.scene import SIDES, Scene, load_scene
from dual_grasp.model.uncertainty import RANGES, Member, member_scene
from dual_grasp.resources import config_path
from dual_grasp.sim.driver import PARAMS, PROFILES, FidelityProfile, fidelity_profile

SCHEMA = "dual_grasp.campaign/1"
ROWS_FILE = "samples.parquet"
DEFAULT_SEED_RANGE = 2**31  # a sample's fake-hardware seed, unless --vary seed, is uniform in [0, this)


@dataclass(frozen=True)
class VaryKey:
    """A parameter ``--vary`` can draw.

    Attributes
    ----------
    name : the key, also the row's column.
    kind : "float" (``LO:HI``, uniform), "int" (``LO:HI``, uniform integer, both ends included) or "choice"
        (``A,B``, one of them, each as likely).
    unit : its unit ("" when it has none).
    doc : what it is.
    """

    name: str
    kind: str
    unit: str
    doc: str


VARY_KEYS: dict[str, VaryKey] = {k.name: k for k in (
    VaryKey("mass", "float", "kg", "box mass; the inertia scales with it"),
    VaryKey("e_x", "float", "m", "box COM offset along x_l (eq 16)"),
    VaryKey("e_y", "float", "m", "box COM offset along y_l (eq 16)"),
    VaryKey("mu", "float", "1", "palm-box friction coefficient μ"),
    VaryKey("fp_scale", "float", "1", "the squeeze applied per newton of planned f_p (the uncertainty set's 1 + δ), "
                                      "made by a common-mode scale error of both F/T sensors: they read 1/this of "
                                      "the truth"),
    VaryKey("seed", "int", "", "seed of the fake hardware's random draws (sensor noise, bias, clocks)"),
    VaryKey("fidelity", "choice", "", f"fake hardware profile, {' | '.join(PROFILES)}"),
    *(VaryKey(p.name, "float", p.unit, p.doc) for p in PARAMS),
)}
"""Every ``--vary`` key: the box's, the sensors' common-mode scale, and the fake hardware's (the driver's PARAMS)."""

DRIVER_KEYS = frozenset(p.name for p in PARAMS)

Value = float | int | str


@dataclass(frozen=True)
class Vary:
    """One ``--vary`` flag: ``values`` is (LO, HI) for a range, (VALUE,) for a fixed value, the names of a choice."""

    key: str
    values: tuple[Value, ...]

    @property
    def text(self) -> str:
        """The flag as a user would write it (the campaign definition stores this)."""
        sep = "," if VARY_KEYS[self.key].kind == "choice" else ":"
        return f"{self.key}={sep.join(str(v) for v in self.values)}"

    def draw(self, rng: np.random.Generator) -> Value:
        """This key's value for one sample, from that sample's stream ``rng`` for this key."""
        kind = VARY_KEYS[self.key].kind
        if kind == "choice":
            return self.values[int(rng.integers(len(self.values)))]
        if len(self.values) == 1:
            return self.values[0]
        lo, hi = self.values
        return int(rng.integers(int(lo), int(hi), endpoint=True)) if kind == "int" else float(rng.uniform(lo, hi))

    def drawn(self) -> str:
        """How the value is drawn, for the report."""
        key = VARY_KEYS[self.key]
        unit = f" {key.unit}" if key.unit not in ("", "1") else ""
        if key.kind == "choice":
            return f"one of {', '.join(map(str, self.values))}" if len(self.values) > 1 else f"{self.values[0]}"
        if len(self.values) == 1:
            return f"{self.values[0]}{unit} (fixed)"
        what = "integer" if key.kind == "int" else "uniform"
        return f"{what} in [{self.values[0]}, {self.values[1]}]{unit}"


def _number(text: str, kind: str, field: str) -> float | int:
    try:
        v: float | int = int(text) if kind == "int" else float(text)
    except ValueError:
        what = "an integer" if kind == "int" else "a number"
        raise ConfigError(field, f"{text!r} is not {what}; give LO:HI or one VALUE") from None
    if not math.isfinite(v):
        raise ConfigError(field, f"must be finite, got {text!r}")
    return v


def parse_vary(text: str) -> Vary:
    """One ``--vary KEY=LO:HI`` (or ``KEY=VALUE``, or ``fidelity=A,B``); the syntax only, values by :func:`check_vary`.

    Raises
    ------
    ConfigError
        No ``=``, an unknown key (the message lists the valid ones), an empty or inverted range, not a number.
    """
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep:
        raise ConfigError("--vary", f"expected KEY=LO:HI or KEY=VALUE, got {text!r}")
    if key not in VARY_KEYS:
        raise ConfigError("--vary", f"unknown key {key!r}; valid keys: {', '.join(VARY_KEYS)}")
    field, kind = f"--vary {key}", VARY_KEYS[key].kind
    if kind == "choice":
        names = tuple(n.strip() for n in spec.split(","))
        bad = [n for n in names if n not in PROFILES]
        if bad:
            raise ConfigError(field, f"unknown profile {bad[0]!r}; give one or more of {', '.join(PROFILES)}, "
                                     "separated by commas")
        return Vary(key, names)
    parts = [p.strip() for p in spec.split(":")]
    if len(parts) > 2 or not all(parts):
        raise ConfigError(field, f"empty range {spec!r}; give LO:HI with LO < HI, or one VALUE")
    values = tuple(_number(p, kind, field) for p in parts)
    if len(values) == 2 and values[0] >= values[1]:
        what = "inverted" if values[0] > values[1] else "empty"
        raise ConfigError(field, f"{what} range {spec}; give LO:HI with LO < HI, or one VALUE to fix it")
    return Vary(key, values)


def nominal_params(scene: Scene) -> dict[str, Value]:
    """A sample's parameters where nothing is drawn: the scene's box, the planned squeeze, the ur10e profile."""
    return {"mass": scene.mass, "e_x": scene.e_x, "e_y": scene.e_y, "mu": scene.mu, "fp_scale": 1.0,
            "seed": 0, "fidelity": "ur10e"}


def truth_scene(scene: Scene, params: Mapping[str, Value]) -> Scene:
    """The box a sample simulates: the uncertainty set's member scene of its mass, COM offset and μ.

    Raises
    ------
    ConfigError
        A value the scene's declarations reject (mass or μ <= 0, the contact disc off the face), naming its key.
    """
    return member_scene(scene, Member(*(float(params[k]) for k in RANGES)))


def hardware(params: Mapping[str, Value]) -> tuple[FidelityProfile, float]:
    """A sample's fake hardware: the profile with its seed and driver parameters, and the common-mode scale error
    of both F/T sensors (``run_closed_loop``'s ``ft_scale``) that makes the controllers squeeze ``fp_scale``·f_p."""
    squeeze = float(params["fp_scale"])
    if not squeeze > 0.0:
        raise ConfigError("fp_scale", f"must be > 0 (the squeeze applied per planned newton), got {squeeze:g}")
    overrides = {k: float(v) for k, v in params.items() if k in DRIVER_KEYS}
    return fidelity_profile(str(params["fidelity"]), int(params["seed"]), **overrides), 1.0 / squeeze - 1.0


def check_vary(vary: Sequence[Vary], scene: Scene) -> None:
    """Every value of every ``--vary`` (and every corner of the ranges together) gives a valid box and hardware.

    Raises
    ------
    ConfigError
        Named ``--vary KEY`` (or the keys of a corner), with the scene's or the driver's reason.
    """
    keys = [v.key for v in vary]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError(f"--vary {dup}", "given twice; give each key once")

    def build(values: Mapping[str, Value], field: str) -> None:
        params = {**nominal_params(scene), **values}
        try:
            truth_scene(scene, params)
            hardware(params)
        except ConfigError as exc:
            raise ConfigError(field, f"{', '.join(f'{k}={v}' for k, v in values.items())}: {exc}") from None

    for v in vary:
        for value in v.values:
            build({v.key: value}, f"--vary {v.key}")
    ranges = [v for v in vary if len(v.values) > 1]
    if 1 < len(ranges) <= 10:  # 2^10 corners at the most; beyond, a bad sample is a row with its error
        for corner in itertools.product(*(v.values for v in ranges)):
            build(dict(zip((v.key for v in ranges), corner, strict=True)), f"--vary {', '.join(k.key for k in ranges)}")


def _rng(seed: int, index: int, key: str) -> np.random.Generator:
    """The stream of one key of one sample: seeded with (campaign seed, sample index, CRC-32 of the key)."""
    return np.random.default_rng([seed, index, zlib.crc32(key.encode())])


def draw_params(vary: Sequence[Vary], seed: int, index: int, scene: Scene) -> dict[str, Value]:
    """Sample ``index``'s parameters: the nominal ones, a fake-hardware seed of its own, and each ``--vary`` drawn."""
    params = nominal_params(scene)
    params["seed"] = int(_rng(seed, index, "seed").integers(DEFAULT_SEED_RANGE))
    for v in vary:
        params[v.key] = v.draw(_rng(seed, index, v.key))
    return params


# --------------------------------------------------------------------------------------------- rows
RESULT_FIELDS: tuple[tuple[str, pa.DataType], ...] = (
    ("slip_mm", pa.float64()), ("slip_deg", pa.float64()), ("slipped", pa.bool_()),
    ("eps_med_left", pa.float64()), ("eps_max_left", pa.float64()),
    ("eps_med_right", pa.float64()), ("eps_max_right", pa.float64()),
    ("max_coupled_ratio", pa.float64()), ("max_sliding_ratio", pa.float64()),
    ("aborted", pa.bool_()), ("abort_reason", pa.string()), ("stop_reason", pa.string()),
    ("error", pa.string()), ("wall_s", pa.float64()),
)
"""The columns after the parameters: true slip, ε per palm (%, eqs 36-38, true contact force), the worst friction
ratios with the true μ (limit surface and sliding), the controllers' first abort and first stop with their reasons,
the error of a sample that did not run ("" when it ran) and its wall time (s)."""


def row_schema(vary: Sequence[Vary]) -> pa.Schema:
    """The Parquet schema of a campaign's rows: plan label, sample index, parameters, results."""
    params = [("mass", pa.float64()), ("e_x", pa.float64()), ("e_y", pa.float64()), ("mu", pa.float64()),
              ("fp_scale", pa.float64()), ("seed", pa.int64()), ("fidelity", pa.string())]
    params += [(k, pa.float64()) for k in sorted({v.key for v in vary} & DRIVER_KEYS)]
    return pa.schema([("plan", pa.string()), ("sample", pa.int64()), *params, *RESULT_FIELDS])


def _first_reason(transitions: Sequence[tuple[int, int, int, str]], state: State) -> str:
    for _, j, s, reason in transitions:
        if s == int(state):
            return f"{SIDES[j]}: {reason}"
    return ""


def failed_row(label: str, index: int, params: Mapping[str, Value], error: str, wall: float) -> dict[str, Any]:
    """The row of a sample that did not run: its parameters and its error, no results."""
    row: dict[str, Any] = {"plan": label, "sample": index, **params}
    row.update({name: None for name, _ in RESULT_FIELDS})
    row.update(aborted=False, abort_reason="", stop_reason="", error=error, wall_s=wall)
    return row


def run_sample(label: str, index: int, params: Mapping[str, Value], plan: Plan, scene: Scene,
               gains: AdmittanceGains, hold: float) -> dict[str, Any]:
    """Run one sample (on a Dask worker) and return its row; any exception becomes the row's ``error``."""
    t0 = time.perf_counter()
    try:
        truth = truth_scene(scene, params)
        profile, scale = hardware(params)
        res = run_closed_loop(plan, scene, gains, hold_time=hold, profile=profile, truth=truth, ft_scale=scale)
    except Exception as exc:  # a failing sample is a row with its error, never a lost campaign
        return failed_row(label, index, params, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
    m = res.metrics
    row: dict[str, Any] = {"plan": label, "sample": index, **params}
    row.update({k: m[k] for k in ("slip_mm", "slip_deg", "eps_med_left", "eps_max_left", "eps_med_right",
                                  "eps_max_right", "max_coupled_ratio", "max_sliding_ratio")})
    row.update(slipped=slipped(m["slip_mm"], m["slip_deg"]), aborted=bool(m["aborted"]),
               abort_reason=_first_reason(res.transitions, State.ABORTED),
               stop_reason=_first_reason(res.transitions, State.STOPPING), error="",
               wall_s=time.perf_counter() - t0)
    return row


# --------------------------------------------------------------------------------------------- the directory
class CampaignStore:
    """A campaign directory: ``campaign.json``, ``samples.parquet`` and, while a run goes, ``parts/``."""

    def __init__(self, out: FsPath, schema: pa.Schema) -> None:
        self.out = out
        self.schema = schema
        self.parts = out / "parts"

    def check(self, definition: dict[str, Any]) -> None:
        """Raise unless the directory holds no campaign yet or the campaign ``definition`` (``files`` aside)."""
        file = self.out / "campaign.json"
        if file.exists():
            try:
                old = json.loads(file.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:
                raise ConfigError("--out", f"{file} is not a campaign definition ({exc}); give another --out") from None
            diff = [_difference(k, old.get(k), v) for k, v in definition.items() if k != "files" and old.get(k) != v]
            if diff:
                raise ConfigError("--out", f"{self.out} holds another campaign ({'; '.join(diff)}); give the same "
                                           "flags to resume it, or another --out")

    def start(self, definition: dict[str, Any]) -> None:
        """Write ``definition`` as campaign.json and make parts/ (after :meth:`check`)."""
        self.parts.mkdir(parents=True, exist_ok=True)
        _write_atomic(self.out / "campaign.json",
                      lambda tmp: tmp.write_text(json.dumps(definition, indent=1) + "\n", encoding="utf-8"))

    def add(self, row: Mapping[str, Any]) -> None:
        """Write one finished sample's row as its own part file (atomic: a temporary name, then a rename)."""
        table = pa.Table.from_pylist([dict(row)], schema=self.schema)
        _write_atomic(self.parts / f"{row['plan']}-{row['sample']:06d}.parquet", lambda tmp: pq.write_table(table, tmp))

    def rows(self) -> list[dict[str, Any]]:
        """Every row on disk, one per (plan, sample), sorted by plan then sample."""
        files = [self.out / ROWS_FILE] if (self.out / ROWS_FILE).exists() else []
        files += sorted(self.parts.glob("*.parquet")) if self.parts.is_dir() else []
        seen: dict[tuple[str, int], dict[str, Any]] = {}
        for f in files:
            for r in pq.read_table(f, schema=self.schema).to_pylist():
                seen.setdefault((r["plan"], r["sample"]), r)
        return [seen[k] for k in sorted(seen)]

    def compact(self) -> None:
        """Merge the parts into samples.parquet (a new file renamed over the old), then remove them (and what a
        killed writer left: its temporary files)."""
        if not self.parts.is_dir():
            return
        parts = sorted(self.parts.glob("*.parquet"))
        if parts:
            table = pa.Table.from_pylist(self.rows(), schema=self.schema)
            _write_atomic(self.out / ROWS_FILE, lambda tmp: pq.write_table(table, tmp))
        for f in [*parts, *self.parts.glob(".*.tmp")]:
            f.unlink()
        self.parts.rmdir()


def _difference(key: str, there: Any, here: Any) -> str:
    """How one entry of two campaign definitions differs, as an error text says it."""
    if key in ("plans", "scene"):  # content hashes
        return f"the {key} files' contents differ"
    return f"{key} {there} there, {here} here"


def _write_atomic(file: FsPath, write: Any) -> None:
    """``write(tmp)`` to a temporary file next to ``file``, then rename it to ``file``."""
    tmp = file.with_name(f".{file.name}.{uuid.uuid4().hex}.tmp")
    try:
        write(tmp)
        os.replace(tmp, file)
    finally:
        tmp.unlink(missing_ok=True)


def _sha256(file: FsPath) -> str:
    return hashlib.sha256(file.read_bytes()).hexdigest()


# --------------------------------------------------------------------------------------------- the campaign
@dataclass(frozen=True)
class CampaignSpec:
    """What ``dual-grasp campaign`` was asked for.

    Attributes
    ----------
    plan : plan.json to run.
    compare : a second plan.json run on the same samples (its rows are labelled "compare"), or None.
    scene : the scene YAML the plans were made for (None: the shipped one); the controllers use it.
    samples : samples per plan (>= 1).
    seed : campaign seed (>= 0).
    vary : the ``--vary`` texts, in the order given.
    hold : s of hold after s = 1.
    """

    plan: FsPath
    compare: FsPath | None
    scene: FsPath | None
    samples: int
    seed: int
    vary: tuple[str, ...]
    hold: float = 1.0


@dataclass(frozen=True)
class Cluster:
    """Where samples run: ``workers`` local processes, or the workers of ``scheduler`` (reached in ``timeout`` s)."""

    workers: int = 2
    scheduler: str | None = None
    timeout: float = 10.0


@dataclass(frozen=True)
class CampaignRun:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    out : the campaign directory.
    rows : every row of the campaign (this run's and earlier ones'), sorted by plan and sample.
    ran, resumed : samples run now, rows found already done.
    start_s : s to start (or reach) the cluster; 0 when nothing had to run.
    samples_s : s from the first sample submitted to the last row written.
    workers : the cluster's worker count (0 when nothing had to run).
    report, plots : report.md and its plots.
    summary : one line per plan (slip rate and its interval).
    """

    out: FsPath
    rows: list[dict[str, Any]]
    ran: int
    resumed: int
    start_s: float
    samples_s: float
    workers: int
    report: FsPath
    plots: list[FsPath]
    summary: list[str]


def _read_plan(file: FsPath, flag: str) -> Plan:
    try:
        return Plan.read_json(file)
    except ConfigError as exc:
        raise ConfigError(flag, f"{file}: {exc}") from None


def _made_for(plan: Plan) -> str:
    """What a plan was made for, for the report: its motion, f_p mode, and the set it holds if it is robust."""
    u = plan.uncertainty if plan.robust else None
    held = "one box (nominal)" if u is None else "the set " + ", ".join(
        [f"{k} [{lo:g}, {hi:g}]" for k, (lo, hi) in u.ranges().items()] + [f"squeeze 1 ± {u.tracking_error:g}"])
    return f"{plan.motion}, {plan.fp_mode} f_p, {held}"


def _check_spec(spec: CampaignSpec, cluster: Cluster) -> None:
    if spec.samples < 1:
        raise ConfigError("--samples", f"must be >= 1, got {spec.samples}")
    if not spec.hold >= 0:
        raise ConfigError("--hold", f"must be >= 0 s, got {spec.hold}")
    if cluster.scheduler is None and cluster.workers < 1:
        raise ConfigError("--workers", f"must be >= 1, got {cluster.workers}")
    if not cluster.timeout > 0:
        raise ConfigError("--timeout", f"must be > 0 s, got {cluster.timeout}")


@contextlib.contextmanager
def _client(cluster: Cluster) -> Iterator[Any]:
    """A dask.distributed Client: of a new LocalCluster, or of ``cluster.scheduler`` with one worker at least."""
    from distributed import Client, LocalCluster

    if cluster.scheduler is None:
        # errors only: a worker that dies is its sample's row, and Ctrl-C would print a screen of cancellations
        with LocalCluster(n_workers=cluster.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=logging.ERROR) as local, Client(local) as client:
            _load_on_workers(client, "--workers")
            yield client
        return
    where = f"cannot reach {cluster.scheduler} within {cluster.timeout:g} s"
    try:
        client = Client(cluster.scheduler, timeout=cluster.timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ConfigError("--scheduler", f"{where} ({exc}); start `dask scheduler` there, raise --timeout, or leave "
                                         "--scheduler out for a local cluster") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=cluster.timeout)
        except TimeoutError:
            raise ConfigError("--scheduler", f"no worker joined {cluster.scheduler} within {cluster.timeout:g} s; "
                                             "start `dask worker` processes against it") from None
        _load_on_workers(client, "--scheduler")
        yield client


def _load_on_workers(client: Any, flag: str) -> None:
    """Import this module on every worker before the clock of the samples starts (and fail early where it cannot)."""
    try:
        client.run(importlib.import_module, __name__)
    except ImportError as exc:
        raise ConfigError(flag, f"the workers cannot import {__name__} ({exc}); start them with this package "
                                "installed or on their PYTHONPATH") from None


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.1f} h"


def run_campaign(spec: CampaignSpec, out: FsPath, cluster: Cluster | None = None,
                 show_progress: bool = True) -> CampaignRun:
    """Run (or resume) the campaign ``spec`` into ``out`` on ``cluster`` and write its report.

    Every input is checked before a cluster starts. Rows of ``out`` from an earlier run of the same campaign
    (same plans, scene, seed, hold and ``--vary``; the sample count may grow) are kept and not run again.

    Raises
    ------
    ConfigError
        A bad flag (named), a plan of another schema, ``out`` holding another campaign, an unreachable scheduler.
    """
    cluster = cluster or Cluster()
    _check_spec(spec, cluster)
    plan_files = {"plan": spec.plan, **({"compare": spec.compare} if spec.compare is not None else {})}
    plans = {label: _read_plan(f, f"--{label}") for label, f in plan_files.items()}
    scene_file = spec.scene if spec.scene is not None else config_path("scene.yaml")
    scene = load_scene(spec.scene)
    vary = [parse_vary(t) for t in spec.vary]
    check_vary(vary, scene)
    gains = load_gains()
    store = CampaignStore(out, row_schema(vary))
    definition = {
        "schema": SCHEMA, "seed": spec.seed, "hold": spec.hold, "vary": [v.text for v in vary],
        "plans": {label: _sha256(f) for label, f in plan_files.items()}, "scene": _sha256(scene_file),
        "files": {"plans": {label: str(f) for label, f in plan_files.items()}, "scene": str(scene_file)},
    }
    store.check(definition)
    earlier = store.rows()
    done = {(r["plan"], r["sample"]) for r in earlier}
    # sample by sample, each with every plan: a campaign stopped half-way has both plans on the same samples
    jobs = [(label, i) for i in range(spec.samples) for label in plans if (label, i) not in done]
    total = len(plans) * spec.samples
    resumed = total - len(jobs)
    start_s = samples_s = 0.0
    workers = 0
    if jobs:
        t0 = time.perf_counter()
        with _client(cluster) as client:
            workers = len(client.scheduler_info()["workers"])
            start_s = time.perf_counter() - t0
            store.start(definition)
            samples_s = _run_jobs(client, jobs, plans, scene, gains, spec, vary, store, earlier, total,
                                  show_progress)
    store.compact()
    rows = [r for r in store.rows() if r["plan"] in plans and r["sample"] < spec.samples]
    varied = [VariedParam(v.key, v.drawn(), VARY_KEYS[v.key].unit, plot=len(v.values) > 1) for v in vary]
    if "seed" not in {v.key for v in vary}:
        varied.append(VariedParam("seed", f"integer in [0, {DEFAULT_SEED_RANGE}), one per sample", "", plot=False))
    info = CampaignInfo(plans={label: str(f) for label, f in plan_files.items()},
                        made_for={label: _made_for(p) for label, p in plans.items()},
                        scene=str(spec.scene) if spec.scene is not None else "the shipped config/scene.yaml",
                        seed=spec.seed, samples=spec.samples, hold=spec.hold, varied=varied)
    report, plots = write_campaign_report(rows, info, out)
    return CampaignRun(out=out, rows=rows, ran=len(jobs), resumed=resumed, start_s=start_s, samples_s=samples_s,
                       workers=workers, report=report, plots=plots,
                       summary=[r.text() for r in slip_rates(rows, info.plans)])


def _run_jobs(client: Any, jobs: Sequence[tuple[str, int]], plans: Mapping[str, Plan], scene: Scene,
              gains: AdmittanceGains, spec: CampaignSpec, vary: Sequence[Vary], store: CampaignStore,
              earlier: Sequence[Mapping[str, Any]], total: int, show_progress: bool) -> float:
    """Submit ``jobs`` to ``client`` and write each row as it finishes, the progress counting the ``earlier``
    rows too; returns the wall time (s) the jobs took."""
    from distributed import as_completed

    t0 = time.perf_counter()
    shared = {label: client.scatter(p, broadcast=True) for label, p in plans.items()}
    scene_f, gains_f = client.scatter([scene, gains], broadcast=True)
    futures = {}
    for label, i in jobs:
        params = draw_params(vary, spec.seed, i, scene)
        fut = client.submit(run_sample, label, i, params, shared[label], scene_f, gains_f, spec.hold, pure=False)
        futures[fut] = (label, i, params)
    bar = Progress(0.0, float(total)) if show_progress else None
    mine = [r for r in earlier if r["plan"] in plans and r["sample"] < spec.samples]
    resumed, finished = len(mine), 0
    failed = sum(bool(r["error"]) for r in mine)
    slips = {label: sum(bool(r["slipped"]) for r in mine if r["plan"] == label) for label in plans}
    for fut in as_completed(futures):
        label, i, params = futures.pop(fut)
        try:
            row = fut.result()
        except Exception as exc:  # the worker died or the task could not run: still a row
            row = failed_row(label, i, params, f"{type(exc).__name__}: {exc}", math.nan)
        store.add(row)
        finished += 1
        slips[label] += bool(row["slipped"])
        failed += bool(row["error"])
        if bar is not None:
            wall = time.perf_counter() - t0
            rate = finished / wall if wall > 0 else 0.0
            eta = _duration((len(jobs) - finished) / rate) if rate > 0 else "-"
            slipped = ", ".join(f"{k} {n}" for k, n in slips.items()) if len(slips) > 1 else slips["plan"]
            bar.show((resumed + finished) / total, f"{resumed + finished}/{total} samples, slipped: {slipped}, "
                                                   f"{failed} failed, {rate:.2f} samples/s, ETA {eta}")
    if bar is not None:
        bar.done()
    return time.perf_counter() - t0
