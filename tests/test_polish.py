"""The polish step of the QP routes against independent truth: the closed forms (exact on
equality-only problems) and the best of every active set, enumerated."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from coopik.problem import SolveStatus, TaskProblem
from coopik.solvers import make_solver
from coopik.solvers.polish import polish

QP_ROUTES = ("qp:daqp", "qp:quadprog", "qp:osqp", "daqp-direct", "proxqp-direct")
ACTIVE_SET = ("qp:daqp", "qp:quadprog", "daqp-direct")
"""The routes that must solve these problems (the iterative ones may stop at their budgets)."""


def wide_weights(rng: np.random.Generator, k: int) -> np.ndarray:
    """Weights spanning ``10^+-3``, the spread that made the QP answers wrong."""
    return 10.0 ** rng.uniform(-3, 3, k)


@pytest.mark.parametrize("seed", range(5))
def test_equality_only_answers_equal_the_closed_form(seed: int) -> None:
    """Without inequalities the optimum is eq. 15's minimiser, which the closed form computes
    on ``Q J_C`` directly: every QP route's SOLVED answer costs no more than it (to 1e-9
    relative), and the active-set routes solve every one."""
    rng = np.random.default_rng(seed)
    n, m, k = 9, 3, 5
    problem = TaskProblem(
        rng.standard_normal((m, n)),
        rng.standard_normal(m),
        rng.standard_normal((k, n)),
        rng.standard_normal(k),
        wide_weights(rng, k),
    )
    truth = make_solver("closed-form").solve(problem)
    assert truth.status is SolveStatus.SOLVED
    for name in QP_ROUTES:
        answer = make_solver(name).solve(problem)
        if answer.status is not SolveStatus.SOLVED:
            assert name not in ACTIVE_SET, (name, answer.message)
            continue
        best = problem.objective(truth.qdot)
        excess = (problem.objective(answer.qdot) - best) / (1.0 + best)
        assert excess < 1e-9, (name, excess)


def enumerated_optimum(problem: TaskProblem) -> float:
    """The least cost over every subset of the inequality rows held with equality whose
    answer (the closed form's, those rows added to ``J_R``) meets every row: brute force."""
    G, h = problem.G, problem.h
    best = np.inf
    solver = make_solver("closed-form")
    for size in range(G.shape[0] + 1):
        for rows in itertools.combinations(range(G.shape[0]), size):
            rows = list(rows)
            equality = TaskProblem(
                np.vstack([problem.J_R, G[rows]]),
                np.concatenate([problem.xdot_R, h[rows]]),
                problem.J_C,
                problem.zdot,
                problem.weights,
            )
            answer = solver.solve(equality)
            if answer.status is SolveStatus.SOLVED and np.all(G @ answer.qdot <= h + 1e-9):
                best = min(best, problem.objective(answer.qdot))
    return best


@pytest.mark.parametrize("seed", range(8))
def test_inequality_answers_reach_the_enumerated_optimum(seed: int) -> None:
    """With inequality rows and weights spanning ``10^+-3``, every QP route's SOLVED answer
    costs no more than the best feasible active set (to 1e-6 relative); the active-set routes
    solve every one."""
    rng = np.random.default_rng(seed)
    n, m, k, p = 6, 1, 4, 5
    problem = TaskProblem(
        rng.standard_normal((m, n)),
        np.zeros(m),
        rng.standard_normal((k, n)),
        10 * rng.standard_normal(k),
        wide_weights(rng, k),
        G=rng.standard_normal((p, n)),
        h=rng.uniform(0.01, 0.1, p),  # qdot = 0 meets every row: feasible
    )
    best = enumerated_optimum(problem)
    assert np.isfinite(best)
    for name in QP_ROUTES:
        answer = make_solver(name).solve(problem)
        assert answer.status is SolveStatus.SOLVED or name not in ACTIVE_SET, answer.message
        if answer.status is SolveStatus.SOLVED:
            cost = problem.objective(answer.qdot)
            assert cost <= best + 1e-6 * (1 + best), (name, cost, best)


def test_an_answer_that_misses_a_row_is_not_polished() -> None:
    """polish starts only from an answer the verdict accepts: a point off the primary row is
    left to the verdict (to be FAILED), not silently repaired. Balanced rows (weights 1) are
    polished only when asked (an iterative backend's answer)."""
    problem = TaskProblem(np.eye(1, 3), [1.0], np.eye(3), np.ones(3), np.ones(3))
    assert polish(problem, np.zeros(3), always=True) is None
    start = np.array([1.0, 0.0, 0.0])
    assert polish(problem, start) is None
    polished = polish(problem, start, always=True)
    assert polished is not None and np.allclose(polished, [1.0, 1.0, 1.0])
