"""The node console scripts as supervised child processes (``dual-grasp demo --processes``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path as FsPath

from dual_grasp.errors import DualGraspError


def _script(name: str) -> str:
    exe = FsPath(sys.executable).parent / name
    return str(exe) if exe.exists() else name


# realtime: the simulator and the controllers at SCHED_FIFO, every thread of theirs (DDS's receive threads
# included, so they are set before the process starts them). Measured: with only the stepping threads
# raised, the controllers' DDS threads starved and readings came 22-24 ms late (watchdog aborts in
# all 4 runs); with whole processes raised, in 1 of 8 (docs/sim.md, "Across processes")
RT_PRIORITY = {"fake_hardware_node": 50, "admittance_left": 40, "admittance_right": 40}


class NodeProcesses:
    """The node console scripts as child processes (own sessions: the demo orders their shutdown);
    those in ``priorities`` start at that SCHED_FIFO priority."""

    def __init__(self, params: FsPath, logdir: FsPath, priorities: dict[str, int] | None = None) -> None:
        logdir.mkdir(parents=True, exist_ok=True)
        priorities = priorities or {}
        self.procs: dict[str, subprocess.Popen] = {}
        self.killed: set[str] = set()
        self._logs = []
        for name, extra in (("recorder_node", []), ("fake_hardware_node", []),
                            ("admittance_left", ["-r", "__node:=admittance_left"]),
                            ("admittance_right", ["-r", "__node:=admittance_right"]),
                            ("planner_node", [])):
            script = "admittance_node" if name.startswith("admittance") else name
            log = open(logdir / f"{name}.log", "w", encoding="utf-8")  # noqa: SIM115 - closed in stop()
            self._logs.append(log)
            prio = priorities.get(name)
            fifo = None if prio is None else lambda p=prio: os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(p))
            self.procs[name] = subprocess.Popen([_script(script), "--ros-args", "--params-file", str(params), *extra],
                                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                                preexec_fn=fifo)  # noqa: PLW1509 - before any thread of ours

    def check(self) -> None:
        """Raise if a node exited early (one killed on purpose does not count)."""
        for name, p in self.procs.items():
            if p.poll() is not None and name not in self.killed:
                raise DualGraspError(f"{name} exited with code {p.returncode} (see its log in the run directory)")

    def kill(self, name: str) -> None:
        """SIGKILL one node (the ``kill`` fault: a controller process that dies, its arm keeping its last command)."""
        self.killed.add(name)
        self.procs[name].kill()

    def pause(self, names: list[str]) -> None:
        """SIGSTOP ``names`` (a later :meth:`stop` continues them to take its SIGINT)."""
        for n in names:
            if self.procs[n].poll() is None:
                self.procs[n].send_signal(signal.SIGSTOP)

    def resume(self, names: list[str]) -> None:
        """SIGCONT ``names`` (paused by :meth:`pause`)."""
        for n in names:
            if self.procs[n].poll() is None:
                self.procs[n].send_signal(signal.SIGCONT)

    def stop(self, names: list[str], timeout: float = 20.0) -> None:
        """SIGINT to ``names`` and wait for them (SIGKILL after ``timeout``); a stopped node is continued to take it."""
        for n in names:
            if self.procs[n].poll() is None:
                self.procs[n].send_signal(signal.SIGINT)
                self.procs[n].send_signal(signal.SIGCONT)
        for n in names:
            try:
                self.procs[n].wait(timeout)
            except subprocess.TimeoutExpired:
                self.procs[n].kill()
                self.procs[n].wait()

    def close(self) -> None:
        self.stop(list(self.procs))
        for log in self._logs:
            log.close()
