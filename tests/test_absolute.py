"""The absolute task (the frame halfway between the hands): its rows, and carry.yaml's object
path as a secondary task and as a priority level below the relative task."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, random_q

import coopik
from coopik.scenario import scenario_from_document
from coopik.tasks import constant_target, pose_error
from coopik.trajectory import pose_from

CARRY = SCENARIOS / "carry.yaml"


def test_absolute_rows_reduce_the_error_and_are_named(pair):
    rng = np.random.default_rng(21)
    q = random_q(pair, rng, 0.6)
    goal = pair.absolute_pose(q) @ pose_from([0.02, 0.01, -0.02], rpy=[0.03, -0.02, 0.05])
    task = coopik.AbsoluteTask(constant_target(goal), position_gain=1.0, orientation_gain=1.0)
    state = coopik.StepState.at(pair, q)
    rows = task.rows(state)
    assert rows.labels == tuple(f"absolute:{c}" for c in ("x", "y", "z", "rx", "ry", "rz"))
    np.testing.assert_allclose(rows.J, pair.absolute_jacobian(q), atol=0)
    qdot = np.linalg.lstsq(rows.J, rows.target, rcond=None)[0]
    before = np.linalg.norm(task.error(state))
    after = np.linalg.norm(task.error(coopik.StepState.at(pair, q + 0.1 * qdot)))
    assert after < 0.95 * before
    position_only = coopik.AbsoluteTask(constant_target(goal), orientation=False)
    assert position_only.rows(state).labels == ("absolute:x", "absolute:y", "absolute:z")
    with pytest.raises(ValueError, match="position, orientation or both"):
        coopik.AbsoluteTask(constant_target(goal), position=False, orientation=False)


def _check_carry(scenario: coopik.Scenario) -> None:
    case = scenario.case("cooperative")
    result = coopik.run_case(case)
    system = case.system
    start = system.relative_pose(case.q0)
    relative = [np.abs(pose_error(start, system.relative_pose(q))).max() for q in result.record.q]
    assert max(relative) < 1e-4  # the grip is held all along
    goal = pose_from([0.5, 0.2, 0.6], rpy=[np.pi, 0.0, 0.3])
    assert np.abs(pose_error(goal, system.absolute_pose(result.record.q[-1]))).max() < 1e-3


def test_carry_moves_the_object_along_its_path_as_a_secondary_task():
    _check_carry(coopik.load_scenario(CARRY))


def test_carry_with_the_object_as_a_priority_level():
    document = yaml.safe_load(CARRY.read_text())
    document["priority"] = ["absolute"]
    document["cases"] = {"cooperative": document["cases"]["cooperative"]}
    scenario = scenario_from_document(document, CARRY)
    assert scenario.case("cooperative").controller().solver.name.startswith("hierarchy")
    _check_carry(scenario)
