"""Plan ⇄ GraspPlan conversion and CDR serialization speed.

Plans 6d1 (N = 24) sampled at 1 ms, i.e. ~4000 samples (a 4 ms plan of 16 s), then times
``plan_to_msg``, ``msg_to_plan``, ``serialize_message`` and ``deserialize_message``, and what the controllers and
the simulator do with the bytes of a ``raw=True`` subscription, ``plan_from_cdr`` (median and min of --repeat
runs); prints the message size and the machine.

    python benchmarks/convert_bench.py [--repeat 20] [--motion 6d1]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from builtin_interfaces.msg import Time  # noqa: E402
from dual_grasp_msgs.msg import GraspPlan  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from dual_grasp.model.path import motion_path  # noqa: E402
from dual_grasp.model.scene import load_scene  # noqa: E402
from dual_grasp.nodes.convert import msg_to_plan, plan_from_cdr, plan_to_msg  # noqa: E402
from dual_grasp.planning import PlanOptions, plan_grasp  # noqa: E402


def _time(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs) * 1e3, min(runs) * 1e3


def main() -> None:
    """Print the conversion timings, one line per step."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--motion", default="6d1")
    args = ap.parse_args()
    plan = plan_grasp(load_scene(), motion_path(args.motion), "variable", PlanOptions(intervals=24, max_dt=0.001))
    stamp = Time(sec=1, nanosec=0)
    msg = plan_to_msg(plan, stamp)
    wire = serialize_message(msg)
    print(f"{platform.node()}: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}")
    print(f"{args.motion}: {len(plan.samples)} samples, message {len(wire) / 1e6:.2f} MB (CDR)")
    for name, fn in [
        ("plan_to_msg", lambda: plan_to_msg(plan, stamp)),
        ("msg_to_plan", lambda: msg_to_plan(msg)),
        ("serialize_message", lambda: serialize_message(msg)),
        ("deserialize_message", lambda: deserialize_message(wire, GraspPlan)),
        ("deserialize+msg_to_plan", lambda: msg_to_plan(deserialize_message(wire, GraspPlan))),
        ("plan_from_cdr", lambda: plan_from_cdr(wire)),
    ]:
        med, best = _time(fn, args.repeat)
        print(f"{name:24s} median {med:7.2f} ms  min {best:7.2f} ms  ({med / len(plan.samples) * 1e3:.2f} µs/sample)")


if __name__ == "__main__":
    main()
