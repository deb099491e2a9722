"""The ``main()`` shared by every dual_grasp node: init with ROS args, spin, clean shutdown.

Each node module does::

    def main(args: list[str] | None = None) -> int:
        return run_node(PlannerNode, args)

so ``planner_node --ros-args --params-file config/planner.yaml -p k:=v`` works as a console
script and under ``ros2 run``. SIGINT and SIGTERM stop the executor (rclpy's handlers) and
the node is destroyed; a :class:`~dual_grasp.errors.DualGraspError` while the node is built or
spinning (bad parameter, unreadable scene file) ends it with one log line and exit code 2.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node

from dual_grasp.errors import DualGraspError

EXIT_OK = 0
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


def run_node(
    factory: Callable[[], Node],
    args: Sequence[str] | None = None,
    executor: Callable[[], Executor] = SingleThreadedExecutor,
    loop: Callable[[Node, Executor], None] | None = None,
) -> int:
    """Run one node until shutdown and return the process exit code.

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
        ``loop(node, executor)`` runs until shutdown instead of the plain ``spin_once`` loop
        (the realtime fake hardware paces its steps in it).

    Unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set, it is set to ``LOCALHOST``.

    Returns
    -------
    int
        0 after a normal shutdown (SIGINT, SIGTERM, context shut down), 2 after a
        DualGraspError or a parameter of the wrong type.
    """
    # The graph is open by default (issue 7 row 12): discovery stays on this machine unless the
    # user chose otherwise. rmw reads it when the context starts, so set it before rclpy.init.
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(args=list(sys.argv if args is None else args))
    node: Node | None = None
    name = getattr(factory, "__name__", "dual_grasp")
    try:
        node = factory()
        spinner = executor()
        spinner.add_node(node)
        if loop is not None:
            loop(node, spinner)
        while rclpy.ok():  # what Executor.spin does; EventsExecutor.spin() busy-waits without dispatching here
            spinner.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (DualGraspError, InvalidParameterTypeException) as exc:  # a -p of the wrong type: rclpy's line names it
        logger = node.get_logger() if node is not None else get_logger(name)
        logger.error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return EXIT_USER_ERROR
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK
