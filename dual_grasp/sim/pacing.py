"""Wall-clock pacing of a periodic loop on absolute deadlines, and its period statistics (no ROS).

:class:`Pacer` waits for the next deadline ``t0 + k·period`` (not ``period`` after the last
step, so lateness never accumulates), doing other work meanwhile; a step that starts late is
followed by one that catches up, so the average rate stays exact. :class:`PeriodStats` keeps the
error of every measured period (start-to-start interval minus the period) in a fixed histogram, so
a loop can run for hours in bounded memory and still report mean, p99 and max.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

_BIN_NS = 10_000  # histogram resolution of the period error: 10 µs
_BINS = 1000  # 0 .. 10 ms; larger errors land in the last bin (max is kept exactly)


@dataclass(frozen=True)
class PeriodSummary:
    """Period statistics of a paced loop (times in ms)."""

    steps: int
    rate: float  # steps per wall-clock second
    mean_error: float  # mean |period - nominal|
    p99_error: float  # 99th percentile of |period - nominal| (upper edge of its 10 µs bin, at most max)
    max_error: float
    late: int  # steps that started more than one period after their deadline (deadlines restarted)

    def line(self) -> str:
        """One log line."""
        return (f"{self.steps} steps, {self.rate:.1f} steps/s, period error mean {self.mean_error:.3f} ms, "
                f"p99 {self.p99_error:.3f} ms, max {self.max_error:.2f} ms, {self.late} late by > 1 period")


class PeriodStats:
    """Histogram of |period error| of consecutive step starts."""

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self._hist = np.zeros(_BINS, dtype=np.int64)
        self._sum_ns = 0
        self._max_ns = 0
        self._first: int | None = None
        self._last: int | None = None
        self.steps = 0
        self.late = 0

    def add(self, start_ns: int, late: bool) -> None:
        """Record a step that started at ``start_ns`` (monotonic ns); ``late``: a whole period late."""
        if self._last is not None:
            err = abs(start_ns - self._last - self.period_ns)
            self._hist[min(err // _BIN_NS, _BINS - 1)] += 1
            self._sum_ns += err
            self._max_ns = max(self._max_ns, err)
        else:
            self._first = start_ns
        self._last = start_ns
        self.steps += 1
        self.late += late

    def summary(self) -> PeriodSummary:
        """Statistics so far (zeros before two steps)."""
        n = int(self._hist.sum())
        if n == 0 or self._first is None or self._last is None:
            return PeriodSummary(self.steps, 0.0, 0.0, 0.0, 0.0, self.late)
        k = int(np.searchsorted(np.cumsum(self._hist), 0.99 * n))
        return PeriodSummary(steps=self.steps, rate=n / ((self._last - self._first) * 1e-9),
                             mean_error=self._sum_ns / n * 1e-6, p99_error=min((k + 1) * _BIN_NS, self._max_ns) * 1e-6,
                             max_error=self._max_ns * 1e-6, late=self.late)


class Pacer:
    """Absolute deadlines ``t0 + k·period`` (monotonic clock), and the measured periods.

    Parameters
    ----------
    period : s.
    spin : the last ``spin`` s before a deadline are polled instead of slept: on this VM a wake-up
        from sleep is up to ~1 ms late at p99 (even in C), a poll is on time.
    """

    def __init__(self, period: float, spin: float = 0.0) -> None:
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        if not 0 <= spin <= period:
            raise ValueError(f"spin must be in [0, period], got {spin}")
        self.period_ns = round(period * 1e9)
        self.spin_ns = round(spin * 1e9)
        self.stats = PeriodStats(self.period_ns)
        self._next: int | None = None

    def wait(self, take: Callable[[float], object] = time.sleep) -> None:
        """Return at the next deadline, calling ``take(timeout_s)`` until then.

        ``take`` waits at most its timeout for other work and does it (``executor.spin_once``), or
        just sleeps; within ``spin`` of the deadline it is called with timeout 0. A call that
        returns more than a whole period late restarts the deadlines (no catch-up burst).
        """
        now = time.monotonic_ns()
        late = self._next is not None and now - self._next > self.period_ns
        if self._next is None or late:
            self._next = now
        while (left := self._next - time.monotonic_ns()) > 0:
            take(max(left - self.spin_ns, 0) * 1e-9)
        self.stats.add(time.monotonic_ns(), late)
        self._next += self.period_ns
