"""Constraints that cannot all hold: `diagnose` names the conflicting rows, the QP solvers say
so in their message, and the controller's two policies (``stop`` and ``relax``) on the shipped
infeasible scenario."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import SCENARIOS

import coopik
from coopik.problem import SolveStatus, TaskProblem
from coopik.solvers import describe, diagnose, relax

INFEASIBLE = SCENARIOS / "infeasible.yaml"
NAMES = ("j0", "j1", "j2")


def _problem(**hard) -> TaskProblem:
    """Three joints, the primary task ``qdot_0 = 1``, no secondary rows."""
    return TaskProblem(np.eye(1, 3), [1.0], np.zeros((0, 3)), [], [], 0.0, **hard)


def test_diagnose_names_exactly_the_conflicting_bound():
    problem = _problem(
        lb=np.array([-1.0, -1.0, -np.inf]),
        ub=np.array([0.5, np.inf, 1.0]),  # joint 0's bound is the conflict
        G=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        h=np.array([0.2, 5.0]),
        inequality_labels=("collision_dampers:a|b", "collision_dampers:c|d"),
    )
    assert sorted(diagnose(problem, NAMES)) == ["primary[0]", "upper bound of j0"]
    assert sorted(diagnose(problem)) == ["primary[0]", "upper bound of joint 0"]
    message = describe(problem, diagnose(problem, NAMES))
    assert message == "infeasible: the primary task (primary[0]) conflicts with upper bound of j0"


def test_an_infeasible_step_solves_its_elastic_problem_once(monkeypatch):
    """The solver's message and the controller's names come from one elastic solve per
    problem (it was solved twice per infeasible step); another problem gets its own."""
    from coopik.solvers import infeasibility

    solved = []
    solve = infeasibility._solve_elastic
    monkeypatch.setattr(
        infeasibility, "_solve_elastic", lambda problem: solved.append(problem) or solve(problem)
    )
    bounds = {"lb": np.array([-1.0, -1.0, -np.inf]), "ub": np.array([0.5, np.inf, 1.0])}
    problem, other = _problem(**bounds), _problem(**bounds)
    assert diagnose(problem) == ["primary[0]", "upper bound of joint 0"]
    assert diagnose(problem, NAMES) == ["primary[0]", "upper bound of j0"]
    assert solved == [problem]
    diagnose(other)
    assert solved == [problem, other]


def test_diagnose_names_exactly_the_conflicting_row():
    problem = _problem(
        lb=np.full(3, -2.0),
        ub=np.full(3, 2.0),
        G=np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
        h=np.array([0.2, 0.3, np.inf]),
        inequality_labels=("collision_dampers:a|b", "collision_dampers:c|d", "free"),
    )
    conflicts = diagnose(problem, NAMES, ["relative:x"])
    assert sorted(conflicts) == ["collision_dampers:c|d", "relative:x"]


def test_diagnose_finds_nothing_in_a_feasible_problem():
    problem = _problem(ub=np.full(3, 2.0), G=np.array([[0.0, 1.0, 0.0]]), h=np.array([0.1]))
    assert diagnose(problem, NAMES) == []


@pytest.mark.parametrize(
    "name", [name for name in coopik.available_solvers() if not name.startswith("closed-form")]
)
def test_an_infeasible_qp_names_the_conflict_in_its_message(name):
    """Every QP route, qp:daqp and qp:quadprog included (they said failed: qpsolvers keeps no
    code of theirs, so the elastic diagnosis decides)."""
    problem = _problem(ub=np.array([0.5, np.inf, 1.0]))
    solution = coopik.solve(problem, name)
    assert solution.status is SolveStatus.INFEASIBLE and not solution.ok
    assert solution.message.startswith(
        "infeasible: the primary task (primary[0]) conflicts with upper bound of joint 0"
    )
    assert np.isfinite(solution.qdot).all() and not solution.qdot.any()


def test_relax_keeps_the_hard_constraints_and_gives_up_the_primary_task():
    problem = _problem(ub=np.array([0.5, np.inf, 1.0]), G=np.array([[0.0, 1.0, 0.0]]), h=[0.2])
    solution = relax(problem)
    assert solution.status is SolveStatus.RELAXED and solution.ok
    np.testing.assert_allclose(solution.qdot, [0.5, 0.0, 0.0], atol=1e-8)
    assert problem.inequality_violation(solution.qdot) <= 1e-12
    assert solution.primary_residual == pytest.approx(0.5, abs=1e-8)


def test_the_controller_checks_its_policy():
    case = coopik.load_scenario(INFEASIBLE).case("stop")
    with pytest.raises(ValueError, match="on_infeasible"):
        coopik.Controller(case.system, case.primary(), dt=0.01, on_infeasible="ignore")


def test_stop_ends_the_run_cleanly_and_names_the_conflict():
    result = coopik.run_case(coopik.load_scenario(INFEASIBLE).case("stop"))
    record, metrics = result.record, result.metrics
    assert not metrics["completed"]
    assert 1.0 < record.t[-1] < 5.5  # after the short runs of the shipped-scenario tests
    assert record.status[-1] is SolveStatus.INFEASIBLE
    assert all(s is SolveStatus.SOLVED for s in record.status[:-1])
    reason = metrics["stopped_because"]
    assert reason == record.stopped_because
    assert reason.startswith(f"step {record.steps - 1} (t = ")
    assert "infeasible: the primary task (relative:" in reason
    assert "iiwa_joint_4" in reason and "collision_dampers:panda_link" in reason
    for array in (record.q, record.qdot, record.error, record.min_distance):
        assert np.isfinite(array).all()
    assert metrics["relaxed_steps"] == 0 and metrics["max_relaxation"] == 0.0


def test_relax_completes_within_the_hard_constraints_and_records_the_relaxation(tmp_path):
    case = coopik.load_scenario(INFEASIBLE).case("relax")
    result = coopik.run_case(case)
    metrics = result.metrics
    assert metrics["completed"] and metrics["stopped_because"] is None
    assert metrics["steps"] == round(case.spec.duration / case.spec.dt)
    assert metrics["relaxed_steps"] >= 1
    assert metrics["relaxed_steps"] == metrics["status_counts"]["relaxed"]
    assert metrics["status_counts"]["infeasible"] == metrics["status_counts"]["failed"] == 0
    relaxation = result.record.relaxation
    assert np.count_nonzero(relaxation) == metrics["relaxed_steps"]
    assert metrics["max_relaxation"] == pytest.approx(relaxation.max()) and relaxation.max() > 0
    # The hard constraints, checked from the CSV: joints inside their limits by the margin,
    # every watched pair apart.
    folder = result.save(tmp_path)
    with open(folder / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    system = case.system
    q = np.array(rows[1:], dtype=float)[:, 1 : 1 + system.nq]
    assert np.isfinite(q).all()
    margin = case.spec.constraints.joint_positions.margin
    assert np.all(q >= system.lower + margin - 1e-9) and np.all(q <= system.upper - margin + 1e-9)
    proximity = case.proximity()
    distances = []
    for qk in q:
        system.update(qk)
        distances.append(proximity.read().min_distance)
    # the dampers' promise: the safety distance, less at most a millimetre of Euler overshoot
    assert min(distances) >= case.spec.constraints.collision_dampers.safety_distance - 1e-3
    assert metrics["active_constraints"]["collision_dampers"]["count"] > 0
