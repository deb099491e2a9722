"""Fault injection for tests and demos: the ``fault`` strings and the schedule they make.

Grammar (one fault per string, the flag repeatable)::

    KIND:SIDE[@T][+DURATION]

- KIND: ``protective_stop``, ``program_stop``, ``stall``, ``stall_wrench``, ``kill``, ``pause`` (timed: need ``@T``),
  ``sign``,
  ``tare_fail``, ``frame`` (act from the start: take no ``@T``).
- SIDE: ``left`` or ``right``.
- T: s of plan time (s = 0 at the plan's stamp; negative = during the pre-squeeze), e.g. ``@0.5``, ``@-0.2``.
- DURATION: only ``stall``, ``stall_wrench`` and ``pause`` last, and need it: ``+0.08`` (s), ``+0.08s`` or ``+80ms``;
  > 0.

What each kind does: ``protective_stop`` — the arm's protective stop at T; ``program_stop`` — the
external-control program stops at T (as ``dashboard_client/stop``); ``stall`` — that arm's joint-state
and wrench streams stop for DURATION from T; ``stall_wrench`` — only its wrench stream does (an F/T
broadcaster that stops while the joint states go on); ``kill`` — the demo SIGKILLs that arm's controller at T
(``--realtime --processes``; the ROS-free closed loop stops stepping it); ``pause`` — that arm's controller does nothing
for DURATION from T, its arm keeping the last command, as when the host starves its process (the demo SIGSTOPs
and then SIGCONTs it, ``--realtime --processes``; the closed loop does not step it); two overlapping pauses, one
per arm, are two controllers stalled together; ``sign`` — the arm's wrench reading
has its sign flipped from the start; ``tare_fail`` — ``zero_ftsensor`` answers success=false and leaves
the bias; ``frame`` — the arm's wrench carries the ``frame_id`` of a driver before 3.8.0
(``<side>_tool0``), as a wrong driver or TCP set-up would.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from dual_grasp.errors import ConfigError
from dual_grasp.model.scene import SIDES

__all__ = ["KINDS", "Fault", "FaultSchedule", "parse_fault", "parse_faults"]

TIMED: tuple[str, ...] = ("protective_stop", "program_stop", "stall", "stall_wrench", "kill", "pause")
FROM_START: tuple[str, ...] = ("sign", "tare_fail", "frame")
LASTING: tuple[str, ...] = ("stall", "stall_wrench", "pause")
KINDS: tuple[str, ...] = TIMED + FROM_START

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_SPEC = re.compile(rf"^(?P<kind>[A-Za-z_]+):(?P<side>[A-Za-z_]+)(?:@(?P<t>{_NUMBER}|[^+]*))?"
                   r"(?:\+(?P<dur>.*))?$")
_DURATION = re.compile(rf"^(?P<v>{_NUMBER})(?P<unit>ms|s)?$")


@dataclass(frozen=True)
class Fault:
    """One injected fault.

    Attributes
    ----------
    kind : one of :data:`KINDS`.
    side : "left" or "right".
    t : s of plan time at which it acts; None for the kinds that act from the start.
    duration : s, how long it lasts (``stall``, ``stall_wrench``); None otherwise.
    spec : the string it was parsed from.
    """

    kind: str
    side: str
    t: float | None
    duration: float | None
    spec: str

    def active(self, s: float) -> bool:
        """True while a lasting fault acts at plan time ``s`` (s): T <= s < T + DURATION."""
        return self.t is not None and self.duration is not None and self.t <= s < self.t + self.duration


def _example(kind: str) -> str:
    """How a fault of ``kind`` is written, for the error messages."""
    if kind in LASTING:
        return f"{kind}:left@0.5+80ms"
    if kind in TIMED:
        return f"{kind}:left@0.5"
    return f"{kind}:left"


def parse_fault(spec: str) -> Fault:
    """One fault from ``KIND:SIDE[@T][+DURATION]`` (module doc for the grammar).

    Raises
    ------
    ConfigError
        ``fault``: the spec, what is wrong in it and what to write instead.
    """
    text = spec.strip() if isinstance(spec, str) else spec

    def bad(what: str) -> ConfigError:
        return ConfigError("fault", f"{spec!r}: {what}")

    if not isinstance(text, str):
        raise bad("must be a string KIND:SIDE[@T][+DURATION], e.g. 'stall:left@0.5+80ms'")
    m = _SPEC.match(text)
    if m is None:
        raise bad("malformed; write KIND:SIDE[@T][+DURATION], e.g. 'protective_stop:left@0.5' or "
                  "'stall:right@0.2+80ms'")
    kind, side, t_text, d_text = m["kind"], m["side"], m["t"], m["dur"]
    if kind not in KINDS:
        raise bad(f"unknown kind {kind!r}; use one of {', '.join(KINDS)}")
    if side not in SIDES:
        raise bad(f"unknown side {side!r}; use {' or '.join(SIDES)}, e.g. '{_example(kind)}'")
    t = None
    if kind in FROM_START:
        if t_text is not None:
            raise bad(f"{kind} acts from the start and takes no @T; write '{_example(kind)}'")
    elif t_text is None:
        raise bad(f"{kind} needs a time @T (s of plan time); write '{_example(kind)}'")
    else:
        t = float(t_text) if re.fullmatch(_NUMBER, t_text) else math.nan
        if not math.isfinite(t):
            raise bad(f"T {t_text!r} is not a number of seconds; write '{_example(kind)}'")
    duration = None
    if kind in LASTING:
        if d_text is None:
            raise bad(f"{kind} needs a +DURATION (0.08, 0.08s or 80ms); write '{_example(kind)}'")
        dm = _DURATION.match(d_text)
        if dm is None:
            raise bad(f"DURATION {d_text!r} is not a time; write it as 0.08, 0.08s or 80ms")
        duration = float(dm["v"]) * (1e-3 if dm["unit"] == "ms" else 1.0)
        if not (math.isfinite(duration) and duration > 0):
            raise bad(f"DURATION must be > 0, got {d_text!r}; write e.g. '{_example(kind)}'")
    elif d_text is not None:
        raise bad(f"{kind} does not last and takes no +DURATION (only {', '.join(LASTING[:-1])} and {LASTING[-1]} do); "
                  f"write '{_example(kind)}'")
    return Fault(kind=kind, side=side, t=t, duration=duration, spec=text)


def parse_faults(specs: Sequence[str]) -> tuple[Fault, ...]:
    """Every fault of ``specs`` (the repeatable flag), in their order; the first bad one raises ConfigError."""
    if isinstance(specs, str):  # one string is one fault, not a sequence of characters
        specs = [specs]
    return tuple(parse_fault(s) for s in specs)


class FaultSchedule:
    """Which faults act when, read one way by the fake hardware node and the ROS-free closed loop.

    Parameters
    ----------
    faults : parsed faults (:func:`parse_faults`), or strings to parse.
    """

    def __init__(self, faults: Sequence[Fault | str] = ()) -> None:
        self.faults: tuple[Fault, ...] = tuple(f if isinstance(f, Fault) else parse_fault(f) for f in faults)

    @classmethod
    def from_specs(cls, specs: Sequence[str]) -> FaultSchedule:
        """The schedule of the ``fault`` strings (ConfigError on the first bad one)."""
        return cls(parse_faults(specs))

    def _of(self, side: str, kind: str) -> list[Fault]:
        return [f for f in self.faults if f.side == side and f.kind == kind]

    def wrench_sign(self, side: str) -> float:
        """-1.0 when a ``sign`` fault flips that arm's wrench, else 1.0 (repeats do not flip it back)."""
        return -1.0 if self._of(side, "sign") else 1.0

    def tare_fail(self, side: str) -> bool:
        """True when that arm's ``zero_ftsensor`` fails."""
        return bool(self._of(side, "tare_fail"))

    def wrong_frame(self, side: str) -> bool:
        """True when a ``frame`` fault gives that arm's wrench the wrong ``frame_id``."""
        return bool(self._of(side, "frame"))

    def stalled(self, side: str, s: float) -> bool:
        """True while that arm's joint-state and wrench streams are stalled at plan time ``s`` (s)."""
        return any(f.active(s) for f in self._of(side, "stall"))

    def wrench_stalled(self, side: str, s: float) -> bool:
        """True while that arm's wrench stream is stalled at plan time ``s`` (s): ``stall`` or ``stall_wrench``."""
        return self.stalled(side, s) or any(f.active(s) for f in self._of(side, "stall_wrench"))

    def paused(self, side: str, s: float) -> bool:
        """True while that arm's controller is paused at plan time ``s`` (s)."""
        return any(f.active(s) for f in self._of(side, "pause"))

    def due(self, side: str, s_prev: float, s: float) -> tuple[Fault, ...]:
        """The one-shot faults of that arm (protective_stop, program_stop, kill) with s_prev < T <= s.

        Call it once per step with the previous step's plan time as ``s_prev`` (``-inf`` on the first
        step, so a fault scheduled before the start acts at once): each fault is returned exactly once.
        """
        return tuple(f for f in self.faults if f.side == side and f.kind in TIMED and f.kind not in LASTING
                     and s_prev < f.t <= s)
