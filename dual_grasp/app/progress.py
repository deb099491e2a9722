"""A plain-text progress bar for long runs, and the phase names it shows."""

from __future__ import annotations

import sys
import time


class Progress:
    """A plain-text progress bar on stderr, driven by the run's clock from ``t_zero`` to ``t_end`` (s), or by a fraction
    and a text (:meth:`show`)."""

    def __init__(self, t_zero: float, t_end: float, width: int = 30) -> None:
        self.t_zero = t_zero
        self.t_end = t_end - t_zero
        self.width = width
        self.tty = sys.stderr.isatty()
        self._shown = -1
        self._t0 = time.perf_counter()

    def update(self, clock: float, phase: str) -> None:
        """Redraw for the clock reading ``clock`` (s); without a terminal, one line per 10 %."""
        # before the first reading the clock may read 0 (or the wall clock a stamp of 1.8e9 s): nothing has run
        t = min(max(clock - self.t_zero, 0.0), self.t_end)
        wall = time.perf_counter() - self._t0
        self.show(t / self.t_end if self.t_end > 0 else 1.0,
                  f"t = {t:5.2f} / {self.t_end:.2f} s  {phase:<10} {t / wall if wall > 0 else 0:4.2f}x RT")

    def show(self, frac: float, text: str) -> None:
        """Redraw the bar at ``frac`` (0 to 1) followed by ``text``; without a terminal, one line per 10 %."""
        step = int(frac * (100 if self.tty else 10))
        if step == self._shown:
            return
        self._shown = step
        n = int(frac * self.width)
        line = f"[{'#' * n}{'.' * (self.width - n)}] {frac * 100:3.0f}%  {text}"
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.tty and self._shown >= 0:
            print(file=sys.stderr)


def phase(t: float, t_start: float, t_e: float) -> str:
    return "presqueeze" if t < t_start else "executing" if t < t_start + t_e else "holding"
