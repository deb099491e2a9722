"""How late this host wakes a realtime thread, quiet and under CPU-bound jobs of either priority.

One probe process per CPU at SCHED_FIFO 90 sleeps to 1 ms deadlines for ``--seconds`` and reports its worst
lateness and how often it was more than 5 ms late, while one job per CPU runs: none (quiet), busy at normal
priority, busy at SCHED_FIFO 10, and busy half of each millisecond at either priority; with the steal time the
hypervisor reported meanwhile. On the 2-core VM of README ("Lockstep and realtime speed") realtime jobs that keep
a CPU busy make the kernel's fair deadline server preempt every realtime thread for up to 50 ms; normal-priority
jobs do not. Needs permission for SCHED_FIFO (root or rtprio).

    python benchmarks/host_probe.py [--seconds 8] [--rounds 2]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import platform
import time

PROBE_PRIORITY, JOB_PRIORITY = 90, 10
PERIOD = 0.001  # s
LATE = 0.005  # s


def _steal() -> int:
    """Steal time of all CPUs so far (USER_HZ ticks, /proc/stat)."""
    with open("/proc/stat", encoding="ascii") as f:
        return int(f.readline().split()[8])


def _probe(cpu: int, seconds: float, out: mp.Queue) -> None:
    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PROBE_PRIORITY))
    worst, late, end = 0.0, 0, time.monotonic() + seconds
    deadline = time.monotonic()
    while time.monotonic() < end:
        deadline += PERIOD
        if (wait := deadline - time.monotonic()) > 0:
            time.sleep(wait)
        lateness = time.monotonic() - deadline
        worst, late = max(worst, lateness), late + (lateness > LATE)
        if lateness > PERIOD:  # no catch-up burst after a stall
            deadline = time.monotonic()
    out.put((cpu, worst, late))


def _job(cpu: int, fifo: bool, duty: float) -> None:
    os.sched_setaffinity(0, {cpu})
    if fifo:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(JOB_PRIORITY))
    while True:
        t0 = time.monotonic()
        while time.monotonic() - t0 < duty * PERIOD:
            pass
        if duty < 1.0:
            time.sleep((1.0 - duty) * PERIOD)


def scenario(fifo: bool | None, duty: float, seconds: float) -> tuple[list[tuple[int, float, int]], int]:
    """Probe results per CPU (cpu, worst lateness in s, count > LATE) and the steal ticks, with one job per CPU
    (``fifo`` None: no jobs)."""
    cpus = sorted(os.sched_getaffinity(0))
    jobs = [] if fifo is None else [mp.Process(target=_job, args=(c, fifo, duty), daemon=True) for c in cpus]
    for j in jobs:
        j.start()
    out: mp.Queue = mp.Queue()
    steal0 = _steal()
    probes = [mp.Process(target=_probe, args=(c, seconds, out)) for c in cpus]
    try:
        for p in probes:
            p.start()
        results = sorted(out.get(timeout=seconds + 30) for _ in probes)
    finally:
        for p in [*probes, *jobs]:
            p.kill()
            p.join()
    return results, _steal() - steal0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} CPUs, Linux {platform.release()}, Python "
          f"{platform.python_version()}; load average before {os.getloadavg()[0]:.2f}")
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PROBE_PRIORITY))
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except PermissionError:
        raise SystemExit("host_probe: SCHED_FIFO is not permitted here; run as root or grant rtprio") from None
    cases = (("quiet", None, 1.0), ("normal, busy", False, 1.0), ("SCHED_FIFO 10, busy", True, 1.0),
             ("SCHED_FIFO 10, half busy", True, 0.5), ("normal, half busy", False, 0.5))
    print(f"probe: SCHED_FIFO {PROBE_PRIORITY} per CPU, {PERIOD * 1e3:g} ms deadlines, {args.seconds:g} s; "
          f"one job per CPU; worst lateness (ms) and wake-ups > {LATE * 1e3:g} ms late per CPU")
    for r in range(args.rounds):
        for name, fifo, duty in cases:
            results, steal = scenario(fifo, duty, args.seconds)
            cells = "  ".join(f"cpu{c} {w * 1e3:5.1f} ms ({n:2d})" for c, w, n in results)
            print(f"round {r + 1}  {name:<26} {cells}   steal {steal} ticks")


if __name__ == "__main__":
    main()
