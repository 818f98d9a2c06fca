"""Run a scenario's cases: the Python API behind ``coopik run``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .constraints import InequalityRows
from .controller import Controller, Record
from .defaults import MAX_STEPS
from .results import CaseResult
from .robots.acceleration import published_limits
from .scenario import Case, Scenario, ScenarioError, load_scenario
from .state import StepState
from .trajectory import PoseTrajectory

Result = TypeVar("Result", bound=CaseResult)

ACTIVE_TOLERANCE = 1e-6
"""A hard row ``g qdot <= h`` counts as active when ``g qdot >= h - tol (1 + |h|)``."""


def planned_steps(case: Case, duration: float | None = None, max_steps: int = MAX_STEPS) -> int:
    """How many control steps `case` takes over `duration` (None: the file's); a
    `ScenarioError` naming ``duration`` and ``dt`` when that is more than `max_steps`, or
    less than one."""
    seconds = duration if duration is not None else case.spec.duration
    ratio = seconds / case.spec.dt
    if not ratio <= max_steps:  # also catches an overflow to inf
        raise ScenarioError(
            f"{case.source} (case {case.name!r}): duration / dt = {seconds:g} / "
            f"{case.spec.dt:g} = {ratio:.3g} steps, more than the limit of {max_steps}: "
            "check the units, or allow more with --max-steps"
        )
    if round(ratio) < 1:
        raise ScenarioError(
            f"{case.source} (case {case.name!r}): duration {seconds:g} s is shorter than one "
            f"step (dt = {case.spec.dt:g} s)"
        )
    return round(ratio)


def active_constraint_steps(
    controller: Controller, record: Record, tol: float = ACTIVE_TOLERANCE
) -> dict[str, list[int]]:
    """Per hard constraint of `controller`, the steps of `record` at which one of its rows
    (or bounds) held with equality: each step's rows are rebuilt at the recorded state."""
    out: dict[str, list[int]] = {c.name: [] for c in controller.constraints}
    if not out:
        return out
    for k in range(record.steps):
        previous = record.qdot[k - 1] if k else np.zeros(controller.system.nq)
        state = StepState.at(
            controller.system, record.q[k], record.t[k], controller.proximity, previous
        )
        for constraint in controller.constraints:
            if _any_active(constraint.rows(state), record.qdot[k], tol):
                out[constraint.name].append(k)
    return out


def _any_active(rows: InequalityRows, qdot: np.ndarray, tol: float) -> bool:
    """True when `qdot` meets one of `rows` (or its bounds) with equality, to `tol`."""
    if rows.G.shape[0] and np.any(rows.G @ qdot >= rows.h - tol * (1 + np.abs(rows.h))):
        return True
    for bound, sign in ((rows.ub, 1.0), (rows.lb, -1.0)):
        if bound is None:
            continue
        finite = np.isfinite(bound)
        slack = sign * (bound[finite] - qdot[finite])
        if np.any(slack <= tol * (1 + np.abs(bound[finite]))):
            return True
    return False


def run_case(
    case: Case,
    *,
    solver: str | None = None,
    duration: float | None = None,
    keep_problems: bool = False,
    on_step: Callable[[int, int], None] | None = None,
    max_steps: int = MAX_STEPS,
) -> CaseResult:
    """Run one case from its ``q0`` (`solver` and `duration` override the file's); refused
    (`ScenarioError`) when it would take more than `max_steps` steps (`planned_steps`)."""
    planned_steps(case, duration, max_steps)
    controller = case.controller(solver)
    record = controller.run(
        case.q0,
        duration if duration is not None else case.spec.duration,
        keep_problems=keep_problems,
        on_step=on_step,
    )
    target = getattr(controller.primary, "target", None)  # the relative task's path
    return case_result(
        case,
        controller,
        record,
        constraint_steps=active_constraint_steps(controller, record),
        closest_pair=closest_pair(controller, record),
        relative_waypoints=target.waypoints() if isinstance(target, PoseTrajectory) else None,
    )


def case_result(
    case: Case,
    controller: Controller,
    record: Record,
    kind: type[Result] = CaseResult,  # type: ignore[assignment]
    **fields: Any,
) -> Result:
    """`record` of `case` run by `controller` as a `kind` (`CaseResult` or a subclass, whose
    own `fields` are given): what every run's result takes from the case and the controller
    (the system's limits and units, the error labels, the watched pairs, the joint margins)."""
    system = case.system
    return kind(
        case=case.name,
        solver=controller.solver.name,
        joint_names=system.joint_names,
        error_labels=controller.primary.rows(StepState.at(system, case.q0)).labels,
        record=record,
        joint_margin=np.minimum(system.upper - record.q, record.q - system.lower),
        scenario=str(case.source.resolve()),
        acceleration_limit=system.acceleration_limit,
        watched=controller.proximity.summary() if controller.proximity is not None else {},
        velocity_limit=system.velocity_limit,
        acceleration_published=published_limits(system.joint_names),
        joint_units=system.joint_units,
        **fields,
    )


def closest_pair(controller: Controller, record: Record) -> dict[str, object]:
    """The watched pair at `record`'s smallest distance: ``pair``, ``distance`` (m), ``t``
    (s); empty when nothing is watched. One distance query at that state."""
    proximity = controller.proximity
    if proximity is None or len(proximity) == 0 or not np.isfinite(record.min_distance).any():
        return {}
    k = int(np.argmin(record.min_distance))
    controller.system.update(record.q[k])
    pairs = proximity.read()
    if not pairs.distance.size:
        return {}
    i = int(np.argmin(pairs.distance))
    return {"pair": pairs.labels[i], "distance": float(pairs.distance[i]), "t": float(record.t[k])}


def run(
    scenario: Scenario | str | Path,
    case: str | None = None,
    *,
    solver: str | None = None,
    duration: float | None = None,
) -> CaseResult:
    """Run one case of a scenario (a `Scenario` or a path); None runs the first case."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return run_case(scenario.case(case), solver=solver, duration=duration)
