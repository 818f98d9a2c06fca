"""A fuzz suite over step problems: every solver on hostile random problems and on the stored
repro problems, each answer checked against independent truth (`coopik.bench.fuzz`: an LP for
feasibility, the best answer's cost for optimality). Bounded in time: a few seconds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopik.bench.fuzz import COST_TOL, classify, feasible, fuzz_problem
from coopik.problem import SolveStatus, TaskProblem
from coopik.solvers import available_solvers, make_solver
from coopik.solvers.verdict import judge

REPRO = Path(__file__).parent / "data" / "repro"
NEVER = ("crashed", "nan", "wrong", "false_infeasible")
"""The outcomes the goal is zero of (over-budget solves are counted by the benchmark: whether
one happens may depend on the machine's load, and tests assert no timing)."""


def bad(problem: TaskProblem) -> list[str]:
    """Every solver's answer to `problem` that is in `NEVER`, described."""
    return [
        f"{v.solver}: {v.outcome} ({v.status}: {v.message[:120]})"
        for v in classify(problem, available_solvers())
        if v.outcome in NEVER
    ]


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_no_wrong_answer_and_no_false_infeasible_on_hostile_rows(seed: int) -> None:
    """Rows of J_R and G scaled 1e-4..1e4, damping 0 or 1e-4..1e4, infeasible pairs of rows,
    bounds; weights 0.1..10 (see the benchmark for wider weights)."""
    assert bad(fuzz_problem(np.random.default_rng(seed), cost_decades=1.0)) == []


@pytest.mark.parametrize(
    "path", sorted(p for p in REPRO.glob("*.npz") if p.stem != "p225_tiny_JC"), ids=lambda p: p.stem
)
def test_the_repro_problems_stay_fixed(path: Path) -> None:
    data = np.load(path)
    problem = TaskProblem(**{k: float(data[k]) if k == "damping" else data[k] for k in data.files})
    assert bad(problem) == []


def test_the_lp_truth_tells_feasible_from_infeasible() -> None:
    """The independent truth itself: a pair of contradicting rows is infeasible, the same
    rows with room between them feasible."""
    g = np.array([[1.0, 2.0, 0.0]])
    J = np.array([[0.0, 0.0, 1.0]])

    def problem(gap: float) -> TaskProblem:
        return TaskProblem(J, [1.0], np.zeros((0, 3)), [], [], G=np.vstack([g, -g]), h=[0, gap])

    assert feasible(problem(0.5)) and not feasible(problem(-0.5))


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_no_wrong_answer_with_weights_spanning_six_decades(seed: int) -> None:
    """The benchmark's default draw (weights ``10^+-3``), where the QP routes gave 294 wrong
    answers in 20,000 solves before the polish step."""
    assert bad(fuzz_problem(np.random.default_rng(seed), cost_decades=3.0)) == []


@pytest.mark.parametrize("seed", [10, 49, 93, 245, 606, 1058, 1578])
def test_wide_weights_give_the_optimum_on_every_qp_route(seed: int) -> None:
    """Weights spanning up to 7e5 (``10^+-3``): these problems had QP answers marked solved
    that cost more than the best answer (the QP's Hessian squares the weights; before the
    polish step 294 such answers in 2,500 problems), or that the first polish rules got wrong."""
    assert bad(fuzz_problem(np.random.default_rng(seed), cost_decades=3.0)) == []


@pytest.mark.parametrize(
    ("seed", "solver"),
    [(10, "proxqp-direct"), (50, "qp:proxqp"), (93, "proxqp-direct"), (720, "qp:osqp")],
)
def test_a_spent_budget_is_finished_by_the_polish(seed: int, solver: str) -> None:
    """Feasible undamped problems (P's condition ~1e14, from its floor) on which the iterative
    backend runs out of its budget (`benchmarks/fuzz_solvers.py`, weights 10^+-3): from its
    last iterate the polish reaches the optimum, every row met and the cost daqp's; without
    the polish the step stays OVER_BUDGET."""
    problem = fuzz_problem(np.random.default_rng(seed), cost_decades=3.0)
    unpolished = make_solver(solver)
    unpolished.polish_spent = False
    assert unpolished.solve(problem).status is SolveStatus.OVER_BUDGET
    answer = make_solver(solver).solve(problem)
    assert answer.status is SolveStatus.SOLVED, answer.message
    assert "polished from its last iterate" in answer.message
    assert judge(problem, answer.qdot) == ""
    best = problem.objective(make_solver("qp:daqp").solve(problem).qdot)
    assert problem.objective(answer.qdot) <= best + COST_TOL * (1.0 + abs(best))
