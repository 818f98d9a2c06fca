"""Step latency at the control period, with and without a competing CPU-bound process.

An on-line controller must answer every step before the next control period starts, every
time: a median says little, the tail says whether a robot can use it. `measure_latency` runs
each case as `coopik.Controller.run` does (its own step, one BLAS thread), but paced at the
case's ``dt``: after each step it sleeps until the next period starts. It does so once alone
and once beside a process that burns a core (`competing_load`), as on a robot PC running other
programs. Per run it keeps every step's time (the controller's own measure) and every step's
response (from its period's start to its end); a step whose response exceeds ``dt`` missed its
deadline. Step 0 is not counted: the pacing starts from its end.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario import Case
from .problems import ProgressCallback, chosen_cases

PERCENTILES = (50.0, 99.0, 99.9)
"""The step-time percentiles reported, besides the worst step."""

BURN = "while True: pass"
"""The competing load: one Python process spinning on a core."""


@contextmanager
def competing_load() -> Iterator[subprocess.Popen]:
    """A CPU-bound process (`BURN`) running for the block; killed, by its own handle, after."""
    process = subprocess.Popen([sys.executable, "-c", BURN])
    try:
        time.sleep(0.2)  # let it get scheduled before the first step
        yield process
    finally:
        process.kill()
        process.wait()


@dataclass(frozen=True, eq=False)
class LatencyRun:
    """One case run at its control period.

    Attributes:
        source, case: where the case comes from.
        load: whether the competing process ran.
        dt: the control period (s).
        step_seconds: every step's time (`coopik.Record.step_seconds`), step 0 excluded.
        response_seconds: per step, its end minus its period's start (step 0 excluded).
        fast_steps: steps the compiled kernel answered (`coopik.Record.fast_steps`).
    """

    source: str
    case: str
    load: bool
    dt: float
    step_seconds: np.ndarray
    response_seconds: np.ndarray
    fast_steps: int

    @property
    def misses(self) -> int:
        """Steps that ended after their period did (response above ``dt``)."""
        return int(np.count_nonzero(self.response_seconds > self.dt))

    def summary(self) -> dict[str, Any]:
        """JSON-ready: the step-time percentiles and worst (us), the misses, the step counts."""
        us = self.step_seconds * 1e6
        return {
            "source": self.source,
            "case": self.case,
            "load": self.load,
            "dt_us": self.dt * 1e6,
            "steps": int(us.size),
            "fast_steps": self.fast_steps,
            **{f"p{p:g}_us": float(np.percentile(us, p)) for p in PERCENTILES},
            "worst_us": float(us.max()),
            "worst_response_us": float(self.response_seconds.max() * 1e6),
            "deadline_misses": self.misses,
        }


def run_paced(
    case: Case, duration: float | None = None, fast: bool | None = None
) -> tuple[np.ndarray, np.ndarray, int]:
    """Run `case` with each step started at its control period: ``(step_seconds,
    response_seconds, fast_steps)``, step 0 excluded from both arrays. `fast` overrides the
    file's ``solver.fast`` (True: the compiled step, `coopik.fast`; False: the reference step;
    None: the file's, by default compiled where it can be)."""
    dt = case.spec.dt
    ends: list[float] = []

    def pace(done: int, total: int) -> None:
        now = time.perf_counter()
        ends.append(now)
        start = ends[0] + (done - 1) * dt  # this step's period start (step 0: its own end)
        wait = start + dt - time.perf_counter()
        if wait > 0:
            time.sleep(wait)

    controller = case.controller(fast=fast)  # its run warms up, untimed, before step 0
    record = controller.run(
        case.q0, duration if duration is not None else case.spec.duration, on_step=pace
    )
    starts = ends[0] + dt * np.arange(len(ends))
    response = (np.array(ends) - starts)[1:]
    return record.step_seconds[1:], response, record.fast_steps


def measure_latency(
    scenario_paths: Sequence[str | Path],
    case: str | None = None,
    *,
    duration: float | None = None,
    loads: Sequence[bool] = (False, True),
    fast: bool | None = None,
    on_progress: ProgressCallback | None = None,
) -> list[LatencyRun]:
    """`run_paced` for every case of every scenario (or only `case`), once per entry of
    `loads` (True: beside `competing_load`); `fast` as in `run_paced`;
    `on_progress(label, done, total)` per run."""
    runs = []
    for source, c in chosen_cases(scenario_paths, case, duration=duration):
        if round((duration or c.spec.duration) / c.spec.dt) < 2:
            raise ValueError(f"{source} (case {c.name!r}): a latency run needs two steps or more")
        for load in loads:
            if on_progress is not None:
                on_progress(f"latency {c.name}{' +load' if load else ''}", 0, 1)
            if load:
                with competing_load():
                    steps, response, compiled = run_paced(c, duration, fast)
            else:
                steps, response, compiled = run_paced(c, duration, fast)
            runs.append(LatencyRun(source, c.name, load, c.spec.dt, steps, response, compiled))
            if on_progress is not None:
                on_progress(f"latency {c.name}{' +load' if load else ''}", 1, 1)
    return runs


def format_latency(runs: Sequence[LatencyRun]) -> str:
    """One row per run: step-time percentiles and worst (us), deadline misses."""
    width = max([len("case"), *(len(r.case) for r in runs)])
    head = (
        f"{'case':<{width}}  {'load':<5}{'dt (ms)':>8}{'steps':>7}{'fast':>6}"
        + "".join(f"{f'p{p:g}':>9}" for p in PERCENTILES)
        + f"{'worst':>9}{'misses':>8}"
    )
    lines = [head + "   (step times in us)", "-" * len(head)]
    for r in runs:
        s = r.summary()
        lines.append(
            f"{r.case:<{width}}  {'yes' if r.load else 'no':<5}{r.dt * 1e3:>8.1f}{s['steps']:>7}"
            f"{s['fast_steps']:>6}"
            + "".join(f"{s[f'p{p:g}_us']:>9.0f}" for p in PERCENTILES)
            + f"{s['worst_us']:>9.0f}{s['deadline_misses']:>8}"
        )
    return "\n".join(lines)
