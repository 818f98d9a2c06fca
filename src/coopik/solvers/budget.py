"""One solve within a time budget: the iterative backends' own limits cut to what remains.

`coopik.Controller`'s ``step_budget`` bounds the whole control step; what is left of it when
the problem is built is the solve's. osqp is given it as its ``time_limit``; proxqp, which has
no clock, gets its outer-iteration budget cut in proportion (its full budget is sized to end
within `coopik.solvers._common.TIME_LIMIT`). The other solvers are not cut: the closed forms
and the active-set backends (daqp, quadprog) finish in a bounded number of factorisations.
A backend that runs out of the cut budget says OVER_BUDGET: unlike a spent full budget, its
last iterate is not polished (``polish_spent``, `coopik.solvers._common.finish_spent`), as
that would take time the step no longer has.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from coopik.problem import Solution, TaskProblem
from coopik.solvers._common import TIME_LIMIT, Solver
from coopik.solvers.direct import ProxQPDirect
from coopik.solvers.qp import QPSolver

__all__ = ["solve_within"]


def solve_within(solver: Solver, problem: TaskProblem, seconds: float) -> Solution:
    """``solver.solve(problem)`` with the solver's time or iteration budget no larger than
    `seconds` allow (see the module docstring); the solver's own settings are restored after.
    With `seconds` at or above `TIME_LIMIT` nothing is cut."""
    if not seconds > 0:
        raise ValueError(f"seconds must be > 0, got {seconds}")
    fraction = min(seconds / TIME_LIMIT, 1.0)
    with _cut(solver, fraction), _no_polish_spent(solver, fraction < 1.0):
        return solver.solve(problem)


@contextmanager
def _cut(solver: Solver, fraction: float) -> Iterator[None]:
    """The solver's budgets scaled by `fraction` (of `TIME_LIMIT`) while the block runs."""
    if isinstance(solver, QPSolver) and solver.backend in ("osqp", "proxqp"):
        key = "time_limit" if solver.backend == "osqp" else "max_iter"
        saved: Any = solver.options.get(key)
        if saved is not None:
            solver.options[key] = _scaled(saved, fraction)
        try:
            yield
        finally:
            if saved is not None:
                solver.options[key] = saved
    elif isinstance(solver, ProxQPDirect):
        saved = solver.max_iter
        solver.max_iter = _scaled(saved, fraction)
        try:
            yield
        finally:
            solver.max_iter = saved
    else:
        yield


@contextmanager
def _no_polish_spent(solver: Solver, cut: bool) -> Iterator[None]:
    """The solver's ``polish_spent`` off while the block runs, if its budget is `cut`."""
    saved = getattr(solver, "polish_spent", None)
    if cut and saved is not None:
        solver.polish_spent = False  # type: ignore[attr-defined]
    try:
        yield
    finally:
        if saved is not None:
            solver.polish_spent = saved  # type: ignore[attr-defined]


def _scaled(budget: float, fraction: float) -> Any:
    """`budget` times `fraction`: seconds as they are, iterations rounded down but at least 1."""
    if isinstance(budget, int):
        return max(1, int(budget * fraction))
    return budget * fraction
