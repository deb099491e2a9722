"""Wall-clock pacing of a periodic loop on absolute deadlines, and its period statistics (no ROS).

:class:`Pacer` sleeps until the next deadline ``t0 + k·period`` (not ``period`` after the last
step, so lateness never accumulates); a step that starts late is followed by one that catches up,
so the average rate stays exact. :class:`PeriodStats` keeps the error of every measured period
(start-to-start interval minus the period) in a fixed histogram, so a loop can run for hours in
bounded memory and still report mean, p99 and max.
"""

from __future__ import annotations

import threading
import time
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
    """Sleep until absolute deadlines ``t0 + k·period`` (monotonic clock) and measure the periods.

    ``wait()`` returns False once ``stop()`` was called (at the latest after one period).
    """

    def __init__(self, period: float) -> None:
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        self.period_ns = round(period * 1e9)
        self.stats = PeriodStats(self.period_ns)
        self._stop = threading.Event()
        self._next: int | None = None

    def wait(self) -> bool:
        """Block until the next deadline; False when stopped."""
        now = time.monotonic_ns()
        late = self._next is not None and now - self._next > self.period_ns
        if self._next is None or late:
            self._next = now  # (re)start; after an overrun of a whole period, skip the missed deadlines
        if self._next > now:
            # clock_nanosleep; at most one period of stop latency. Busy-waiting the last 0.3 ms (so that
            # an idle virtual CPU need not be woken) and SCHED_FIFO were tried here: no better p99.
            time.sleep((self._next - now) * 1e-9)
        if self._stop.is_set():
            return False
        self.stats.add(time.monotonic_ns(), late)
        self._next += self.period_ns
        return True

    def stop(self) -> None:
        """Make ``wait`` return False (from any thread)."""
        self._stop.set()
