"""Campaign benchmark: ``dual-grasp campaign`` throughput with 1 and 2 local workers on the same samples.

Prints the machine and its load, then for each worker count the samples per second of ``--runs`` campaigns
(each into a fresh directory, median reported; the figure is the samples' phase, from the first submission to
the last row written, with the cluster's start-up apart), the speed-up of 2 workers over 1 (target >= 1.6 on a
2-core machine) and whether every run wrote the same rows (wall time aside). The samples are drawn from the
robust-planning set (mass 1.8-2.2 kg, e_x 0.02-0.04 m, e_y ±0.01 m, μ 0.48-0.5317, squeeze 0.95-1.05 of the plan's,
by a common-mode F/T scale error). Run it on a quiet machine: other load on the cores is in the figures.

    PYTHONPATH=. python benchmarks/campaign_bench.py [--plan PLAN.json | --motion 6d1] [--samples 8] [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_bench import machine  # noqa: E402

from dual_grasp.app.campaign import CampaignSpec, Cluster, run_campaign  # noqa: E402
from dual_grasp.model.path import motion_path  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.planning import PlanOptions, plan_grasp  # noqa: E402

SET = ("mass=1.8:2.2", "e_x=0.02:0.04", "e_y=-0.01:0.01", "mu=0.48:0.5317", "fp_scale=0.95:1.05")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--plan", type=Path, help="plan.json to run (default: plan --motion)")
    src.add_argument("--motion", default="6d1", help="shipped path to plan (variable f_p) when --plan is not given")
    ap.add_argument("--samples", type=int, default=8, help="samples per campaign (default 8)")
    ap.add_argument("--runs", type=int, default=3, help="campaigns per worker count (default 3)")
    ap.add_argument("--hold", type=float, default=1.0, help="s of hold after s = 1 (default 1)")
    ap.add_argument("--seed", type=int, default=1, help="campaign seed (default 1)")
    args = ap.parse_args()
    print(f"machine: {machine()}; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min)")
    with tempfile.TemporaryDirectory() as tmp:
        plan = args.plan
        if plan is None:
            plan = Path(tmp) / f"{args.motion}.json"
            plan_grasp(load_scene(), motion_path(args.motion), "variable", PlanOptions()).write_json(plan)
        spec = CampaignSpec(plan=plan, compare=None, scene=None, samples=args.samples, seed=args.seed, vary=SET,
                            hold=args.hold)
        print(f"campaign: {plan.name}, {args.samples} samples, seed {args.seed}, hold {args.hold:g} s, "
              f"--vary {' --vary '.join(SET)}")
        rate: dict[int, float] = {}
        reference = None
        same = True
        for workers in (1, 2):
            rates = []
            for k in range(args.runs):
                run = run_campaign(spec, Path(tmp) / f"w{workers}-{k}", Cluster(workers=workers), show_progress=False)
                rows = [{c: v for c, v in r.items() if c != "wall_s"} for r in run.rows]
                reference = reference if reference is not None else rows
                same &= rows == reference
                rates.append(args.samples / run.samples_s)
                print(f"  {workers} worker(s), run {k + 1}: {rates[-1]:.3f} samples/s ({run.samples_s:.1f} s for "
                      f"{args.samples} samples, cluster start {run.start_s:.1f} s); {run.summary[0]}", flush=True)
            rate[workers] = statistics.median(rates)
            print(f"{workers} worker(s): median {rate[workers]:.3f} samples/s over {args.runs} runs")
    speedup = rate[2] / rate[1]
    print(f"2 workers / 1 worker: {speedup:.2f}x (target >= 1.6 on 2 cores: {'PASS' if speedup >= 1.6 else 'fail'}); "
          f"rows identical across all {2 * args.runs} campaigns (wall time aside): {'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
