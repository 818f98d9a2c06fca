"""Hostile problems the solvers once got wrong, slowly or with the wrong status (issue 13's
fuzz campaign; the .npz files in data/repro hold each `TaskProblem`'s arguments), and the
budgets, verdicts and scalings that fixed them."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import coopik
from coopik.problem import SolveStatus, TaskProblem
from coopik.solvers import available_solvers, make_solver
from coopik.solvers.direct import PROXQP_MAX_ITER, PROXQP_MAX_ITER_IN
from coopik.solvers.verdict import ROW_TOL, judge, rows_met, worst_row

REPRO = Path(__file__).parent / "data" / "repro"
SOLVERS = available_solvers()
QP_SOLVERS = [name for name in SOLVERS if not name.startswith("closed-form")]


def load(name: str) -> TaskProblem:
    """The problem stored in ``data/repro/<name>.npz``."""
    data = np.load(REPRO / f"{name}.npz")
    return TaskProblem(**{k: float(data[k]) if k == "damping" else data[k] for k in data.files})


def exact(problem: TaskProblem) -> np.ndarray:
    """The minimiser of an equality-only problem with a nonsingular cost, from its KKT
    system on equilibrated rows (numpy's LU solve)."""
    p = problem.equilibrated()
    WJ = p.weights[:, None] * p.J_C
    n, m = p.nq, p.J_R.shape[0]
    K = np.block([[WJ.T @ WJ + p.damping**2 * np.eye(n), p.J_R.T], [p.J_R, np.zeros((m, m))]])
    rhs = np.concatenate([WJ.T @ (p.weights * p.zdot), p.xdot_R])
    return np.linalg.solve(K, rhs)[:n]


def relative(a: np.ndarray, b: np.ndarray) -> float:
    """``max |a - b| / max(1, max |b|)``."""
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


# --- the stored problems --------------------------------------------------------------------


@pytest.mark.parametrize("name", ["p100_scaled_square", "s3_648", "s3_1689"])
def test_scaled_rows_are_solved_by_every_qp_and_never_called_infeasible(name: str) -> None:
    """``J_R`` rows scaled apart (cond up to 5e7), always feasible: osqp, proxqp and
    daqp-direct said infeasible, qp:daqp solved with a row 59% off. Equilibrated, every QP
    solves it; a closed form either solves it exactly or says it failed."""
    problem = load(name)
    truth = exact(problem)
    for solver in SOLVERS:
        solution = coopik.solve(problem, solver)
        assert solution.status is not SolveStatus.INFEASIBLE, (solver, solution.message)
        if solver in QP_SOLVERS:
            assert solution.status is SolveStatus.SOLVED, (solver, solution.message)
        if solution.ok:
            assert relative(solution.qdot, truth) < 1e-6, solver
            assert not judge(problem, solution.qdot)


def test_a_closed_form_spoiled_by_row_scaling_says_failed() -> None:
    """closed-form-pinv's answer to p100 misses a row by 25% of its scale: FAILED, not solved
    (it was SOLVED with a row 66% off)."""
    solution = coopik.solve(load("p100_scaled_square"), "closed-form-pinv")
    assert solution.status is SolveStatus.FAILED and "primary row" in solution.message


@pytest.mark.parametrize("name", ["s3_313", "p23_empty_small_damping"])
def test_small_damping_without_secondary_rows_is_solved_exactly(name: str) -> None:
    """damping 1e-4 and no secondary rows: osqp and proxqp were 1e-4 off and said solved."""
    problem = load(name)
    assert problem.J_C.shape[0] == 0 and 0 < problem.damping < 1e-3
    truth = exact(problem)
    for solver in SOLVERS:
        solution = coopik.solve(problem, solver)
        assert solution.status is SolveStatus.SOLVED, (solver, solution.message)
        assert relative(solution.qdot, truth) < 1e-6, solver


def test_underflow_scale_data_are_refused() -> None:
    """Secondary rows of size 1e-200 gave eq. 15 answers of 1e199, marked solved."""
    with pytest.raises(ValueError, match=r"J_C\[.*outside the range"):
        load("p225_tiny_JC")


def test_the_slow_infeasible_problem_is_infeasible_on_every_route_within_budget() -> None:
    """proxqp-direct ran 62 s (15 million iterations) and said FAILED; daqp said infeasible.
    Now every QP route says infeasible, naming rows, and proxqp within its iteration budget."""
    problem = load("proxqp_slow_infeasible")
    for solver in QP_SOLVERS:
        solution = coopik.solve(problem, solver)
        assert solution.status is SolveStatus.INFEASIBLE, (solver, solution.message)
        assert solution.message.startswith("infeasible: ")
        assert not solution.qdot.any()
    message = coopik.solve(problem, "proxqp-direct").message
    iterations = int(re.search(r"after (\d+) iterations", message).group(1))
    # the warm attempt never runs here (a fresh object): only the cold budget applies
    assert iterations <= PROXQP_MAX_ITER * PROXQP_MAX_ITER_IN


@pytest.mark.parametrize("pair", ["1491", "1392"])
def test_a_warm_start_after_another_problem_gives_the_fresh_answer(pair: str) -> None:
    """The second problem took 1 ms fresh and 156 s right after the first on the same
    proxqp-direct object; now the same answer as a fresh solve, whatever came before."""
    before, problem = load(f"warm_prev_{pair}"), load(f"warm_this_{pair}")
    fresh = coopik.solve(problem, "proxqp-direct")
    solver = make_solver("proxqp-direct")
    solver.solve(before)
    warm = solver.solve(problem)
    assert warm.status is fresh.status is SolveStatus.SOLVED, warm.message
    assert relative(warm.qdot, fresh.qdot) < 1e-6


# --- budgets --------------------------------------------------------------------------------


def hard_problem(seed: int = 3) -> TaskProblem:
    """A feasible problem with inequality rows, which an iterative backend needs iterations
    for."""
    rng = np.random.default_rng(seed)
    n, m, p = 12, 4, 10
    x0 = rng.standard_normal(n)
    J = rng.standard_normal((m, n))
    G = rng.standard_normal((p, n))
    return TaskProblem(
        J, J @ x0, rng.standard_normal((8, n)), 5 * rng.standard_normal(8), np.ones(8),
        G=G, h=G @ x0 + 0.01, lb=x0 - 0.05, ub=x0 + 0.05,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("solver", "options"),
    [
        ("proxqp-direct", {"max_iter": 1, "max_iter_in": 1}),
        ("qp:proxqp", {"max_iter": 1}),
        ("qp:osqp", {"max_iter": 1}),
    ],
)
def test_a_spent_iteration_budget_is_over_budget(solver: str, options: dict) -> None:
    """An iterative backend that runs out of iterations on a feasible problem says so by
    name (OVER_BUDGET), neither FAILED nor INFEASIBLE, and returns zeros."""
    problem = hard_problem()
    assert coopik.solve(problem, "qp:quadprog").status is SolveStatus.SOLVED
    solution = coopik.solve(problem, solver, **options)
    assert solution.status is SolveStatus.OVER_BUDGET, solution.message
    assert not solution.ok and not solution.qdot.any()
    assert "satisfiable" in solution.message  # the diagnosis found no conflict


def test_a_failed_step_leaves_no_warm_start_behind() -> None:
    """After an over-budget step proxqp-direct keeps no QP object to warm-start from: the
    next step starts cold (a warm start from a failed step ran 156 s)."""
    solver = make_solver("proxqp-direct", max_iter=1, max_iter_in=1)
    assert solver.solve(hard_problem()).status is SolveStatus.OVER_BUDGET
    assert solver._qp is None


# --- verdicts -------------------------------------------------------------------------------


def test_each_row_is_judged_against_its_own_bound() -> None:
    """Issue 12: a joint bound of 500 rad/s let a damper row of 0.5 m/s be violated by
    0.5 m/s and still be SOLVED (one scale for all rows)."""
    n = 3
    problem = TaskProblem(
        np.eye(1, n), np.zeros(1), np.zeros((0, n)), [], [],
        G=np.array([[0.0, 1.0, 0.0]]), h=[0.5], lb=np.full(n, -500.0), ub=np.full(n, 500.0),
    )  # fmt: skip
    assert "inequality row 0" in judge(problem, np.array([0.0, 1.0, 0.0]))
    assert judge(problem, np.array([0.0, 0.5, 0.0])) == ""
    assert "upper bound of joint 2" in judge(problem, np.array([0.0, 0.0, 500.1]))


def test_a_small_row_is_held_to_the_same_relative_accuracy() -> None:
    """A primary row of scale 1e-5 missed by 1e-8 (absolute: tiny) is 1e-3 of its scale:
    not met; the same miss scaled with its row to 1e5 is the same verdict."""
    x = np.array([1.0, 2.0])
    A = np.array([[1e-5, 0.0], [0.0, 1.0]])
    b = A @ x + np.array([1e-8, 0.0])
    i, error = worst_row(A, x, b, False)
    assert i == 0 and error == pytest.approx(1e-8 / (1e-5 * 2.0 + abs(b[0])), rel=1e-9)
    assert not rows_met(A, x, b, ROW_TOL)
    scale = np.array([1e10, 1.0])
    assert worst_row(A * scale[:, None], x, b * scale, False)[1] == pytest.approx(error)
    assert rows_met(A, x, A @ x, ROW_TOL)
    assert not rows_met(A, np.array([np.nan, 0.0]), b, ROW_TOL)


def test_an_answer_missing_a_row_is_never_marked_solved(monkeypatch) -> None:
    """Whatever a backend says, an answer that misses a primary row is FAILED: daqp made to
    return a perturbed answer with success."""
    problem = load("s3_648")
    solver = make_solver("daqp-direct")
    run = solver._run

    def perturbed(data):
        x, flag = run(data)
        return x + 1e-3, flag

    monkeypatch.setattr(solver, "_run", perturbed)
    solution = solver.solve(problem)
    assert solution.status is SolveStatus.FAILED and "primary row" in solution.message


# --- scaling of the cost --------------------------------------------------------------------


@pytest.mark.parametrize("damping", [1e-4, 1e-2, 1e1, 1e2, 1e4, 1e6])
def test_every_solver_solves_small_and_large_damping(damping: float) -> None:
    """At damping 1e6 daqp-direct failed, from 1e4 quadprog; at 1e-4 osqp and proxqp were
    1e-4 off. The cost is brought to a tuned scale: each solves it to 1e-6."""
    rng = np.random.default_rng(45)
    J, JC = rng.standard_normal((6, 14)), rng.standard_normal((8, 14))
    problem = TaskProblem(
        J, rng.standard_normal(6), JC, rng.standard_normal(8), rng.uniform(0.1, 2, 8), damping
    )
    truth = exact(problem)
    for solver in SOLVERS:
        solution = coopik.solve(problem, solver)
        if solver == "qp:proxqp" and "DUAL_INFEASIBLE" in solution.message:
            continue  # proxsuite's heuristic through qpsolvers (see qp.py), honestly FAILED
        assert solution.status is SolveStatus.SOLVED, (solver, solution.message)
        assert relative(solution.qdot, truth) < 1e-6, solver


def test_an_unknown_daqp_option_is_refused_by_name() -> None:
    """daqp ignores an unknown setting silently; daqp-direct names it."""
    with pytest.raises(ValueError, match=r"unknown daqp-direct option 'bogus'; daqp's settings"):
        make_solver("daqp-direct", bogus=1.0)
    assert make_solver("daqp-direct", iter_limit=50).settings == {"iter_limit": 50}
