"""The time budget of a whole control step (`Controller(step_budget=...)`, YAML
``solver.step_budget``) and of one solve (`coopik.solvers.budget.solve_within`). No timing is
asserted: a budget of about zero must be reported, a generous one must change nothing."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

import coopik
from coopik.problem import SolveStatus, TaskProblem
from coopik.runner import run_case
from coopik.solvers import make_solver
from coopik.solvers._common import TIME_LIMIT
from coopik.solvers.budget import solve_within

PAPER = SCENARIOS / "paper.yaml"


def _case(solver: str, budget: float | None) -> coopik.Case:
    """The paper's obstacle case with `solver` and `budget` (``solver.step_budget``)."""
    case = coopik.load_scenario(PAPER).case("obstacle")
    case.spec.solver.name = solver
    case.spec.solver.step_budget = budget
    return case


def test_a_spent_step_budget_is_reported_and_stops_the_run() -> None:
    """A budget of 1 ns is spent before the solve: the first step is OVER_BUDGET with zero
    joint velocities, the run stops there saying so, and the metrics count it."""
    result = run_case(_case("qp:osqp", 1e-9), duration=0.05)
    record = result.record
    assert record.status == [SolveStatus.OVER_BUDGET]
    assert not record.qdot[0].any()
    assert "step budget of 1e-06 ms spent before the solve" in record.stopped_because
    assert record.over_budget_steps == 1
    assert result.metrics["over_budget_steps"] == 1
    assert result.metrics["status_counts"]["over_budget"] == 1


@pytest.mark.parametrize("solver", ["closed-form", "qp:osqp", "qp:proxqp", "proxqp-direct"])
def test_a_generous_step_budget_changes_nothing(solver: str) -> None:
    """With 10 s per step every answer is the one without a budget, bit for bit."""
    free = run_case(_case(solver, None), duration=0.1).record
    bounded = run_case(_case(solver, 10.0), duration=0.1)
    assert np.array_equal(bounded.record.qdot, free.qdot)
    assert bounded.record.status == free.status
    assert bounded.record.over_budget_steps == 0 and bounded.metrics["over_budget_steps"] == 0


def _problem() -> TaskProblem:
    rng = np.random.default_rng(0)
    return TaskProblem(
        rng.standard_normal((2, 5)), rng.standard_normal(2), np.eye(5), np.ones(5), np.ones(5)
    )


@pytest.mark.parametrize(
    ("name", "read"),
    [
        ("qp:osqp", lambda s: s.options["time_limit"]),
        ("qp:proxqp", lambda s: s.options["max_iter"]),
        ("proxqp-direct", lambda s: s.max_iter),
    ],
)
def test_a_solve_gets_its_budget_cut_in_proportion_and_restored(name, read, monkeypatch) -> None:
    """A tenth of `TIME_LIMIT` left: osqp's time limit and proxqp's iteration budgets are a
    tenth of theirs during the solve, and the solver's own afterwards."""
    solver = make_solver(name)
    full = read(solver)
    seen = []
    solve = solver.solve

    def spy(problem):
        seen.append(read(solver))
        return solve(problem)

    monkeypatch.setattr(solver, "solve", spy)
    answer = solve_within(solver, _problem(), TIME_LIMIT / 10)
    assert answer.status in (SolveStatus.SOLVED, SolveStatus.OVER_BUDGET)
    expected = max(1, int(full * 0.1)) if isinstance(full, int) else full * 0.1
    assert seen == [pytest.approx(expected)] and read(solver) == full


def test_an_exhausted_iteration_budget_is_over_budget() -> None:
    """qp:proxqp cut to one outer iteration runs out of it on a problem its full budget (20)
    solves, and says OVER_BUDGET: the cut budget is a real one."""
    assert make_solver("qp:proxqp").solve(_problem()).status is SolveStatus.SOLVED
    cut = solve_within(make_solver("qp:proxqp"), _problem(), TIME_LIMIT * 1e-9)
    assert cut.status is SolveStatus.OVER_BUDGET and "MAX_ITER" in cut.message


@pytest.mark.parametrize("budget", [0.0, -1.0, float("inf"), float("nan")])
def test_a_step_budget_must_be_positive_and_finite(budget: float) -> None:
    case = _case("closed-form", None)
    with pytest.raises(ValueError, match="step_budget must be > 0 and finite"):
        coopik.Controller(case.system, case.primary(), dt=case.spec.dt, step_budget=budget)
    with pytest.raises(ValueError, match="seconds must be > 0"):
        solve_within(make_solver("closed-form"), _problem(), budget if budget <= 0 else -1.0)


def test_the_yaml_step_budget_is_checked(tmp_path) -> None:
    document = yaml.safe_load(PAPER.read_text())
    document["solver"]["step_budget"] = -0.001
    path = tmp_path / "budget.yaml"
    path.write_text(yaml.safe_dump(document))
    with pytest.raises(coopik.ScenarioError, match=r"solver.step_budget"):
        coopik.load_scenario(path)
