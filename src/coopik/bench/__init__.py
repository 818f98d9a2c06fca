"""Benchmark and cross-check the solvers on real step problems: the library behind ``coopik bench``.

Record the `TaskProblem` of every step of scenario runs (`record_problems`), or draw random
well-posed ones (`random_problems`), then replay the same sequence to every solver
(`replay`): each solver object is made once and answers the problems in order (warm starts
carry over), each problem is timed over ``repeat`` passes (its time is the minimum), and each
answer is compared with the reference ``closed-form-pinv`` (``qp:quadprog`` on problems with
inequalities, which the closed forms refuse). `BenchResult.summary` gives one row
per solver (success rate, median / p90 / p99 time, shifted geometric mean relative to the
fastest, largest deviation from the reference, largest primary residual),
`BenchResult.disagreements` the problems where a solver and the reference differ, and
`BenchResult.to_json` every raw number. `time_steps` times whole control steps by phase;
`measure_latency` runs cases at their control period, alone and beside a competing process.

Example::

    from coopik.bench import format_table, record_problems, replay

    problems = record_problems(["configs/scenarios/paper.yaml"], duration=0.5)
    result = replay(problems, ["closed-form", "daqp-direct"], repeat=3)
    print(format_table(result))
    assert not result.disagreements(1e-6)
"""

from .latency import LatencyRun, competing_load, format_latency, measure_latency
from .measure import (
    INEQUALITY_REFERENCE,
    REFERENCE,
    SHIFT,
    BenchResult,
    Disagreement,
    SolverRun,
    check_solvers,
    machine_info,
    replay,
    shifted_geometric_mean,
)
from .problems import (
    DEFAULT_SCENARIO,
    RecordedProblem,
    RecordedRun,
    default_scenario,
    random_problems,
    record_problems,
    record_runs,
)
from .report import format_check, format_table, plot_times, write_json
from .steps import STEP_REPEAT, StepTiming, format_steps, time_steps

__all__ = [
    "DEFAULT_SCENARIO",
    "INEQUALITY_REFERENCE",
    "REFERENCE",
    "SHIFT",
    "STEP_REPEAT",
    "BenchResult",
    "Disagreement",
    "LatencyRun",
    "RecordedProblem",
    "RecordedRun",
    "SolverRun",
    "StepTiming",
    "check_solvers",
    "competing_load",
    "default_scenario",
    "format_check",
    "format_latency",
    "format_steps",
    "format_table",
    "machine_info",
    "measure_latency",
    "plot_times",
    "random_problems",
    "record_problems",
    "record_runs",
    "replay",
    "shifted_geometric_mean",
    "time_steps",
    "write_json",
]
