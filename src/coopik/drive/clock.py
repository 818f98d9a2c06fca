"""The loop's period schedule: when to wake, when to rehearse the step, when the period starts.

A paced period (on ``time.perf_counter_ns``, monotonic) ends in three parts:

1. **sleep** until the rehearsal's start less a wake-up margin: the larger of `Clock`'s
   ``spin`` and the 90th percentile of how late the recent sleeps woke (at most a quarter of
   the period; on the 2-core VM of ``benchmarks/wake.py`` a 0.8 ms sleep woke 26-54 us late
   at the median, 0.2-2 ms at the p99: the margin is learnt);
2. **rehearse** (`warm`, the step once at the last state, discarded) from twice the recent
   step time before the period's start (at most half the period), when at least 1.5 times
   the step time is left;
3. **spin** to the period's start, so the step that counts starts on time and finds its code and
   data in the caches: on that VM a fixed workload of 38-45 us back to back took 70-102 us
   after a 0.9 ms sleep and 28-49 us after one run of itself (``benchmarks/RESULTS.md``).

The step time is the median of the last rehearsals and real steps (`Clock.note_work`) together:
a rehearsal that ran slow once (preempted, cold) cannot stop the rehearsals, since the real
steps keep the estimate current.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

import numpy as np

WINDOW = 32
"""How many recent step times and wake-ups the estimates are taken over."""
WAKE_QUANTILE = 90.0
"""The percentile of the recent wake-up lateness the sleep ends early by."""


class Clock:
    """The period's schedule; `wait` returns the period's start (ns).

    `period_s`: the period (s). `paced`: False returns at once (a lock-step backend, or a loop
    run back to back). `spin_s`: the least time (s) the sleep ends before the rehearsal's start.
    `warm`: the rehearsal (None: none).
    """

    def __init__(
        self, period_s: float, paced: bool, spin_s: float, warm: Callable[[], None] | None = None
    ) -> None:
        self.period = round(period_s * 1e9)
        self.paced = paced
        self.spin = round(spin_s * 1e9)
        self.warm = warm
        self.warmed = 0
        """How many times `warm` ran."""
        self.next: int | None = None
        self._work: deque[int] = deque(maxlen=WINDOW)
        self._late_wakes: deque[int] = deque(maxlen=WINDOW)

    def note_work(self, ns: int) -> None:
        """A real step's time (ns), for the rehearsal's reserve."""
        self._work.append(ns)

    def step_time(self) -> int:
        """The recent median step time (ns; 0 before any)."""
        return int(np.median(self._work)) if self._work else 0

    def margin(self) -> int:
        """How long before the rehearsal's start the sleep ends (ns): `spin`, or the recent
        wake-ups' lateness at `WAKE_QUANTILE` (at most a quarter of the period) when larger."""
        late = int(np.percentile(self._late_wakes, WAKE_QUANTILE)) if self._late_wakes else 0
        return max(self.spin, min(late, self.period // 4))

    def wait(self) -> int:
        """Sleep, rehearse, then spin, to the next period's start (paced), or return now (not
        paced). A schedule a whole period behind starts again from now."""
        now = time.perf_counter_ns()
        if not self.paced:
            return now
        if self.next is None or now >= self.next + self.period:
            self.next = now
        work = self.step_time()
        reserve = 0 if self.warm is None else min(2 * work, self.period // 2)
        rehearse_at = self.next - reserve
        wake = rehearse_at - self.margin()
        if wake > now:
            time.sleep((wake - now) * 1e-9)
            self._late_wakes.append(max(time.perf_counter_ns() - wake, 0))
        while time.perf_counter_ns() < rehearse_at:
            pass
        before = time.perf_counter_ns()
        if self.warm is not None and 2 * (self.next - before) >= 3 * work > 0:
            self.warm()
            self._work.append(time.perf_counter_ns() - before)
            self.warmed += 1
        while time.perf_counter_ns() < self.next:
            pass
        start, self.next = self.next, self.next + self.period
        return start
