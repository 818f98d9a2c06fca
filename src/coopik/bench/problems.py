"""The problems a benchmark replays: recorded from scenario runs, or random and well posed."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..defaults import DEFAULT_SCENARIO
from ..problem import TaskProblem
from ..results import CaseResult
from ..runner import run_case
from ..scenario import Case, ScenarioError, load_scenario

RANDOM_SOURCE = "random"
"""The `RecordedProblem.source` of generated problems."""

MAX_CONDITION = 1e3
"""A random ``J_R`` is drawn again until its condition number is below this."""

ProgressCallback = Callable[[str, int, int], None]
"""``on_progress(label, done, total)``: one label per run or per solver."""


@dataclass(frozen=True, eq=False)
class RecordedProblem:
    """One step problem and where it came from.

    Attributes:
        source: the scenario file as given, or ``"random"``.
        case: the case name (for random problems: their size and seed).
        step: the control step index within the case's run (or the index of the draw).
        problem: the `TaskProblem` itself.
    """

    source: str
    case: str
    step: int
    problem: TaskProblem

    @property
    def label(self) -> str:
        """``source/case/step N``, to name the problem in a report."""
        return f"{self.source}/{self.case}/step {self.step}"


@dataclass(frozen=True, eq=False)
class RecordedRun:
    """One case's run, kept so that its problems and states can be looked at again."""

    source: str
    case: Case
    result: CaseResult

    def problems(self) -> list[RecordedProblem]:
        """The step problem of every step of the run, in order."""
        return [
            RecordedProblem(self.source, self.case.name, k, problem)
            for k, problem in enumerate(self.result.record.problems)
        ]

    def closest_approach(self) -> int:
        """The step at which the watched pairs come closest (step 0 if none is watched)."""
        record = self.result.record
        distances = record.min_distance[: record.steps]
        return int(np.argmin(distances)) if np.isfinite(distances).any() else 0


def default_scenario() -> Path:
    """`DEFAULT_SCENARIO` (relative to the current directory); ScenarioError if it is missing."""
    if not DEFAULT_SCENARIO.is_file():
        raise ScenarioError(
            f"the default scenario {DEFAULT_SCENARIO} does not exist in the current directory "
            f"({Path.cwd()}): run from the repository root or name a SCENARIO.yaml"
        )
    return DEFAULT_SCENARIO


def record_runs(
    scenario_paths: Sequence[str | Path],
    case: str | None = None,
    *,
    duration: float | None = None,
    on_progress: ProgressCallback | None = None,
) -> list[RecordedRun]:
    """Run every case of every scenario (or only `case`) with the file's own solver.

    All files are loaded and checked before the first run, so a bad file fails fast with a
    ScenarioError. `duration` overrides the files' durations; `on_progress(case, step, total)`
    reports each run's steps.
    """
    runs = []
    for source, c in chosen_cases(scenario_paths, case, duration=duration):
        on_step = None if on_progress is None else _labelled(on_progress, c.name)
        result = run_case(c, duration=duration, keep_problems=True, on_step=on_step)
        runs.append(RecordedRun(source, c, result))
    return runs


def chosen_cases(
    scenario_paths: Sequence[str | Path], case: str | None = None, *, duration: float | None = None
) -> list[tuple[str, Case]]:
    """``(source, case)`` for every case of every scenario (or only `case`), all loaded and
    checked first; ScenarioError for a bad file or a `duration` shorter than a case's step."""
    scenarios = [(str(path), load_scenario(path)) for path in scenario_paths]
    chosen: list[tuple[str, Case]] = []
    for source, scenario in scenarios:
        cases = [scenario.case(case)] if case else list(scenario.cases.values())
        chosen += [(source, c) for c in cases]
    for source, c in chosen:
        seconds = c.spec.duration if duration is None else duration
        if round(seconds / c.spec.dt) < 1:
            raise ScenarioError(
                f"{source} (case {c.name!r}): duration {seconds} s is shorter than one step "
                f"of {c.spec.dt} s"
            )
    return chosen


def _labelled(on_progress: ProgressCallback, label: str) -> Callable[[int, int], None]:
    """`on_progress` with its label bound."""
    return lambda done, total: on_progress(label, done, total)


def record_problems(
    scenario_paths: Sequence[str | Path],
    case: str | None = None,
    *,
    duration: float | None = None,
    on_progress: ProgressCallback | None = None,
) -> list[RecordedProblem]:
    """The step problem of every step of the scenario runs (see `record_runs`), in order."""
    runs = record_runs(scenario_paths, case, duration=duration, on_progress=on_progress)
    return [p for run in runs for p in run.problems()]


def random_problems(
    n: int, nq: int, m: int, k: int, seed: int = 0, damping: float = 0.0
) -> list[RecordedProblem]:
    """`n` independent random well-posed problems with `nq` joints, `m` primary rows, `k`
    secondary rows.

    Entries of ``J_R``, ``xdot_R``, ``J_C`` and ``zdot`` are standard normal; ``J_R`` has full
    row rank (it is drawn again until its condition number is below `MAX_CONDITION`); weights
    are uniform in [0.1, 10]. The same `seed` gives the same problems.
    """
    if n < 0 or k < 0 or not 1 <= m <= nq:
        raise ValueError(f"need n >= 0, k >= 0 and 1 <= m <= nq; got n={n}, nq={nq}, m={m}, k={k}")
    rng = np.random.default_rng(seed)
    case = f"nq={nq} m={m} k={k} seed={seed}"
    out = []
    for i in range(n):
        while True:
            J_R = rng.standard_normal((m, nq))
            s = np.linalg.svd(J_R, compute_uv=False)
            if s[-1] * MAX_CONDITION > s[0]:
                break
        problem = TaskProblem(
            J_R=J_R,
            xdot_R=rng.standard_normal(m),
            J_C=rng.standard_normal((k, nq)),
            zdot=rng.standard_normal(k),
            weights=rng.uniform(0.1, 10.0, k),
            damping=damping,
        )
        out.append(RecordedProblem(RANDOM_SOURCE, case, i, problem))
    return out
