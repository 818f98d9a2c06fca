"""What a sleep costs a paced loop on this machine, without coopik (issue 20).

    OPENBLAS_NUM_THREADS=1 python benchmarks/wake.py [--periods 1500]

Pinned to the last core at ``SCHED_FIFO`` 10 (as ``coopik drive --realtime``), without and with
the CPU latency request (``/dev/cpu_dma_latency`` held at 0: `coopik.drive.realtime`), prints:

- how late ``time.sleep`` wakes (0.8 and 4 ms sleeps: a 1 kHz and a 200 Hz loop's);
- a fixed numpy workload (two 40x40 solves, about as long as a compiled step) timed back to
  back, after a 0.9 ms sleep, after a 0.9 ms spin, after a 4.9 ms sleep, and after a sleep
  followed by one run of the same workload (a rehearsal, `coopik.drive.clock`).

A workload slower after a sleep than back to back is the machine (its caches, or the host's
scheduling of a virtual CPU), not the loop; the rehearsal row shows what warming it back buys.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import struct
import time
from collections.abc import Callable, Iterator

import numpy as np

A = np.random.default_rng(0).normal(size=(40, 40))
B = A @ A.T + 40 * np.eye(40)


def work() -> None:
    """The fixed workload."""
    x = np.ones(40)
    for _ in range(2):
        x = np.linalg.solve(B, x)


def spin(seconds: float) -> None:
    end = time.perf_counter_ns() + round(seconds * 1e9)
    while time.perf_counter_ns() < end:
        pass


@contextlib.contextmanager
def cpu_latency_zero(on: bool) -> Iterator[bool]:
    """The CPU latency request held at 0 while the block runs (when `on` and permitted)."""
    if not on:
        yield False
        return
    try:
        fd = os.open("/dev/cpu_dma_latency", os.O_WRONLY)
    except OSError:
        yield False
        return
    try:
        os.write(fd, struct.pack("i", 0))
        yield True
    finally:
        os.close(fd)


def lateness_us(sleep_s: float, count: int) -> np.ndarray:
    late = []
    for _ in range(count):
        before = time.perf_counter_ns()
        time.sleep(sleep_s)
        late.append(time.perf_counter_ns() - before - sleep_s * 1e9)
    return np.array(late) / 1e3


def workload_us(gap: Callable[[], None], count: int) -> np.ndarray:
    times = []
    for _ in range(count):
        gap()
        before = time.perf_counter_ns()
        work()
        times.append(time.perf_counter_ns() - before)
    return np.array(times[count // 10 :]) / 1e3


GAPS: dict[str, Callable[[], None]] = {
    "back to back": lambda: None,
    "after a 0.9 ms sleep": lambda: time.sleep(9e-4),
    "after a 0.9 ms spin": lambda: spin(9e-4),
    "after a 4.9 ms sleep": lambda: time.sleep(4.9e-3),
    "after a 0.8 ms sleep + rehearsal": lambda: (time.sleep(8e-4), work()),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=1500)
    args = parser.parse_args()
    os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    except OSError as exc:
        print(f"SCHED_FIFO refused ({exc.strerror}): running without")
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    for wanted in (False, True):
        with cpu_latency_zero(wanted) as held:
            label = "CPU latency 0" if held else "default idle"
            if wanted and not held:
                print("/dev/cpu_dma_latency not writable: skipped")
                continue
            for sleep_s in (8e-4, 4e-3):
                late = lateness_us(sleep_s, args.periods)
                print(
                    f"{label}: {sleep_s * 1e3:.1f} ms sleep wakes late by p50 "
                    f"{np.median(late):.0f} us, p99 {np.percentile(late, 99):.0f} us, "
                    f"max {late.max():.0f} us"
                )
            for name, gap in GAPS.items():
                us = workload_us(gap, args.periods)
                print(
                    f"{label}: workload {name}: p50 {np.median(us):.0f} us, "
                    f"p99 {np.percentile(us, 99):.0f} us"
                )


if __name__ == "__main__":
    main()
