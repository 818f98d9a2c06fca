"""Build one step's `TaskProblem` from its state (`coopik.state.StepState`) and a list of tasks."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .constraints import Constraint, InequalityRows
from .problem import TaskProblem
from .state import StepState
from .tasks.base import PrimaryTask, SecondaryTask, TaskRows


def build_problem(
    state: StepState,
    primary: PrimaryTask,
    secondary: Sequence[SecondaryTask] = (),
    damping: float = 0.0,
    constraints: Sequence[Constraint] = (),
) -> TaskProblem:
    """The step problem of `primary`, `secondary` and `constraints` at `state` (`stack_rows`
    of their rows)."""
    return stack_rows(
        primary.rows(state),
        [task.rows(state) for task in secondary],
        damping,
        [constraint.rows(state) for constraint in constraints],
    )


def stack_rows(
    main: TaskRows,
    rows: Sequence[TaskRows],
    damping: float = 0.0,
    limits: Sequence[InequalityRows] = (),
) -> TaskProblem:
    """Stack the primary rows as ``(J_R, xdot_R)``, the secondary ones as ``J_C`` and the
    constraints' as ``G qdot <= h`` and ``lb <= qdot <= ub``.

    Bounds from several constraints intersect (the largest ``lb``, the smallest ``ub``); with
    no constraint the problem has no inequalities at all.
    """
    nq = main.J.shape[1]
    return TaskProblem(
        J_R=main.J,
        xdot_R=main.target,
        J_C=np.vstack([r.J for r in rows]) if rows else np.zeros((0, nq)),
        zdot=np.concatenate([r.target for r in rows]) if rows else np.zeros(0),
        weights=np.concatenate([r.weights for r in rows]) if rows else np.zeros(0),
        damping=damping,
        labels=tuple(label for r in rows for label in r.labels),
        **_inequalities(limits),
    )


def _inequalities(limits: Sequence[InequalityRows]) -> dict[str, Any]:
    """`TaskProblem`'s ``lb, ub, G, h, inequality_labels`` from the constraints' rows."""
    if not limits:
        return {}
    lbs = [r.lb for r in limits if r.lb is not None]
    ubs = [r.ub for r in limits if r.ub is not None]
    return {
        "lb": np.max(lbs, axis=0) if lbs else None,
        "ub": np.min(ubs, axis=0) if ubs else None,
        "G": np.vstack([r.G for r in limits]),
        "h": np.concatenate([r.h for r in limits]),
        "inequality_labels": tuple(label for r in limits for label in r.labels),
    }
