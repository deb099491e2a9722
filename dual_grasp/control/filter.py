"""The F/T low-pass: a first-order filter on each reading, and the rest window for taring.

y_k = y_{k-1} + α (x_k − y_{k-1}), α = 1 − exp(−2π f_c dt): the discrete first-order low-pass with corner
f_c. Against the UR10e sensor's 1 N white noise at 500 Hz it leaves σ·√(α/(2 − α)) (0.50 N at 40 Hz);
its delay at low frequency is 1/(2π f_c) (4 ms at 40 Hz), of the order of the driver's command latency
and below its velocity-loop lag, and inside the admittance's own normal-direction pole D/M = 72 rad/s
(11.5 Hz) by a factor of 3.5 (docs/control.md, "F/T filter").
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


def lowpass_alpha(cutoff: float, dt: float) -> float:
    """Smoothing factor α of the first-order low-pass with corner ``cutoff`` (Hz) at step ``dt`` (s)."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)


class LowPass:
    """First-order low-pass of a (6,) reading; the first value passes through.

    Parameters
    ----------
    cutoff : Hz, corner frequency.
    """

    def __init__(self, cutoff: float) -> None:
        self.cutoff = float(cutoff)
        self.y: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the state: the next value passes through."""
        self.y = None

    def update(self, x: np.ndarray, dt: float) -> np.ndarray:
        """The filtered value (6,) after reading ``x`` (6,) ``dt`` s after the previous one.

        A non-finite reading passes through unfiltered (the input check rejects it) and resets the state.
        """
        if self.y is None or not np.all(np.isfinite(x)) or not np.all(np.isfinite(self.y)):
            self.y = np.array(x, dtype=float)
        else:
            self.y = self.y + lowpass_alpha(self.cutoff, max(dt, 0.0)) * (x - self.y)
        return self.y


def lowpass(x: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """The same filter over a whole series x (k, ...) sampled every ``dt`` s (for analyses)."""
    x = np.asarray(x, dtype=float)
    y = np.empty_like(x)
    a = lowpass_alpha(cutoff, dt)
    acc = x[0]
    for k in range(len(x)):
        acc = acc + a * (x[k] - acc)
        y[k] = acc
    return y


class RestWindow:
    """The last ``duration`` s of (6,) readings of one sensor, taken while the arm is at rest.

    Parameters
    ----------
    duration : s, how far back the mean reaches.
    """

    def __init__(self, duration: float) -> None:
        self.duration = float(duration)
        self.samples: deque[tuple[float, np.ndarray]] = deque()

    def add(self, t: float, x: np.ndarray) -> None:
        """Record reading ``x`` (6,) taken at time ``t`` (s); older ones than ``duration`` are dropped."""
        self.samples.append((t, np.array(x, dtype=float)))
        while self.samples and self.samples[0][0] < t - self.duration:
            self.samples.popleft()

    def mean(self) -> np.ndarray | None:
        """Mean (6,) of the window's finite readings; None if it has none."""
        xs = [x for _, x in self.samples if np.all(np.isfinite(x))]
        return np.mean(xs, axis=0) if xs else None
