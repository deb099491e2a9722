"""Jerk-limited stop of the path parameter: from (ṡ₀, s̈₀) to rest with |s⃛| ≤ j (eq 29h's u_max[0]).

The time-optimal profile under a jerk bound alone is bang-bang: s⃛ = −j until s̈ reaches its
peak deceleration a₁ = −√(j·ṡ₀ + s̈₀²/2), then s⃛ = +j until s̈ = 0, where ṡ reaches 0 with it.
A state from a jerk-limited plan that ends at rest always has s̈₀² ≤ 2·j·ṡ₀; for a state that does
not (rounding), the jerk is raised to s̈₀²/(2·ṡ₀), the least that still ends at rest without
reversing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class StopProfile:
    """s(t) − s₀, ṡ, s̈, s⃛ of a jerk-limited stop; t from the start of the stop (s).

    Attributes
    ----------
    sd0, sdd0 : path speed (1/s) and acceleration (1/s²) when the stop starts.
    jerk : s⁻³, magnitude of s⃛ in both phases.
    t1, t2 : s, durations of the s⃛ = −jerk and s⃛ = +jerk phases.
    """

    sd0: float
    sdd0: float
    jerk: float
    t1: float
    t2: float

    @property
    def duration(self) -> float:
        """s, time to rest."""
        return self.t1 + self.t2

    @property
    def distance(self) -> float:
        """Path parameter travelled until rest, s(duration) − s₀."""
        return self.at(self.duration)[0]

    def at(self, t: float) -> tuple[float, float, float, float]:
        """(s − s₀, ṡ, s̈, s⃛) at time ``t`` ≥ 0 after the stop started; at rest after ``duration``."""
        j = self.jerk
        u = min(max(t, 0.0), self.t1)
        ds = self.sd0 * u + 0.5 * self.sdd0 * u * u - j * u ** 3 / 6.0
        sd = self.sd0 + self.sdd0 * u - 0.5 * j * u * u
        sdd = self.sdd0 - j * u
        if t < self.t1:
            return ds, sd, sdd, -j
        w = min(t - self.t1, self.t2)
        ds += sd * w + 0.5 * sdd * w * w + j * w ** 3 / 6.0
        sd, sdd = sd + sdd * w + 0.5 * j * w * w, sdd + j * w
        if t < self.duration:
            return ds, sd, sdd, j
        return ds, 0.0, 0.0, 0.0


def jerk_limited_stop(sd0: float, sdd0: float, jerk: float) -> StopProfile:
    """The time-optimal stop from path speed ``sd0`` ≥ 0 and acceleration ``sdd0`` with |s⃛| ≤ ``jerk``.

    Parameters
    ----------
    sd0 : 1/s, path speed at the start of the stop (negative values are treated as 0).
    sdd0 : 1/s², path acceleration at the start of the stop.
    jerk : s⁻³, > 0, the jerk bound (scene ``limits.u_max[0]``).

    Returns
    -------
    StopProfile ending with ṡ = s̈ = 0.
    """
    if not jerk > 0:
        raise ValueError(f"jerk must be > 0, got {jerk}")
    v0 = max(float(sd0), 0.0)
    a0 = float(sdd0)
    if v0 == 0.0 and a0 <= 0.0:
        return StopProfile(sd0=0.0, sdd0=0.0, jerk=jerk, t1=0.0, t2=0.0)
    if a0 < 0 and a0 * a0 > 2.0 * jerk * v0:
        jerk = a0 * a0 / (2.0 * v0)  # already braking harder than j allows: the least jerk to rest
    a1 = -math.sqrt(jerk * v0 + 0.5 * a0 * a0)
    t1 = max((a0 - a1) / jerk, 0.0)
    t2 = -a1 / jerk
    return StopProfile(sd0=v0, sdd0=a0, jerk=jerk, t1=t1, t2=t2)
