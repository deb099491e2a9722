"""The project's own exception types.

Every error a user can cause ends as one of these, with a one-line message that names
the offending field and says what to change. The CLI maps them to exit code 2, nodes to
``success=false`` answers; nothing else should escape the public entry points.
"""

from __future__ import annotations


class DualGraspError(Exception):
    """Base class: a one-line, user-facing message."""


class ConfigError(DualGraspError):
    """A scene/path/parameter file or request field is missing, mistyped or out of range.

    Parameters
    ----------
    field:
        Dotted name of the offending key, e.g. ``"box.mass"``.
    message:
        What is wrong and what to change.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class PhysicsError(DualGraspError):
    """A request that no plan can satisfy (e.g. fp_max below the static minimum)."""


class ReachabilityError(DualGraspError):
    """A palm pose along the path is out of reach of, or singular for, one robot."""

    def __init__(self, robot: str, s: float, message: str) -> None:
        self.robot = robot
        self.s = s
        super().__init__(f"{robot} robot at s = {s:.3f}: {message}")


class SimulatorWarning(DualGraspError, RuntimeError):
    """MuJoCo raised a simulator warning (instability, contact buffer overflow, ...): the model left its regime.

    Also a ``RuntimeError``, which it was before it joined this hierarchy, so existing handlers still catch it.
    """


class SolverError(DualGraspError):
    """The optimiser failed; carries the solver status."""

    def __init__(self, status: str, message: str) -> None:
        self.status = status
        super().__init__(f"solver status {status}: {message}")
