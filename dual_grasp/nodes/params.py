"""ROS parameters declared once: name, type, default, unit, valid values and description.

One :class:`NodeParam` per parameter drives the ``declare_parameter`` call (with a read-only descriptor
whose description carries the unit and the valid values, so ``ros2 param describe`` shows them), the
type and range check, and the one-line error a bad value gets (``ConfigError`` naming the parameter
and what to change), in the shape of ros2_controllers' generate_parameter_library.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from dual_grasp.errors import ConfigError

Value = bool | int | float | str


@dataclass(frozen=True)
class NodeParam:
    """One node parameter.

    Attributes
    ----------
    name : parameter name.
    default : default value; its type is the parameter's type (a float parameter also takes an integer).
    description : what it does, one line.
    unit : unit of a number ('' for none).
    choices : the allowed values, when only some are (strings or numbers).
    low, high : inclusive bounds of a number (None = unbounded).
    """

    name: str
    default: Value
    description: str
    unit: str = ""
    choices: tuple[Value, ...] = ()
    low: float | None = None
    high: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def allowed(self) -> str:
        """The valid values, as a user would type them."""
        if self.choices:
            return " | ".join(_show(c) for c in self.choices)
        if self.kind is bool:
            return "true | false"
        if self.low is not None and self.high is not None:
            return f"{_show(self.low)} ... {_show(self.high)}{' ' + self.unit if self.unit else ''}"
        if self.low is not None:
            return f">= {_show(self.low)}{' ' + self.unit if self.unit else ''}"
        if self.high is not None:
            return f"<= {_show(self.high)}{' ' + self.unit if self.unit else ''}"
        return {int: "an integer", float: "a finite number", str: "a string"}[self.kind]

    def check(self, value: Any) -> Value:
        """``value`` converted to the parameter's type and checked; ConfigError names the parameter otherwise."""
        v = self._typed(value)
        bad = (bool(self.choices) and v not in self.choices) or (
            isinstance(v, float | int) and not isinstance(v, bool) and (
                (self.kind is float and not math.isfinite(v))
                or (self.low is not None and v < self.low) or (self.high is not None and v > self.high)))
        if bad:
            raise ConfigError(self.name, f"must be {self.allowed()}, got {_show(v)}")
        return v

    def _typed(self, value: Any) -> Value:
        kind = self.kind
        ok = (isinstance(value, bool) if kind is bool
              else isinstance(value, int | float) and not isinstance(value, bool) if kind is float
              else isinstance(value, int) and not isinstance(value, bool) if kind is int
              else isinstance(value, str))
        if not ok:
            what = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}[kind]
            raise ConfigError(self.name, f"must be {what} ({self.allowed()}), got {_show(value)}")
        return float(value) if kind is float else value

    def descriptor(self) -> ParameterDescriptor:
        unit = f" [{self.unit}]" if self.unit else ""
        return ParameterDescriptor(description=f"{self.description}{unit}; {self.allowed()}; "
                                               f"default {_show(self.default)}",
                                   read_only=True, dynamic_typing=True)


def _show(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return f"{v:g}"
    return str(v)


def declare(node: Node, params: Sequence[NodeParam]) -> dict[str, Value]:
    """Declare ``params`` on ``node`` and return their checked values by name.

    Raises
    ------
    ConfigError
        The first parameter whose value has the wrong type or is out of range.
    """
    out: dict[str, Value] = {}
    for p in params:
        value = node.declare_parameter(p.name, p.default, p.descriptor()).value
        out[p.name] = p.check(value)
    return out
