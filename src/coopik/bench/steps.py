"""Where a whole control step's time goes, per solver, at a case's closest approach."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..defaults import STEP_REPEAT
from ..threads import one_blas_thread
from ..timing import PHASES, step_breakdown
from .problems import ProgressCallback, RecordedRun


@dataclass(frozen=True, eq=False)
class StepTiming:
    """`coopik.timing.step_breakdown` of one case and solver at one recorded state.

    Attributes:
        source, case: where the state comes from.
        solver: the solver of the timed controller.
        step, t: the control step (closest approach of the recorded run) and its time (s).
        min_distance: the smallest watched distance there (m; inf if no pair is watched).
        seconds: median seconds of each phase in `coopik.timing.PHASES` (``fast``: NaN when
            the fast step does not compile the controller).
    """

    source: str
    case: str
    solver: str
    step: int
    t: float
    min_distance: float
    seconds: dict[str, float]

    def to_json(self) -> dict:
        """JSON-ready, times in us (min_distance null when no pair is watched, ``fast`` null
        when the fast step was not timed)."""
        finite = self.min_distance < float("inf")
        return {
            "source": self.source,
            "case": self.case,
            "solver": self.solver,
            "step": self.step,
            "t": self.t,
            "min_distance": self.min_distance if finite else None,
            "phases_us": {
                phase: s * 1e6 if math.isfinite(s) else None for phase, s in self.seconds.items()
            },
        }


def time_steps(
    runs: Sequence[RecordedRun],
    solvers: Sequence[str],
    repeat: int = STEP_REPEAT,
    on_progress: ProgressCallback | None = None,
) -> list[StepTiming]:
    """Time one control step and its phases for every run and solver, at the run's closest
    approach (`RecordedRun.closest_approach`); `on_progress(label, done, total)`."""
    out = []
    for run in runs:
        k = run.closest_approach()
        record = run.result.record
        q, t = record.q[k], float(record.t[k])
        previous = record.qdot[k - 1] if k > 0 else None
        for j, solver in enumerate(solvers, 1):
            with one_blas_thread():
                controller = run.case.controller(solver)
                seconds = step_breakdown(controller, q, t, repeat, previous)
            out.append(
                StepTiming(
                    run.source, run.case.name, solver, k, t, float(record.min_distance[k]), seconds
                )
            )
            if on_progress is not None:
                on_progress(f"step {run.case.name}", j, len(solvers))
    return out


def _cell(seconds: float) -> str:
    """One table cell in us, ``-`` for a phase that was not timed."""
    return f"{seconds * 1e6:>11.1f}" if math.isfinite(seconds) else f"{'-':>11}"


def format_steps(timings: Sequence[StepTiming]) -> str:
    """The breakdown tables (us, medians), one block per case."""
    width = max([len("solver"), *(len(x.solver) for x in timings)])
    lines: list[str] = []
    block = None
    for x in timings:
        if (x.source, x.case) != block:
            block = (x.source, x.case)
            where = f"{x.min_distance:.4f} m" if x.min_distance < float("inf") else "no pairs"
            if lines:
                lines.append("")
            lines.append(f"{x.source} {x.case}: step {x.step}, t = {x.t:.3f} s ({where})")
            lines.append(f"{'solver':<{width}}" + "".join(f"{p:>11}" for p in PHASES))
        lines.append(f"{x.solver:<{width}}" + "".join(_cell(x.seconds[p]) for p in PHASES))
    return "\n".join(lines)
