"""Wall-clock pacing of the realtime fake hardware (dual_grasp.sim.pacing): deadlines, restart after an
overrun, polling the last part of a period, and the period statistics (no ROS)."""

from __future__ import annotations

import time

import pytest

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


def test_pacer_keeps_absolute_deadlines_and_restarts_after_an_overrun():
    p = Pacer(0.002)
    t0 = time.monotonic_ns()
    for _ in range(20):
        p.wait()
    # 20 waits = 19 periods after the first (which returns at once): never sooner than the deadlines
    assert time.monotonic_ns() - t0 >= 19 * 2 * MS
    late_before = p.stats.late
    time.sleep(0.02)  # a step that overran ten periods
    p.wait()
    assert p.stats.late == late_before + 1
    t1 = time.monotonic_ns()
    p.wait()  # the deadlines restarted from the late step: the next is one period on, not a burst
    assert time.monotonic_ns() - t1 >= 1 * MS


def test_work_is_taken_while_waiting_and_the_last_part_is_polled():
    """take() gets the time to the spin window, then zero timeouts until the deadline."""
    p = Pacer(0.002, spin=0.0015)
    p.wait()  # first deadline: now
    timeouts: list[float] = []

    def take(timeout: float) -> None:
        timeouts.append(timeout)
        time.sleep(min(timeout, 1e-4))

    t0 = time.monotonic_ns()
    p.wait(take)
    assert time.monotonic_ns() - t0 >= 1.9 * MS
    assert 0 < timeouts[0] <= 0.0005 + 1e-6, "blocks only until the spin window opens"
    assert timeouts.count(0.0) >= 3 and timeouts[-1] == 0.0, "the last 1.5 ms are polled"
    assert p.stats.steps == 2


@pytest.mark.parametrize("period", [0.0, -0.002, float("nan")])
def test_bad_period(period):
    with pytest.raises(ValueError, match="period"):
        Pacer(period)


def test_bad_spin():
    with pytest.raises(ValueError, match="spin"):
        Pacer(0.002, spin=0.003)
