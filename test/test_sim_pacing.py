"""Wall-clock pacing of the realtime fake hardware (dual_grasp.sim.pacing): deadlines, restart after an
overrun, polling the last part of a period, and the period statistics (no ROS).

The pacer runs on a fake clock here, so the deadlines are checked exactly; how late the real wake-ups are
on this machine is measured by benchmarks/timing_bench.py.
"""

from __future__ import annotations

import pytest

from dual_grasp.sim import pacing
from dual_grasp.sim.pacing import Pacer, PeriodStats

MS = 1_000_000


def test_period_stats_from_known_starts():
    st = PeriodStats(2 * MS)
    starts = [0, 2 * MS, 4 * MS + 50_000, 6 * MS, 9 * MS]  # errors 0, 50 µs, 50 µs, 1 ms
    for k, t in enumerate(starts):
        st.add(t, late=k == 4)
    s = st.summary()
    assert s.steps == 5 and s.late == 1
    assert s.mean_error == pytest.approx((0 + 0.05 + 0.05 + 1.0) / 4)
    assert s.max_error == pytest.approx(1.0)
    assert s.p99_error == pytest.approx(1.0)  # its 10 µs bin [1.00, 1.01) ms, capped at the max
    assert s.rate == pytest.approx(4 / 9e-3)
    assert "5 steps" in s.line() and "p99 1.000 ms" in s.line()


def test_no_period_before_two_steps():
    st = PeriodStats(2 * MS)
    st.add(123, late=False)
    assert st.summary().steps == 1 and st.summary().p99_error == 0.0


class FakeClock:
    """Stands in for the ``time`` module inside dual_grasp.sim.pacing: monotonic_ns() only moves when
    the pacer sleeps (or a test advances it), so every deadline is exact and no test measures the machine."""

    def __init__(self, start_ns: int = 1_000 * MS) -> None:
        self.now = start_ns
        self.sleeps: list[float] = []

    def monotonic_ns(self) -> int:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += round(seconds * 1e9)


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> FakeClock:
    c = FakeClock()
    monkeypatch.setattr(pacing, "time", c)
    return c


def test_pacer_keeps_absolute_deadlines_and_restarts_after_an_overrun(clock):
    """Steps return exactly at t0 + k·period (a slow step does not shift later deadlines), and a step
    more than a period late restarts the deadlines from itself instead of bursting to catch up."""
    p = Pacer(0.002)
    t0 = clock.now
    returned = []
    for k in range(20):
        p.wait(clock.sleep)
        returned.append(clock.now - t0)
        if k == 5:
            clock.now += 1 * MS  # a slow step (half a period): the next deadline does not move
    assert returned == [k * 2 * MS for k in range(20)]
    assert p.stats.late == 0 and p.stats.steps == 20
    clock.now += 20 * MS  # a step that overran ten periods
    t_late = clock.now
    p.wait(clock.sleep)
    assert p.stats.late == 1 and clock.now == t_late, "the late step runs at once"
    p.wait(clock.sleep)
    assert clock.now == t_late + 2 * MS, "one period after the late step, not a burst of the missed ones"
    assert p.stats.late == 1


def test_work_is_taken_while_waiting_and_the_last_part_is_polled(clock):
    """take() gets the time to the spin window, then zero timeouts until the deadline."""
    p = Pacer(0.002, spin=0.0015)
    p.wait(clock.sleep)  # first deadline: now
    t0 = clock.now
    timeouts: list[float] = []

    def take(timeout: float) -> None:
        timeouts.append(timeout)
        clock.sleep(max(timeout, 1e-4))  # work or a poll takes 0.1 ms

    p.wait(take)
    assert clock.now - t0 >= 2 * MS, "never before the deadline"
    assert timeouts[0] == pytest.approx(0.0005), "blocks only until the spin window opens"
    assert timeouts[1:] == [0.0] * 15, "the last 1.5 ms are polled (15 polls of 0.1 ms)"
    assert p.stats.steps == 2


@pytest.mark.parametrize("period", [0.0, -0.002, float("nan")])
def test_bad_period(period):
    with pytest.raises(ValueError, match="period"):
        Pacer(period)


def test_bad_spin():
    with pytest.raises(ValueError, match="spin"):
        Pacer(0.002, spin=0.003)
