"""Run a scenario's cases: the Python API behind ``coopik run``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .assemble import StepState
from .results import CaseResult
from .scenario import Case, Scenario, load_scenario


def run_case(
    case: Case,
    *,
    solver: str | None = None,
    duration: float | None = None,
    keep_problems: bool = False,
    on_step: Callable[[int, int], None] | None = None,
) -> CaseResult:
    """Run one case from its ``q0`` (`solver` and `duration` override the file's)."""
    controller = case.controller(solver)
    labels = controller.primary.rows(StepState.at(case.system, case.q0)).labels
    record = controller.run(
        case.q0,
        duration if duration is not None else case.spec.duration,
        keep_problems=keep_problems,
        on_step=on_step,
    )
    margin = np.minimum(case.system.upper - record.q, record.q - case.system.lower)
    return CaseResult(
        case=case.name,
        solver=controller.solver.name,
        joint_names=case.system.joint_names,
        error_labels=labels,
        record=record,
        joint_margin=margin,
        scenario=str(case.source.resolve()),
        watched=controller.proximity.summary() if controller.proximity is not None else {},
    )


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
