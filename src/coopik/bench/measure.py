"""Replay the same problems to every solver: times, statuses and distance to the reference.

Every solver object is made once with `make_solver` and answers the whole problem sequence in
order, so warm starts carry over from one problem to the next as in a run. With ``repeat > 1``
the sequence is replayed ``repeat`` times; a problem's time is the MINIMUM over the passes
(the least disturbed measurement on a shared machine), and its answer, status and deviation
are those of the first pass (the one that starts cold, as a run does). Only ``solve`` is
timed (``perf_counter_ns``, garbage collection off, one BLAS thread: `coopik.threads`);
failed solves count in the times too.

The reference is ``closed-form-pinv``: eq. 15 (or its damped extension) written literally, the
exact answer of the same (damped) problem. It refuses problems with inequalities (UNSUPPORTED,
as every closed form does): those are referred to ``qp:quadprog`` instead, an exact active-set
method independent of the direct solvers. A deviation is ``max |qdot - qdot_ref|`` (rad/s),
measured on the answer as returned, and only where both the solver and the reference report
success (`Solution.ok`): a solver that refuses a problem is not compared on it. On problems with
inequalities each successful answer's violation (`TaskProblem.inequality_violation`) is kept.
"""

from __future__ import annotations

import gc
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import __version__
from ..defaults import REFERENCE
from ..problem import SolveStatus, TaskProblem
from ..solvers import available_solvers, make_solver
from ..threads import one_blas_thread
from .problems import ProgressCallback, RecordedProblem

INEQUALITY_REFERENCE = "qp:quadprog"
"""The reference on the problems `REFERENCE` refuses (those with inequalities)."""

SHIFT = 10e-6
"""The shift (s) of the shifted geometric mean, qpbenchmark's 10 us."""


def shifted_geometric_mean(seconds: np.ndarray, shift: float = SHIFT) -> float:
    """``exp(mean(log(t + shift))) - shift``: a mean time that one outlier cannot dominate."""
    return float(np.exp(np.mean(np.log(np.asarray(seconds) + shift))) - shift)


def machine_info() -> dict[str, Any]:
    """The machine and software the times were measured on."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "coopik": __version__,
        "cpu_count": os.cpu_count(),
    }


@dataclass(frozen=True, eq=False)
class SolverRun:
    """One solver's answers to the problem sequence.

    Attributes:
        name: the solver.
        seconds: ``(problems, repeat)`` wall time of every solve.
        status: each problem's `SolveStatus` value (first pass).
        deviation: ``max |qdot - qdot_ref|`` per problem; NaN where the solver or the
            reference did not succeed.
        primary_residual: ``||J_R qdot - xdot_R||`` per problem.
        inequality_violation: per problem, ``TaskProblem.inequality_violation`` of the answer;
            NaN where the problem has no inequalities or the solver did not succeed.
        changed_after_return: per problem, whether the returned ``Solution.qdot`` had changed
            by the end of the pass (the solver reuses the array it returned: a bug).
        messages: the message of every problem that did not succeed, by index.
    """

    name: str
    seconds: np.ndarray
    status: tuple[str, ...]
    deviation: np.ndarray
    primary_residual: np.ndarray
    inequality_violation: np.ndarray
    changed_after_return: np.ndarray
    messages: dict[int, str] = field(default_factory=dict)

    @property
    def times(self) -> np.ndarray:
        """Seconds per problem: the minimum over the repeats."""
        return self.seconds.min(axis=1)

    @property
    def ok(self) -> np.ndarray:
        """Per problem, whether the solver succeeded (solved or damped)."""
        return np.array([s in ("solved", "damped") for s in self.status], dtype=bool)


@dataclass(frozen=True, eq=False)
class Disagreement:
    """A problem on which a solver and the reference both succeeded but differ."""

    solver: str
    index: int
    problem: RecordedProblem
    deviation: float

    def __str__(self) -> str:
        """``solver on source/case/step N: max |qdot - qdot_ref| = X rad/s``."""
        return (
            f"{self.solver} on {self.problem.label} (problem {self.index}): "
            f"max |qdot - qdot_ref| = {self.deviation:.3e} rad/s"
        )


def _max_or_none(values: np.ndarray) -> float | None:
    """The largest finite value, or None when there is none."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None


@dataclass(frozen=True, eq=False)
class BenchResult:
    """What `replay` measured: every solver's `SolverRun` on the same problems."""

    problems: tuple[RecordedProblem, ...]
    runs: dict[str, SolverRun]
    reference: str
    inequality_reference: str
    reference_status: tuple[str, ...]
    repeat: int
    machine: dict[str, Any]

    def summary(self) -> list[dict[str, Any]]:
        """One row per solver, fastest (smallest shifted geometric mean) first.

        ``refused`` counts the problems the solver declined as posed (UNSUPPORTED: a closed
        form asked for inequalities), ``failed`` those it accepted and did not solve (failed,
        infeasible, over budget); ``success_rate`` is over the accepted ones, so refusing a
        problem is not counted as failing it. Times (us) are over all problems, failed ones
        included. ``max_deviation``,
        ``max_primary_residual`` and ``max_inequality_violation`` are over the problems the
        solver solved (None if it solved none; the violation also None when none of them has
        inequalities).
        """
        sgm = {name: shifted_geometric_mean(run.times) for name, run in self.runs.items()}
        fastest = min(sgm.values(), default=0.0)
        rows = []
        for name, run in self.runs.items():
            us = run.times * 1e6
            ok = run.ok
            refused = sum(status == SolveStatus.UNSUPPORTED.value for status in run.status)
            accepted = len(ok) - refused
            rows.append(
                {
                    "solver": name,
                    "problems": len(ok),
                    "succeeded": int(ok.sum()),
                    "refused": refused,
                    "failed": accepted - int(ok.sum()),
                    "success_rate": float(ok.sum()) / accepted if accepted else 0.0,
                    "median_us": float(np.median(us)),
                    "p90_us": float(np.percentile(us, 90)),
                    "p99_us": float(np.percentile(us, 99)),
                    "sgm_us": sgm[name] * 1e6,
                    "sgm_ratio": sgm[name] / fastest if fastest > 0 else 1.0,
                    "compared": int(np.isfinite(run.deviation).sum()),
                    "max_deviation": _max_or_none(run.deviation),
                    "max_primary_residual": _max_or_none(
                        np.where(ok, run.primary_residual, np.nan)
                    ),
                    "max_inequality_violation": _max_or_none(run.inequality_violation),
                    "changed_after_return": int(run.changed_after_return.sum()),
                }
            )
        return sorted(rows, key=lambda row: row["sgm_us"])

    def disagreements(self, tolerance: float = 1e-6) -> list[Disagreement]:
        """Every (solver, problem) where both it and the reference succeeded and
        ``max |qdot - qdot_ref| > tolerance`` (absolute, rad/s), in solver then problem order."""
        out = []
        for name, run in self.runs.items():
            for i in np.flatnonzero(np.nan_to_num(run.deviation, nan=0.0) > tolerance):
                out.append(Disagreement(name, int(i), self.problems[i], float(run.deviation[i])))
        return out

    def to_json(self) -> dict[str, Any]:
        """Everything, JSON-ready (NaN written as null): settings, machine, problems, the
        summary and every solver's raw per-problem numbers (times in us)."""
        return {
            "settings": {
                "repeat": self.repeat,
                "time": "minimum over the repeats of each problem (times_us); all in times_us_all",
                "reference": self.reference,
                "inequality_reference": self.inequality_reference,
                "deviation": "max |qdot - qdot_ref| (rad/s), null unless both succeeded",
                "sgm_shift_us": SHIFT * 1e6,
            },
            "machine": self.machine,
            "problems": [
                {
                    "source": p.source,
                    "case": p.case,
                    "step": p.step,
                    "nq": p.problem.nq,
                    "primary_rows": int(p.problem.J_R.shape[0]),
                    "secondary_rows": int(p.problem.J_C.shape[0]),
                    "damping": p.problem.damping,
                }
                for p in self.problems
            ],
            "reference_status": list(self.reference_status),
            "summary": self.summary(),
            "solvers": {
                name: {
                    "times_us": (run.times * 1e6).tolist(),
                    "times_us_all": (run.seconds * 1e6).tolist(),
                    "status": list(run.status),
                    "deviation": _nullable(run.deviation),
                    "primary_residual": run.primary_residual.tolist(),
                    "inequality_violation": _nullable(run.inequality_violation),
                    "changed_after_return": [
                        int(i) for i in np.flatnonzero(run.changed_after_return)
                    ],
                    "messages": {str(i): m for i, m in run.messages.items()},
                }
                for name, run in self.runs.items()
            },
        }


def _nullable(values: np.ndarray) -> list[float | None]:
    """`values` as a list with None for NaN."""
    return [float(v) if np.isfinite(v) else None for v in values]


def check_solvers(names: Sequence[str]) -> list[str]:
    """`names` as a list; ValueError naming the unknown ones and listing the installed ones."""
    installed = available_solvers()
    unknown = [name for name in names if name not in installed]
    if unknown:
        raise ValueError(
            f"unknown solver{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
            f"installed: {', '.join(installed)}"
        )
    return list(names)


def replay(
    problems: Sequence[RecordedProblem | TaskProblem],
    solvers: Sequence[str] | None = None,
    repeat: int = 1,
    on_progress: ProgressCallback | None = None,
    reference: str = REFERENCE,
    inequality_reference: str = INEQUALITY_REFERENCE,
) -> BenchResult:
    """Time `solvers` (default: all available) on `problems`, in order, `repeat` times.

    A bare `TaskProblem` is named ``-/-/step i``. `on_progress(solver, done, total)` reports
    each solver's solves (and the reference's). The problems `reference` refuses (UNSUPPORTED:
    a closed form on inequalities) are answered by `inequality_reference`. Raises ValueError,
    before any timing, for an unknown solver name, no problems or ``repeat < 1``.
    """
    if repeat < 1:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    if not problems:
        raise ValueError("no problems to replay")
    recorded = tuple(
        p if isinstance(p, RecordedProblem) else RecordedProblem("-", "-", i, p)
        for i, p in enumerate(problems)
    )
    names = check_solvers(available_solvers() if solvers is None else solvers)
    check_solvers([reference, inequality_reference])
    objects = {name: make_solver(name) for name in names}
    ref_solver, fallback = make_solver(reference), make_solver(inequality_reference)
    ref = []
    for i, p in enumerate(recorded, 1):
        answer = ref_solver.solve(p.problem)
        if answer.status is SolveStatus.UNSUPPORTED:
            answer = fallback.solve(p.problem)
        ref.append(answer)
        if on_progress is not None:
            on_progress("reference", i, len(recorded))
    ref_qdot = [sol.qdot.copy() if sol.ok else None for sol in ref]
    with one_blas_thread():
        runs = {
            name: _run(name, objects[name], recorded, ref_qdot, repeat, on_progress)
            for name in names
        }
    return BenchResult(
        problems=recorded,
        runs=runs,
        reference=reference,
        inequality_reference=inequality_reference,
        reference_status=tuple(sol.status.value for sol in ref),
        repeat=repeat,
        machine=machine_info(),
    )


def _run(
    name: str,
    solver: Any,
    problems: tuple[RecordedProblem, ...],
    ref_qdot: list[np.ndarray | None],
    repeat: int,
    on_progress: ProgressCallback | None,
) -> SolverRun:
    """One solver's passes over the sequence (garbage collection off while timing)."""
    count = len(problems)
    seconds = np.empty((count, repeat))
    deviation = np.full(count, np.nan)
    residual = np.empty(count)
    violation = np.full(count, np.nan)
    status: list[str] = []
    messages: dict[int, str] = {}
    returned, copies = [], []
    changed = np.zeros(count, dtype=bool)
    clock = time.perf_counter_ns
    enabled = gc.isenabled()
    gc.disable()
    try:
        for r in range(repeat):
            for i, p in enumerate(problems):
                start = clock()
                solution = solver.solve(p.problem)
                seconds[i, r] = (clock() - start) * 1e-9
                if r == 0:
                    qdot = solution.qdot.copy()
                    returned.append(solution.qdot)
                    copies.append(qdot)
                    status.append(solution.status.value)
                    residual[i] = solution.primary_residual
                    if not solution.ok:
                        messages[i] = solution.message
                    else:
                        if p.problem.has_inequalities:
                            violation[i] = p.problem.inequality_violation(qdot)
                        if ref_qdot[i] is not None:
                            deviation[i] = float(np.abs(qdot - ref_qdot[i]).max(initial=0.0))
                if on_progress is not None:
                    on_progress(name, r * count + i + 1, repeat * count)
            if r == 0:
                changed = np.array(
                    [not np.array_equal(a, b) for a, b in zip(returned, copies, strict=True)],
                    dtype=bool,
                )
                returned, copies = [], []
    finally:
        if enabled:
            gc.enable()
    return SolverRun(
        name=name,
        seconds=seconds,
        status=tuple(status),
        deviation=deviation,
        primary_residual=residual,
        inequality_violation=violation,
        changed_after_return=changed,
        messages=messages,
    )
