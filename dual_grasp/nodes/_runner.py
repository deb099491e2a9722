"""The ``main()`` shared by every dual_grasp node: init with ROS args, spin, clean shutdown.

Each node module does::

    def main(args: list[str] | None = None) -> int:
        return run_node(PlannerNode, args)

so ``planner_node --ros-args --params-file config/planner.yaml -p k:=v`` works as a console
script and under ``ros2 run``. SIGINT and SIGTERM end the spin loop and the node is shut down in
order (exit 0); a :class:`~dual_grasp.errors.DualGraspError` while the node is built or spinning (bad
parameter, unreadable scene or params file) ends it with one log line and exit code 2.
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dual_grasp.errors import ConfigError, DualGraspError
from dual_grasp.resources import read_yaml

EXIT_OK = 0
EXIT_BUG = 1
EXIT_USER_ERROR = 2


@contextmanager
def sched_fifo(priority: int) -> Iterator[OSError | None]:
    """This thread at SCHED_FIFO ``priority`` while inside, then the policy it had.

    Yields None when raised, or the OSError with which the OS refused (the thread stays as it was).
    """
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        yield exc
        return
    try:
        yield None
    finally:
        os.sched_setscheduler(0, policy, param)


def params_files(args: Sequence[str]) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line (after ``--ros-args``)."""
    return [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--params-file"]


def check_params_file(file: str) -> dict:
    """The parsed params file; ConfigError naming the file (and line and column) if it cannot be read."""
    try:
        doc = read_yaml(file, "params")
    except ConfigError as exc:
        raise ConfigError("--params-file", str(exc)) from None
    if not isinstance(doc, dict):
        raise ConfigError("--params-file", f"{file}: must map node names to {{ros__parameters: ...}}")
    return doc


def _sections_warning(node: Node, files: dict[str, dict]) -> str | None:
    """A warning when no params file has a section for this node (its parameters would silently default)."""
    fqn = node.get_fully_qualified_name()
    keys = {fqn, fqn.lstrip("/"), node.get_name(), "/**", "**"}
    found = sorted({str(k) for doc in files.values() for k in doc})
    if not files or keys & set(found):
        return None
    return (f"no section for node '{node.get_name()}' in {', '.join(files)} (sections: {', '.join(found)}); its "
            f"parameters are defaults: rename the node with -r __node:=<section> or add a '{node.get_name()}:' section")


def freeze_heap(collect: bool = False) -> None:
    """Move every object alive now out of the cyclic garbage collector's reach (``gc.freeze``), after a full
    collection if ``collect``.

    A full collection traverses every container object of rclpy, MuJoCo, numpy and the node: 60-80 ms on this
    VM, which the collector starts by itself every so many allocations, a stall of a 500 Hz loop (a 96 ms
    late step of the realtime fake hardware made a controller abort). What a node builds at start-up and at
    a plan lives as long as the node or the plan, so it need not be traversed; the few objects of a step are
    freed by their reference counts as before.
    """
    if collect:
        gc.collect()
    gc.freeze()


def run_node(
    factory: Callable[[], Node],
    args: Sequence[str] | None = None,
    executor: Callable[[], Executor] = SingleThreadedExecutor,
    loop: Callable[[Node, Executor, Callable[[], bool]], None] | None = None,
    on_stop: Callable[[Node, Executor], None] | None = None,
) -> int:
    """Run one node until SIGINT/SIGTERM and return the process exit code.

    Parameters
    ----------
    factory:
        Builds the node (called after ``rclpy.init``, so it can declare parameters).
    args:
        Command line including ``--ros-args ...``; ``None`` = ``sys.argv``.
    executor:
        Executor class or factory, e.g. ``MultiThreadedExecutor`` for a node whose
        callbacks must run concurrently.
    loop:
        ``loop(node, executor, stopped)`` runs until ``stopped()`` instead of the plain ``spin_once`` loop
        (the realtime fake hardware paces its steps in it).
    on_stop:
        ``on_stop(node, executor)`` on every way out once both exist (a signal, an error, an exception in a
        callback), before the executor is shut down and the node destroyed, while the context is still
        valid: the controllers command zero velocity there, the recorder drains its queues.

    The signals are handled here, not by rclpy: rclpy's handler shuts the context down from the signal,
    under callbacks and executor threads still running (they then die with "publisher's context is
    invalid" or "failed to initialize wait set"). Here a signal only ends the spin loop; the executor is
    shut down, ``on_stop`` runs, the node is destroyed, and only then the context.

    Unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set, it is set to ``LOCALHOST``.

    Returns
    -------
    int
        0 after SIGINT, SIGTERM or an external shutdown; 2 after a bad parameter or params file (one log line
        naming it); 1 after an unexpected exception (logged with its traceback).
    """
    # discovery stays on this machine unless the user chose otherwise: the default sends DDS multicast out of
    # every interface. rmw reads it when the context starts, so set it before rclpy.init.
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    argv = list(sys.argv if args is None else args)
    name = getattr(factory, "NODE_NAME", None) or getattr(factory, "__name__", "dual_grasp")
    try:
        files = {f: check_params_file(f) for f in params_files(argv)}
    except ConfigError as exc:
        print(f"[ERROR] [{name}]: {exc}", file=sys.stderr)
        return EXIT_USER_ERROR
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node: Node | None = None
    spinner: Executor | None = None
    code = EXIT_OK
    try:
        node = factory()
        freeze_heap(collect=True)
        if (warning := _sections_warning(node, files)) is not None:
            node.get_logger().warning(warning)
        spinner = executor()
        spinner.add_node(node)
        stopped = lambda: stop.is_set() or not rclpy.ok()  # noqa: E731
        if loop is not None:
            loop(node, spinner, stopped)
        while not stopped():  # what Executor.spin does; EventsExecutor.spin() busy-waits without dispatching here
            spinner.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (DualGraspError, InvalidParameterTypeException) as exc:  # a -p of the wrong type: rclpy's line names it
        logger = node.get_logger() if node is not None else get_logger(name)
        logger.error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        code = EXIT_USER_ERROR
    except Exception:  # a bug: say where, and still stop the robot below
        (node.get_logger() if node is not None else get_logger(name)).error(traceback.format_exc())
        code = EXIT_BUG
    finally:
        if node is not None and spinner is not None and on_stop is not None:
            on_stop(node, spinner)
        if spinner is not None:
            spinner.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code
