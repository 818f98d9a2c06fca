"""A fuzz suite over step problems: every solver on hostile random problems and on the stored
repro problems, each answer checked against independent truth: an LP for feasibility
(`coopik.bench.fuzz.feasible`), and this file's own judge, which shares no code or constant
with coopik's verdict: each row met to `ROW_ACCURACY` of a scale from the data alone, and the
fit within `FIT_ACCURACY` of its scale of the optimum's (the KKT solve of the
equality-constrained problem when there are no inequalities, else the best answer this judge
accepts). Bounded in
time: a few seconds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopik.bench.fuzz import feasible, fuzz_problem
from coopik.problem import Solution, SolveStatus, TaskProblem
from coopik.solvers import available_solvers, make_solver

REPRO = Path(__file__).parent / "data" / "repro"

ROW_ACCURACY = 1e-6
"""A row ``A_i x = b_i`` (or ``<=``) is met when it is off by at most this fraction of
``||A_i||_1 speed + |b_i|``, `data_speed` the data's (a millionth: what a trajectory's
accuracy needs, far above the round-off of these problems)."""

FIT_ACCURACY = 1e-6
"""An answer is optimal when its `fit` is within this fraction of `fit_scale` of the
optimum's."""


def data_speed(problem: TaskProblem) -> float:
    """The largest speed the data ask for, from the data alone (never from an answer): the
    largest ``|b_k| / ||A_k||_1`` over the primary, secondary and inequality rows with a finite
    right-hand side, and the finite bounds; at least 1e-2."""
    rows = [(problem.J_R, problem.xdot_R), (problem.J_C, problem.zdot)]
    if problem.G is not None and problem.h is not None:
        rows.append((problem.G, problem.h))
    speeds = [1e-2]
    for A, b in rows:
        norms = np.abs(A).sum(axis=1)
        use = np.isfinite(b) & (norms > 0)
        speeds.extend(np.abs(b[use]) / norms[use])
    for bound in (problem.lb, problem.ub):
        if bound is not None:
            speeds.extend(np.abs(bound[np.isfinite(bound)]))
    return float(max(speeds))


def missed_row(problem: TaskProblem, qdot: np.ndarray, primary: bool) -> str:
    """The first row (primary when `primary`, inequality, bound) `qdot` misses, or ``""``."""
    speed = data_speed(problem)
    n = problem.nq
    kinds = [("primary", problem.J_R, problem.xdot_R, False)] if primary else []
    if problem.G is not None and problem.h is not None:
        kinds.append(("inequality", problem.G, problem.h, True))
    if problem.ub is not None:
        kinds.append(("upper bound", np.eye(n), problem.ub, True))
    if problem.lb is not None:
        kinds.append(("lower bound", -np.eye(n), -problem.lb, True))
    for what, A, b, one_sided in kinds:
        finite = np.isfinite(b)
        A, b = A[finite], b[finite]
        error = A @ qdot - b
        error = np.maximum(error, 0.0) if one_sided else np.abs(error)
        allowed = ROW_ACCURACY * (np.abs(A).sum(axis=1) * speed + np.abs(b))
        if not np.all(error <= allowed):  # NaN included
            i = int(np.argmax(error - allowed))
            return f"{what} row {i} off by {error[i]:.1e} (allowed {allowed[i]:.1e})"
    return ""


def fit(problem: TaskProblem, qdot: np.ndarray) -> float:
    """The norm of the residual the problem minimises, ``||[Q (J_C qdot - zdot); lambda qdot]||``
    (the square root of twice its cost), worked out here."""
    r = problem.weights * (problem.J_C @ qdot - problem.zdot)
    return float(np.sqrt(r @ r + problem.damping**2 * (qdot @ qdot)))


def fit_scale(problem: TaskProblem, optimum: np.ndarray) -> float:
    """The size of the terms `fit` is made of at the optimum, ``||[Q J_C; lambda I]||_2
    ||optimum|| + ||Q zdot||``: the scale its round-off and any solver's accuracy are relative
    to. (A cost relative to itself is not: with weights of 7e5 an optimum that fits well
    costs far less than the round-off of its own terms.)"""
    A = np.vstack([problem.weights[:, None] * problem.J_C, problem.damping * np.eye(problem.nq)])
    size = np.linalg.norm(A, 2) if A.size else 0.0
    return float(size * np.linalg.norm(optimum) + np.linalg.norm(problem.weights * problem.zdot))


def kkt_optimum(problem: TaskProblem) -> np.ndarray:
    """The optimum of the problem without inequalities, by the null-space method on its
    primary rows (each scaled to unit norm first): ``x = x_p + Z y``, ``x_p`` the least-norm
    solution of the primary rows, ``Z`` an orthonormal basis of their null space, ``y`` the
    least squares of ``[Q J_C Z; lambda I] y = [Q (zdot - J_C x_p); 0]``."""
    J, xdot = problem.J_R, problem.xdot_R
    norms = np.linalg.norm(J, axis=1)
    norms[norms == 0] = 1.0
    J, xdot = J / norms[:, None], xdot / norms
    u, sigma, vt = np.linalg.svd(J)
    rank = int(np.count_nonzero(sigma > sigma.max(initial=0.0) * max(J.shape) * 1e-14))
    x_p = vt[:rank].T @ ((u[:, :rank].T @ xdot) / sigma[:rank])
    Z = vt[rank:].T
    WJ = problem.weights[:, None] * problem.J_C
    A = np.vstack([WJ @ Z, problem.damping * np.eye(Z.shape[1])])
    rhs = np.concatenate([problem.weights * problem.zdot - WJ @ x_p, np.zeros(Z.shape[1])])
    y = np.linalg.lstsq(A, rhs, rcond=None)[0]
    return x_p + Z @ y


def wrong_answers(problem: TaskProblem, answers: dict[str, Solution]) -> list[str]:
    """The answers marked usable that this file's judge finds wrong: a SOLVED one missing a
    row or fitting worse than the optimum by more than `FIT_ACCURACY` of `fit_scale`, a DAMPED
    or RELAXED one missing a hard row."""
    if problem.has_inequalities:
        met = [
            a.qdot
            for a in answers.values()
            if a.status is SolveStatus.SOLVED and not missed_row(problem, a.qdot, True)
        ]
        optimum = min(met, key=lambda q: fit(problem, q), default=None)
    else:
        optimum = kkt_optimum(problem)
    found = []
    for name, answer in answers.items():
        if not answer.ok:
            continue
        primary = answer.status is SolveStatus.SOLVED
        why = missed_row(problem, answer.qdot, primary)
        if not why and primary and optimum is not None:
            excess = fit(problem, answer.qdot) - fit(problem, optimum)
            scale = fit_scale(problem, optimum)
            if excess > FIT_ACCURACY * scale:
                why = f"fits {excess:.1e} worse than the optimum (scale {scale:.1e})"
        if why:
            found.append(f"{name}: wrong ({answer.status.value}: {why}; {answer.message[:80]})")
    return found


def bad(problem: TaskProblem) -> list[str]:
    """Every solver's answer to `problem` that raised, is not finite, is INFEASIBLE on a
    problem the LP finds feasible, or is wrong by this file's judge, described. (Over-budget
    solves are counted by the benchmark: whether one happens may depend on the machine's
    load, and tests assert no timing.)"""
    answers, found = {}, []
    for name in available_solvers():
        try:
            answer = make_solver(name).solve(problem)
        except Exception as error:  # counting what escapes is the point
            found.append(f"{name}: crashed ({error!r})")
            continue
        if not np.isfinite(answer.qdot).all():
            found.append(f"{name}: nan ({answer.status.value}: {answer.message[:120]})")
        else:
            answers[name] = answer
    infeasible = [k for k, a in answers.items() if a.status is SolveStatus.INFEASIBLE]
    if infeasible and feasible(problem):
        found += [
            f"{name}: false_infeasible ({answers[name].message[:120]})" for name in infeasible
        ]
    return found + wrong_answers(problem, answers)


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


def near_singular_problem(rng: np.random.Generator, sigma_min: float) -> TaskProblem:
    """Six primary rows on 14 joints with singular values 2 .. 0.8 and `sigma_min` (random
    singular vectors), eight secondary rows of weight 1, undamped."""
    n, k = 14, 8
    U = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0]
    J = U @ np.diag([2.0, 1.5, 1.2, 1.0, 0.8, sigma_min]) @ V[:6]
    return TaskProblem(
        J, rng.standard_normal(6), rng.standard_normal((k, n)), rng.standard_normal(k), np.ones(k)
    )


@pytest.mark.parametrize("sigma_min", [1e-8, 1e-9, 1e-10])
def test_near_singular_primary_rows_get_no_wrong_answer(sigma_min: float) -> None:
    """Primary rows next to a singularity: the exact answer is 1e8..1e10 times the data's
    speed, and some routes' answers miss a primary row by 1e-6..1e-5 of its scale (the
    verdict's tolerance at 1e-3 let five of these 18 through as solved). Every route may
    refuse such rows (FAILED, DAMPED, or INFEASIBLE: numerically they are), but none may
    mark usable an answer that misses one."""
    for seed in range(6):
        problem = near_singular_problem(np.random.default_rng(seed), sigma_min)
        answers = {name: make_solver(name).solve(problem) for name in available_solvers()}
        assert wrong_answers(problem, answers) == [], f"seed {seed}"


@pytest.mark.parametrize(
    ("seed", "solver"),
    [(10, "proxqp-direct"), (50, "qp:proxqp"), (93, "proxqp-direct"), (720, "qp:osqp")],
)
def test_a_spent_budget_is_finished_by_the_polish(seed: int, solver: str) -> None:
    """Feasible undamped problems (P's condition ~1e14, from its floor) on which the iterative
    backend ran out of its budget here (`benchmarks/fuzz_solvers.py`, weights 10^+-3): from its
    last iterate the polish reaches the optimum; without the polish the step is OVER_BUDGET,
    never SOLVED or INFEASIBLE.

    Whether the backend spends its budget depends on the CPU's floating point (on an AMD
    EPYC osqp stops FAILED on seed 720 instead): what holds everywhere is that the polish
    changes only a spent budget's answer, and that what is SOLVED is the optimum."""
    problem = fuzz_problem(np.random.default_rng(seed), cost_decades=3.0)
    unpolished = make_solver(solver)
    unpolished.polish_spent = False
    first = unpolished.solve(problem)
    answer = make_solver(solver).solve(problem)
    assert SolveStatus.INFEASIBLE not in (first.status, answer.status)  # feasible by design
    if first.status is SolveStatus.OVER_BUDGET:
        assert answer.status is SolveStatus.SOLVED, answer.message
        assert "polished from its last iterate" in answer.message
    else:
        assert (answer.status, answer.message) == (first.status, first.message)
    assert wrong_answers(problem, {solver: answer}) == []
    if answer.status is SolveStatus.SOLVED:  # the optimum: as good a fit as daqp's, or better
        best = make_solver("qp:daqp").solve(problem)
        assert best.status is SolveStatus.SOLVED
        excess = fit(problem, answer.qdot) - fit(problem, best.qdot)
        assert excess <= FIT_ACCURACY * fit_scale(problem, best.qdot)
