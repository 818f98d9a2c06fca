"""Every case of every shipped scenario: the compiled step either answers every step with the
reference's qdot along the whole run, or is refused by name (`coopik.fast.SUPPORTED`); the
default run (compiled) answers every step by the kernel or names why not (``fast_declined``)."""

from __future__ import annotations

import re

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

import coopik
from coopik.documents import case_specs, read_document
from coopik.fast import FastStep, UnsupportedStepError
from coopik.problem import SolveStatus
from coopik.runner import run_case
from coopik.scenario import scenario_from_document

TOL = 1e-9
"""rad/s, relative to ``1 + |qdot|``: near a kinematic singularity (singularities.yaml) the
answer is large and as sensitive to round-off as its size."""

NOT_COMPILED = {("priorities", "tool-first"): "solver 'hierarchy:qp-cascade'"}
"""The shipped cases the kernel does not compile yet, and the part its refusal names."""

ANSWERED = (SolveStatus.SOLVED, SolveStatus.DAMPED)
"""The reference's statuses the kernel must reproduce (it declines INFEASIBLE and RELAXED
steps, which the reference's diagnosis answers)."""

CASES = [
    (path, name)
    for path in sorted(SCENARIOS.glob("*.yaml"))
    for name in case_specs(read_document(path), path)  # the names, without building the cases
]


def same_along(controller: coopik.Controller, record: coopik.Record) -> int:
    """At every state the reference's `record` (a run of `controller`) visits, the kernel must
    give its qdot, except at steps the reference did not solve plainly (infeasible or relaxed),
    which it declines; its status (SOLVED or DAMPED) must be the reference's.
    Returns the number of steps the kernel answered."""
    assert record.fast_steps == 0, "pass a controller with fast=False: the reference"
    fast = FastStep(controller)
    previous = np.vstack([np.zeros(controller.system.nq), record.qdot[:-1]])
    answered = 0
    for k, (q, t, prev) in enumerate(zip(record.q[:-1], record.t, previous, strict=False)):
        answer, ok = fast._kernel_solve(q, float(t), prev)
        plain = record.status[k] in ANSWERED
        assert ok or not plain, f"the kernel declined a {record.status[k].value} step at t = {t}"
        if ok:
            assert fast._status is record.status[k], f"t = {t}"  # SOLVED, or DAMPED
            expected = record.qdot[k]
            tol = TOL * (1.0 + np.abs(expected).max())
            np.testing.assert_allclose(answer, expected, rtol=0, atol=tol, err_msg=f"t = {t}")
            answered += 1
    return answered


@pytest.mark.parametrize(("path", "name"), CASES, ids=[f"{p.stem}:{n}" for p, n in CASES])
def test_shipped_case_is_compiled_and_equal_or_refused_by_name(path, name) -> None:
    case = coopik.load_scenario(path).case(name)
    controller = case.controller(fast=False)
    refused = NOT_COMPILED.get((path.stem, name))
    if refused is not None:
        with pytest.raises(UnsupportedStepError, match=refused):
            FastStep(controller)
        metrics = run_case(case).metrics  # the default runs the reference step and says why
        assert metrics["fast_steps"] == 0 and refused in metrics["fast_declined"]
        return
    record = controller.run(case.q0, case.spec.duration)
    solved = sum(status in ANSWERED for status in record.status)
    assert solved >= 0.99 * record.steps > 0
    assert same_along(controller, record) >= solved
    metrics = run_case(case).metrics  # the default: the compiled step
    assert metrics["steps"] == record.steps and metrics["fast_steps"] >= solved
    assert_declined_steps_named(metrics)


def assert_declined_steps_named(metrics: dict) -> None:
    """Every step the kernel did not answer is counted under a reason in ``fast_declined``."""
    declined = metrics["steps"] - metrics["fast_steps"]
    reason = metrics["fast_declined"]
    if declined == 0:
        assert reason is None
        return
    counted = re.findall(r"(?:^|; )(\d+) steps?: \S", reason)
    assert sum(map(int, counted)) == declined, reason


def test_hand_pose_with_position_and_orientation_matches_reference() -> None:
    document = yaml.safe_load((SCENARIOS / "hold_orientation.yaml").read_text())
    document.pop("cases")
    document["secondary"]["hand_pose"] = [
        {"hand": 1, "position": True, "orientation": True, "weight": 0.5},
        {"hand": 2, "position": True, "orientation": False, "weight": 0.2},
    ]
    case = scenario_from_document(document, SCENARIOS / "hold_orientation.yaml").case("base")
    controller = case.controller(fast=False)
    record = controller.run(case.q0, case.spec.duration)
    assert record.active_rows["hand1_pose"].min() == 6
    assert record.active_rows["hand2_position"].min() == 3
    steps = round(case.spec.duration / case.spec.dt)
    assert same_along(controller, record) == steps


@pytest.mark.parametrize(
    "priority",
    [["hand1_orientation", "hand2_orientation"], ["hand2_orientation", "hand1_orientation"]],
    ids=["tray-first", "tool-first"],
)
def test_null_space_hierarchy_is_compiled_in_either_order(priority) -> None:
    """Both priority orders of priorities.yaml by the null-space method (tool-first ships with
    the QP cascade, which stays declined): the kernel's qdot is the reference's at every step,
    and the default run answers every step by the kernel."""
    document = yaml.safe_load((SCENARIOS / "priorities.yaml").read_text())
    document.pop("cases")
    document["priority"] = priority
    case = scenario_from_document(document, SCENARIOS / "priorities.yaml").case()
    controller = case.controller(fast=False)
    assert controller.solver.name == "hierarchy:null-space"
    steps = round(case.spec.duration / case.spec.dt)
    assert same_along(controller, controller.run(case.q0, case.spec.duration)) == steps
    metrics = run_case(case).metrics
    assert metrics["fast_steps"] == metrics["steps"] == steps
    assert metrics["fast_declined"] is None
