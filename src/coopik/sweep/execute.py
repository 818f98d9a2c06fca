"""One run of a sweep, as a worker runs it: never raises, always returns its table row."""

from __future__ import annotations

import time
from functools import cache
from typing import Any

from threadpoolctl import threadpool_limits

from ..runner import run_case
from .plan import SweepPlan, case_for, metric_value
from .schema import SUCCESS

OK = "ok"
FAILED = "failed"


@cache
def one_blas_thread() -> threadpool_limits:
    """Limit this process's BLAS and OpenMP pools to one thread (once per process).

    Workers share the cores: a BLAS pool per worker oversubscribes them, and on 14 x 14
    matrices that turns sub-millisecond solves into multi-millisecond ones (DESIGN.md).
    """
    return threadpool_limits(limits=1)


def execute(plan: SweepPlan, index: int) -> dict[str, Any]:
    """Run `index` of `plan`: its row (index, seed, parameters, status, error, success,
    metrics, wall time). Any exception, including a scenario made invalid by the run's
    values, becomes a ``failed`` row with its message; so does a run the controller ended
    early (infeasible constraints, a solver failure)."""
    one_blas_thread()
    started = time.perf_counter()
    row: dict[str, Any] = {"index": index, "seed": plan.seed(index), **plan.parameters(index)}
    metrics: dict[str, Any] = {}
    try:
        result = run_case(case_for(plan, index))
        metrics = result.metrics
        error = None if metrics["completed"] else _why_incomplete(metrics, result.record.status)
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}"
    ok = error is None
    row["status"] = OK if ok else FAILED
    row["error"] = error
    row[SUCCESS] = ok and not metrics["collided"] and not metrics["joint_limits_violated"]
    for name in plan.spec.metrics:
        row[name] = metric_value(metrics, name)
    row["wall_time"] = time.perf_counter() - started
    return row


def _why_incomplete(metrics: dict[str, Any], status: list) -> str:
    if metrics["stopped_because"]:
        return f"stopped: {metrics['stopped_because']}"
    last = status[-1].value if status else "none"
    return f"the last step ended {last}"
