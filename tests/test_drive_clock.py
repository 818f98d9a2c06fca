"""The paced loop's schedule (`coopik.drive.clock.Clock`) on a simulated clock: deterministic,
so it checks the schedule's logic, not this machine's timing (that is benchmarks/drive.py's)."""

from __future__ import annotations

import pytest

from coopik.drive import clock as clock_module
from coopik.drive.clock import Clock

US = 1000
PERIOD_US = 1000
READINGS = 5 * US
"""A few clock readings: how late a start on time can look on the simulated clock."""


class FakeTime:
    """``perf_counter_ns`` and ``sleep`` on a simulated clock: each reading advances it by a
    microsecond (a spin ends), a sleep by its length plus `late_us` (a timer that wakes late)."""

    def __init__(self, late_us: float = 0.0) -> None:
        self.now = 10**9
        self.late_us = late_us
        self.slept: list[int] = []

    def perf_counter_ns(self) -> int:
        self.now += US
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(round(seconds * 1e9))
        self.now += round(seconds * 1e9 + self.late_us * US)


@pytest.fixture
def fake(monkeypatch) -> FakeTime:
    def make(late_us: float = 0.0) -> FakeTime:
        time = FakeTime(late_us)
        monkeypatch.setattr(clock_module.time, "perf_counter_ns", time.perf_counter_ns)
        monkeypatch.setattr(clock_module.time, "sleep", time.sleep)
        return time

    return make


def run(clock: Clock, time: FakeTime, periods: int, step_us: int) -> list[int]:
    """`periods` periods of a loop whose step takes `step_us`; how late each step started
    (ns after its period's scheduled start)."""
    late = []
    for _ in range(periods):
        start = clock.wait()
        late.append(time.now - start)
        time.now += step_us * US
        clock.note_work(step_us * US)
    return late


def test_one_slow_rehearsal_does_not_end_the_rehearsals(fake) -> None:
    """The first rehearsal takes 0.7 of the period (cold), the rest 50 us: the reserve follows
    the recent step times, so every later period still rehearses (a reserve of twice the last
    rehearsal alone would exceed the period and never rehearse again)."""
    time = fake()
    durations = iter([700] + [50] * 1000)

    def warm() -> None:
        time.now += next(durations) * US

    clock = Clock(PERIOD_US * 1e-6, True, 200e-6, warm)
    run(clock, time, 100, step_us=50)
    assert clock.warmed >= 98  # the first period has no step time yet


def test_late_wake_ups_are_learnt_and_the_periods_start_on_time(fake) -> None:
    """Every sleep wakes 150 us late, more than the 50 us spin: after a few periods the sleep
    ends early enough that the rehearsal and the period's start are on time."""
    time = fake(late_us=150)
    clock = Clock(PERIOD_US * 1e-6, True, 50e-6, lambda: setattr(time, "now", time.now + 40 * US))
    late = run(clock, time, 60, step_us=40)
    assert max(late[20:]) <= READINGS
    assert clock.warmed >= 55
    assert clock.margin() >= 150 * US


def test_a_rehearsal_that_does_not_fit_is_skipped(fake) -> None:
    """A step of 0.45 of the period leaves no room for a rehearsal of the same length after the
    sleep's margin (reserve capped at half the period): the period starts on time without."""
    time = fake()
    clock = Clock(PERIOD_US * 1e-6, True, 400e-6, lambda: setattr(time, "now", time.now + 450 * US))
    late = run(clock, time, 20, step_us=450)
    assert clock.warmed <= 1
    assert max(late[1:]) <= READINGS


def test_an_unpaced_clock_returns_at_once(fake) -> None:
    time = fake()
    clock = Clock(PERIOD_US * 1e-6, False, 200e-6, lambda: None)
    before = time.now
    clock.wait()
    assert time.now - before <= READINGS and not time.slept and clock.warmed == 0


def test_a_schedule_a_whole_period_behind_starts_again_from_now(fake) -> None:
    time = fake()
    clock = Clock(PERIOD_US * 1e-6, True, 200e-6)
    clock.wait()
    time.now += 3 * PERIOD_US * US  # a stall
    start = clock.wait()
    assert time.now - start <= READINGS
