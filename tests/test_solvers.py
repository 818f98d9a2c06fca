"""Every solver against the reference, the KKT system and the paper's claims for eq. 15."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from coopik.problem import MAX_MAGNITUDE, SolveStatus, TaskProblem
from coopik.solvers import (
    CrossCheck,
    available_solvers,
    cross_check,
    make_solver,
    solve,
)
from coopik.solvers import closed_form as closed_form_module
from coopik.solvers.qp import qp_backends

SOLVERS = available_solvers()
CLOSED_FORMS = ["closed-form", "closed-form-pinv"]
HYPOTHESIS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much]
)


# --- problem generators ---------------------------------------------------------------------


def orthonormal(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    """A random ``rows x cols`` matrix with orthonormal columns (rows >= cols) or rows."""
    if rows >= cols:
        return np.linalg.qr(rng.standard_normal((rows, cols)))[0]
    return np.linalg.qr(rng.standard_normal((cols, rows)))[0].T


def well_conditioned(rng: np.random.Generator, rows: int, cols: int) -> np.ndarray:
    """A random matrix whose nonzero singular values all lie in [0.5, 2]."""
    r = min(rows, cols)
    return orthonormal(rng, rows, r) @ np.diag(rng.uniform(0.5, 2.0, r)) @ orthonormal(rng, r, cols)


def low_rank(rng: np.random.Generator, rows: int, cols: int, rank: int) -> np.ndarray:
    """A random ``rows x cols`` matrix of rank `rank` (exactly, up to round-off)."""
    return rng.standard_normal((rows, rank)) @ rng.standard_normal((rank, cols))


def log_uniform(rng: np.random.Generator, low: float, high: float, size: int) -> np.ndarray:
    """`size` numbers spread evenly in log scale over [low, high]."""
    return np.exp(rng.uniform(np.log(low), np.log(high), size))


def kkt_solution(problem: TaskProblem) -> np.ndarray:
    """The minimiser from the KKT system ``[[H, J_R'], [J_R, 0]]``, H = J_C'Q^2 J_C + lambda^2 I."""
    n, m = problem.nq, problem.J_R.shape[0]
    w2 = problem.weights**2
    H = problem.J_C.T @ (w2[:, None] * problem.J_C) + problem.damping**2 * np.eye(n)
    K = np.block([[H, problem.J_R.T], [problem.J_R, np.zeros((m, m))]])
    rhs = np.concatenate([problem.J_C.T @ (w2 * problem.zdot), problem.xdot_R])
    return np.linalg.solve(K, rhs)[:n]


def null_basis(J: np.ndarray) -> np.ndarray:
    """An orthonormal basis of null(J), computed independently of the solvers."""
    return scipy.linalg.null_space(J)


def secondary_gains(problem: TaskProblem) -> np.ndarray:
    """Singular values of ``Q J_C Z`` above the solvers' cutoff (1e-10 ||Q J_C||_F)."""
    WJ = problem.weights[:, None] * problem.J_C
    if WJ.size == 0:
        return np.zeros(0)
    s = np.linalg.svd(WJ @ null_basis(problem.J_R), compute_uv=False)
    return s[s > 1e-10 * np.linalg.norm(WJ)]


@st.composite
def well_conditioned_problems(draw: st.DrawFn) -> TaskProblem:
    """Undamped problems with a unique, well-conditioned minimiser: the secondary rows cover
    the null space of J_R (k >= n - m) and the gains there, the singular values of ``Q J_C Z``,
    are neither small (> 0.1) nor spread (cond < 100), so the answer is of the size of the data
    and the QPs' eps floor moves it by ~1e-9 at most."""
    n = draw(st.integers(4, 16))
    m = draw(st.integers(1, min(6, n - 1)))
    k = draw(st.integers(n - m, 3 * n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    J_R = well_conditioned(rng, m, n)
    J_C = well_conditioned(rng, k, n)
    weights = log_uniform(rng, 0.1, 10.0, k)
    problem = TaskProblem(J_R, rng.standard_normal(m), J_C, rng.standard_normal(k), weights)
    gains = secondary_gains(problem)
    assume(gains[-1] > 0.1 and gains[0] < 100 * gains[-1])
    return problem


@st.composite
def any_problems(draw: st.DrawFn, damped: bool) -> TaskProblem:
    """Problems with a well-conditioned J_R and anything else: k from 0 (even below n - m),
    rank-deficient J_C, zero weights; lambda in [0.01, 1] when `damped`."""
    n = draw(st.integers(4, 16))
    m = draw(st.integers(1, min(6, n - 1)))
    k = draw(st.integers(0, 3 * n))
    rank = draw(st.integers(0, min(k, n)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    J_R = well_conditioned(rng, m, n)
    J_C = low_rank(rng, k, n, rank)
    weights = log_uniform(rng, 0.1, 10.0, k) * (rng.random(k) > 0.2)
    damping = float(log_uniform(rng, 0.01, 1.0, 1)[0]) if damped else 0.0
    zdot = 3.0 * rng.standard_normal(k)
    return TaskProblem(J_R, rng.standard_normal(m), J_C, zdot, weights, damping)


def random_problem(
    rng: np.random.Generator, n: int = 14, m: int = 6, k: int = 30, damping: float = 0.0
) -> TaskProblem:
    """A well-conditioned problem of the benchmark's size by default."""
    return TaskProblem(
        well_conditioned(rng, m, n),
        rng.standard_normal(m),
        well_conditioned(rng, k, n),
        rng.standard_normal(k),
        log_uniform(rng, 0.1, 10.0, k),
        damping,
    )


def assert_close(actual: np.ndarray, expected: np.ndarray, atol: float, what: str) -> None:
    """``max |actual - expected| <= atol``, with the error in the message."""
    error = float(np.max(np.abs(actual - expected), initial=0.0))
    assert error <= atol, f"{what}: max |difference| = {error:.2e} > {atol:.0e}"


# --- agreement ------------------------------------------------------------------------------


def test_registry_lists_every_formulation() -> None:
    expected = {"closed-form", "closed-form-pinv", "proxqp-direct", "daqp-direct"}
    expected |= {f"qp:{backend}" for backend in ("osqp", "proxqp", "daqp", "quadprog")}
    assert expected <= set(SOLVERS)
    assert {f"qp:{backend}" for backend in qp_backends()} <= set(SOLVERS)
    assert SOLVERS[0] == "closed-form"


@HYPOTHESIS
@given(well_conditioned_problems())
def test_every_solver_agrees_with_the_reference_on_well_conditioned_problems(
    problem: TaskProblem,
) -> None:
    reference = solve(problem, "closed-form-pinv")
    assert reference.status is SolveStatus.SOLVED
    assert_close(reference.qdot, kkt_solution(problem), 1e-8, "closed-form-pinv vs KKT")
    assert_close(solve(problem).qdot, reference.qdot, 1e-9, "closed-form vs closed-form-pinv")
    for name in SOLVERS:
        solution = solve(problem, name)
        assert solution.status is SolveStatus.SOLVED, (name, solution.message)
        assert_close(solution.qdot, reference.qdot, 1e-6, name)


@HYPOTHESIS
@given(any_problems(damped=True))
def test_every_solver_solves_the_damped_problem_exactly(problem: TaskProblem) -> None:
    """The closed forms agree to 1e-9 (relative to the answer), up to the problem's own
    sensitivity: a round-off ``delta A`` in ``A = Q J_C Z`` moves ``y`` by up to
    ``||delta A|| ||b|| / lambda^2``, i.e. ``1e-16 ||Q J_C|| ||b|| / lambda^2``, which reaches
    1e-9 when lambda = 0.01 meets ||Q J_C|| ~ 60 and tiny gains. closed-form's range-space
    path (Cholesky of ``H = J_C' Q^2 J_C + lambda^2 I``) has the forward error of a solve with
    ``H``: about ``1e-16 cond(H) ||qdot||``, ``cond(H) <= ||Q J_C||^2 / lambda^2 + 1``."""
    expected = kkt_solution(problem)
    fast, reference = solve(problem, "closed-form"), solve(problem, "closed-form-pinv")
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    WJ = problem.weights[:, None] * problem.J_C
    b = problem.weights * (problem.zdot - problem.J_C @ expected)
    sensitivity = 1e-15 * np.linalg.norm(WJ) * np.linalg.norm(b) / problem.damping**2
    cond_H = 1.0 + np.linalg.norm(WJ, 2) ** 2 / problem.damping**2
    tol = 1e-9 * scale + sensitivity + 1e-15 * cond_H * scale
    assert_close(fast.qdot, reference.qdot, tol, "closed-form vs closed-form-pinv")
    # the KKT matrix's condition number grows like (sigma_max / lambda)^2
    assert_close(fast.qdot, expected, 10 * tol, "closed-form vs KKT")
    for name in SOLVERS:
        solution = solve(problem, name)
        if name == "qp:proxqp" and "DUAL_INFEASIBLE" in solution.message:
            continue  # proxsuite's heuristic misfires at lambda_min(P) < 1e-4 (see qp.py)
        assert solution.status is SolveStatus.SOLVED, (name, solution.message)
        assert_close(solution.qdot, expected, 1e-6, name)


@HYPOTHESIS
@given(any_problems(damped=False))
def test_closed_forms_agree_on_any_undamped_problem(problem: TaskProblem) -> None:
    """To round-off: 1e-9 relative, more once cond(Q J_C Z) exceeds 1e6 (random low-rank
    J_C can have tiny gains, and then eq. 15's answer is large and sensitive)."""
    fast, reference = solve(problem, "closed-form"), solve(problem, "closed-form-pinv")
    gains = secondary_gains(problem)
    cond = float(gains[0] / gains[-1]) if gains.size else 1.0
    scale = max(1.0, float(np.max(np.abs(reference.qdot))))
    tol = 1e-9 * scale * max(1.0, cond / 1e6)
    assert_close(fast.qdot, reference.qdot, tol, "closed-form vs closed-form-pinv")


@HYPOTHESIS
@given(any_problems(damped=False), st.sampled_from([0.0, 0.03, 1.0]))
def test_primary_task_is_met_whatever_the_secondary_rows(
    problem: TaskProblem, damping: float
) -> None:
    problem = TaskProblem(
        problem.J_R, problem.xdot_R, problem.J_C, problem.zdot, problem.weights, damping
    )
    for name in CLOSED_FORMS:
        solution = solve(problem, name)
        assert solution.status is SolveStatus.SOLVED
        assert solution.primary_residual <= 1e-9, (name, solution.primary_residual)


def test_damped_minimiser_is_not_the_undamped_one() -> None:
    """Damping acts (on the null-space part only), and the result is the KKT minimiser."""
    problem = random_problem(np.random.default_rng(3), damping=0.5)
    undamped = TaskProblem(problem.J_R, problem.xdot_R, problem.J_C, problem.zdot, problem.weights)
    damped_qdot = solve(problem).qdot
    assert np.max(np.abs(damped_qdot - solve(undamped).qdot)) > 1e-3
    assert_close(damped_qdot, kkt_solution(problem), 1e-10, "damped closed form vs KKT")
    assert np.linalg.norm(damped_qdot) < np.linalg.norm(solve(undamped).qdot)


# --- eq. 15 by brute force ------------------------------------------------------------------


def grid_check(problem: TaskProblem, half_width: float, points: int = 401) -> None:
    """No point of a grid over the 2-D null space beats eq. 15's weighted secondary residual."""
    qdot = solve(problem, "closed-form").qdot
    assert_close(qdot, solve(problem, "closed-form-pinv").qdot, 1e-12, "closed forms")
    Z = null_basis(problem.J_R)
    assert Z.shape[1] == 2
    particular = np.linalg.lstsq(problem.J_R, problem.xdot_R, rcond=None)[0]
    centre = Z.T @ (qdot - particular)
    axis = np.linspace(-half_width, half_width, points)
    t1, t2 = np.meshgrid(axis + centre[0], axis + centre[1])
    candidates = particular + np.stack([t1.ravel(), t2.ravel()], axis=1) @ Z.T
    residuals = np.linalg.norm(
        problem.weights * (problem.zdot - candidates @ problem.J_C.T), axis=1
    )
    ours = problem.secondary_residual(qdot)
    assert residuals.min() >= ours - 1e-12
    assert residuals.min() <= ours + 1e-3  # the grid does reach the minimum


@pytest.mark.parametrize("seed", range(5))
def test_eq15_minimises_the_weighted_secondary_residual(seed: int) -> None:
    rng = np.random.default_rng(seed)
    k = 3
    problem = TaskProblem(
        rng.standard_normal((2, 4)),
        rng.standard_normal(2),
        rng.standard_normal((k, 4)),
        rng.standard_normal(k),
        log_uniform(rng, 0.1, 10.0, k),
    )
    grid_check(problem, half_width=2.0)


@pytest.mark.parametrize("seed", range(5))
def test_eq15_is_the_least_norm_minimiser(seed: int) -> None:
    """With a rank-1 secondary gain the minimisers form a line; ours is its least-norm point."""
    rng = np.random.default_rng(seed)
    problem = TaskProblem(
        rng.standard_normal((2, 4)),
        rng.standard_normal(2),
        low_rank(rng, 3, 4, 1),
        rng.standard_normal(3),
        log_uniform(rng, 0.1, 10.0, 3),
    )
    grid_check(problem, half_width=2.0)
    qdot = solve(problem).qdot
    Z = null_basis(problem.J_R)
    A = problem.weights[:, None] * problem.J_C @ Z
    direction = Z @ scipy.linalg.null_space(A)[:, 0]  # moves along the minimisers
    ours = problem.secondary_residual(qdot)
    for step in np.linspace(-3.0, 3.0, 601):
        other = qdot + step * direction
        assert problem.secondary_residual(other) == pytest.approx(ours, abs=1e-10)
        assert np.linalg.norm(other) >= np.linalg.norm(qdot) - 1e-12


# --- weights, singularities, failures -------------------------------------------------------


@pytest.mark.parametrize("name", SOLVERS)
@pytest.mark.parametrize("damping", [0.0, 0.2])
def test_zero_weight_removes_its_row_exactly(name: str, damping: float) -> None:
    rng = np.random.default_rng(7)
    full = random_problem(rng, damping=damping)
    weights = full.weights.copy()
    weights[[3, 17]] = 0.0
    zeroed = TaskProblem(full.J_R, full.xdot_R, full.J_C, full.zdot, weights, damping)
    keep = weights > 0
    deleted = TaskProblem(
        full.J_R, full.xdot_R, full.J_C[keep], full.zdot[keep], weights[keep], damping
    )
    with_zero, without = solve(zeroed, name), solve(deleted, name)
    assert with_zero.status is SolveStatus.SOLVED
    assert_close(with_zero.qdot, without.qdot, 1e-12, name)


def rank_deficient_primaries() -> list[tuple[str, TaskProblem]]:
    """J_R with two identical rows or a zero row, undamped and damped."""
    rng = np.random.default_rng(11)
    base = random_problem(rng, n=10, m=4, k=12)
    repeated = base.J_R.copy()
    repeated[2] = repeated[1]
    zero_row = base.J_R.copy()
    zero_row[3] = 0.0
    return [
        (what, TaskProblem(J, base.xdot_R, base.J_C, base.zdot, base.weights, damping))
        for what, J in (("identical rows", repeated), ("zero row", zero_row))
        for damping in (0.0, 0.1)
    ]


@pytest.mark.parametrize(("what", "problem"), rank_deficient_primaries())
def test_rank_deficient_primary_is_damped(what: str, problem: TaskProblem) -> None:
    solutions = [solve(problem, name) for name in CLOSED_FORMS]
    for solution in solutions:
        assert solution.status is SolveStatus.DAMPED, what
        assert np.isfinite(solution.qdot).all()
        assert "rank-deficient" in solution.message
        assert "sigma_min" in solution.message
        # damped least squares does better on the primary task than standing still
        assert solution.primary_residual < np.linalg.norm(problem.xdot_R)
    assert_close(solutions[0].qdot, solutions[1].qdot, 1e-9, "closed forms")


@pytest.mark.parametrize(("what", "problem"), rank_deficient_primaries())
@pytest.mark.parametrize("name", SOLVERS)
def test_every_solver_survives_a_rank_deficient_primary(
    name: str, what: str, problem: TaskProblem
) -> None:
    solution = solve(problem, name)
    assert np.isfinite(solution.qdot).all(), what
    if not solution.ok:
        assert not np.any(solution.qdot) and solution.message


def near_algorithmic_singularity(gain: float, damping: float = 0.0) -> TaskProblem:
    """Secondary gains in null(J_R) of [1, 0.7, gain]: two rows almost parallel there."""
    rng = np.random.default_rng(5)
    n, m = 7, 4
    J_R = well_conditioned(rng, m, n)
    Z = null_basis(J_R)
    rotation = orthonormal(rng, 3, 3)
    J_C = rotation @ np.diag([1.0, 0.7, gain]) @ orthonormal(rng, 3, 3) @ Z.T
    J_C += rng.standard_normal((3, m)) @ J_R  # row-space parts: no effect on the gains
    return TaskProblem(
        J_R, rng.standard_normal(m), J_C, rng.standard_normal(3), np.ones(3), damping
    )


@pytest.mark.parametrize("gain", [1e-8, 1e-13, 0.0])
@pytest.mark.parametrize("name", SOLVERS)
def test_near_algorithmic_singularity_gives_finite_answers(name: str, gain: float) -> None:
    solution = solve(near_algorithmic_singularity(gain), name)
    assert np.isfinite(solution.qdot).all()


@pytest.mark.parametrize("gain", [1e-8, 1e-13, 0.0])
def test_closed_forms_report_and_agree_at_algorithmic_singularities(gain: float) -> None:
    problem = near_algorithmic_singularity(gain)
    fast, reference = solve(problem, "closed-form"), solve(problem, "closed-form-pinv")
    assert fast.status is SolveStatus.SOLVED
    assert "algorithmic singularity" in fast.message
    if gain < 1e-10:  # below the rcond cutoff: the direction is dropped, the answer stays small
        assert "dropped" in fast.message
        assert np.linalg.norm(fast.qdot) < 100
    else:  # a genuine (tiny) gain is inverted: eq. 15's answer is huge, and finite
        assert np.linalg.norm(fast.qdot) > 1e4
    scale = max(1.0, float(np.max(np.abs(reference.qdot))))
    # relative agreement to cond * 1e-16, with cond up to 1e8 here
    assert_close(fast.qdot, reference.qdot, 1e-7 * scale, "closed forms")
    assert fast.primary_residual <= 1e-9 * scale


def test_damping_tames_an_algorithmic_singularity() -> None:
    undamped = solve(near_algorithmic_singularity(1e-8)).qdot
    damped = solve(near_algorithmic_singularity(1e-8, damping=0.05))
    assert np.linalg.norm(damped.qdot) < 1e-3 * np.linalg.norm(undamped)
    assert_close(damped.qdot, kkt_solution(near_algorithmic_singularity(1e-8, 0.05)), 1e-9, "KKT")


@pytest.mark.parametrize("name", CLOSED_FORMS)
def test_linear_algebra_failure_is_a_failed_solution(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> object:
        raise np.linalg.LinAlgError("SVD did not converge")

    monkeypatch.setattr(np.linalg, "svd", broken)
    monkeypatch.setattr(closed_form_module.lapack, "dgesdd", lambda *a, **k: (None, None, None, 1))
    # 3 secondary rows leave most of the null space free: H is singular, the SVD path runs.
    problem = random_problem(np.random.default_rng(0), k=3)
    solution = solve(problem, name)
    assert solution.status is SolveStatus.FAILED
    assert "linear algebra" in solution.message
    assert not np.any(solution.qdot)


@pytest.mark.parametrize("name", SOLVERS)
def test_overflow_is_a_failed_solution_never_nan(name: str) -> None:
    problem = random_problem(np.random.default_rng(1), n=8, m=3, k=8)
    # the largest data TaskProblem accepts: weighted rows of 1e300, whose squares overflow
    big = np.full(8, MAX_MAGNITUDE)
    huge = TaskProblem(problem.J_R, problem.xdot_R, problem.J_C * 100, big, big)
    with np.errstate(over="ignore", invalid="ignore"):
        solution = solve(huge, name)
    assert np.isfinite(solution.qdot).all()
    if not solution.ok:
        assert not np.any(solution.qdot)


def test_no_secondary_rows_gives_the_minimum_norm_primary_solution() -> None:
    rng = np.random.default_rng(2)
    J_R = well_conditioned(rng, 3, 7)
    problem = TaskProblem(J_R, rng.standard_normal(3), np.zeros((0, 7)), [], [])
    expected = np.linalg.pinv(J_R) @ problem.xdot_R
    for name in CLOSED_FORMS:
        assert_close(solve(problem, name).qdot, expected, 1e-12, name)
    # an undamped QP's cost is flat on the whole null space: any feasible point is optimal
    for name in SOLVERS:
        solution = solve(problem, name)
        assert solution.status is SolveStatus.SOLVED
        assert solution.primary_residual < 1e-6


def test_secondary_rows_outside_the_null_space_have_no_effect() -> None:
    """J_C = B J_R: the secondary gains are pure round-off, and must not be inverted."""
    rng = np.random.default_rng(8)
    J_R = well_conditioned(rng, 3, 7)
    J_C = rng.standard_normal((5, 3)) @ J_R
    problem = TaskProblem(J_R, rng.standard_normal(3), J_C, rng.standard_normal(5), np.ones(5))
    expected = np.linalg.pinv(J_R) @ problem.xdot_R
    for name in CLOSED_FORMS:
        assert_close(solve(problem, name).qdot, expected, 1e-12, name)
    assert "dropped" in solve(problem).message


def test_square_primary_leaves_no_freedom() -> None:
    rng = np.random.default_rng(4)
    problem = random_problem(rng, n=6, m=6, k=5)
    expected = np.linalg.solve(problem.J_R, problem.xdot_R)
    for name in SOLVERS:
        assert_close(solve(problem, name).qdot, expected, 1e-6, name)


# --- persistent solvers ---------------------------------------------------------------------


def drifting_problems(
    rng: np.random.Generator, steps: int, n: int, m: int, k: int
) -> Iterator[TaskProblem]:
    """Consecutive control steps: every array drifts a little per step."""
    J_R, J_C = well_conditioned(rng, m, n), well_conditioned(rng, k, n)
    xdot, zdot = rng.standard_normal(m), rng.standard_normal(k)
    weights = log_uniform(rng, 0.1, 10.0, k)
    for _ in range(steps):
        J_R = J_R + 0.01 * rng.standard_normal(J_R.shape)
        J_C = J_C + 0.01 * rng.standard_normal(J_C.shape)
        xdot = xdot + 0.01 * rng.standard_normal(m)
        zdot = zdot + 0.01 * rng.standard_normal(k)
        yield TaskProblem(J_R, xdot, J_C, zdot, weights, 0.0)


@pytest.mark.parametrize("name", SOLVERS)
def test_persistent_solvers_follow_the_closed_form_step_by_step(name: str) -> None:
    rng = np.random.default_rng(9)
    solver = make_solver(name)
    # a long drift, then a change of dimensions (the workspace is rebuilt), then a new drift
    sequence = itertools.chain(
        drifting_problems(rng, 40, n=14, m=6, k=30),
        drifting_problems(rng, 10, n=12, m=5, k=20),
        drifting_problems(rng, 10, n=12, m=5, k=25),
    )
    for step, problem in enumerate(sequence):
        solution = solver.solve(problem)
        assert solution.status is SolveStatus.SOLVED, (step, solution.message)
        assert_close(solution.qdot, solve(problem).qdot, 1e-6, f"{name}, step {step}")


@pytest.mark.parametrize("name", ["proxqp-direct", "daqp-direct"])
def test_direct_solvers_recover_after_a_failed_step(name: str) -> None:
    rng = np.random.default_rng(12)
    solver = make_solver(name)
    problems = list(drifting_problems(rng, 3, n=10, m=4, k=12))
    assert solver.solve(problems[0]).status is SolveStatus.SOLVED
    J = problems[1].J_R.copy()
    J[1] = J[0]  # inconsistent primary: no solution
    bad = TaskProblem(J, problems[1].xdot_R, problems[1].J_C, problems[1].zdot, problems[1].weights)
    failed = solver.solve(bad)
    assert not failed.ok and not np.any(failed.qdot)
    recovered = solver.solve(problems[2])
    assert recovered.status is SolveStatus.SOLVED
    assert_close(recovered.qdot, solve(problems[2]).qdot, 1e-6, name)


# --- entry points ---------------------------------------------------------------------------


def test_cross_check_reports_agreement_and_residuals() -> None:
    problem = random_problem(np.random.default_rng(6))
    check = cross_check(problem)
    assert isinstance(check, CrossCheck)
    assert check.names == tuple(SOLVERS)
    d = check.differences
    assert d.shape == (len(SOLVERS), len(SOLVERS))
    assert np.allclose(d, d.T) and not np.any(np.diag(d))
    assert 0 < check.max_difference < 1e-6
    assert set(check.pairwise) == set(itertools.combinations(SOLVERS, 2))
    a, b = "closed-form", "qp:osqp"
    expected = np.max(np.abs(check.solutions[a].qdot - check.solutions[b].qdot))
    assert check.difference(a, b) == check.difference(b, a) == pytest.approx(expected)
    assert check.residuals["qp:quadprog"] == (
        check.solutions["qp:quadprog"].primary_residual,
        check.solutions["qp:quadprog"].secondary_residual,
    )
    for name, solution in check.solutions.items():
        assert solution.solver == name
        assert solution.primary_residual < 1e-6
        assert solution.secondary_residual == pytest.approx(
            check.solutions["closed-form"].secondary_residual, rel=1e-6
        )
    text = str(check)
    assert all(name in text for name in SOLVERS)
    assert "solved" in text and "max |qdot_i - qdot_j|" in text


def test_cross_check_of_a_subset() -> None:
    problem = random_problem(np.random.default_rng(6))
    check = cross_check(problem, ["closed-form", "closed-form-pinv"])
    assert check.names == ("closed-form", "closed-form-pinv")
    assert check.max_difference < 1e-12
    assert len(check.pairwise) == 1


@pytest.mark.parametrize(
    "call",
    [
        lambda p: solve(p, "pseudo-inverse"),
        lambda p: make_solver("qp:nonexistent"),
        lambda p: cross_check(p, ["closed-form", "lstsq"]),
    ],
)
def test_unknown_solver_name_lists_the_available_ones(
    call: Callable[[TaskProblem], object],
) -> None:
    problem = random_problem(np.random.default_rng(0), n=5, m=2, k=3)
    with pytest.raises(ValueError, match="unknown solver") as error:
        call(problem)
    assert all(name in str(error.value) for name in SOLVERS)


def test_solver_options_reach_the_solver() -> None:
    problem = near_algorithmic_singularity(1e-8)
    loose = solve(problem, "closed-form", rcond=1e-6)  # now the 1e-8 gain is dropped
    assert "dropped" in loose.message
    assert np.linalg.norm(loose.qdot) < 100
    with pytest.raises(ValueError, match="rcond"):
        make_solver("closed-form", rcond=-1.0)
    with pytest.raises(TypeError):
        make_solver("closed-form", no_such_option=1)
    osqp = make_solver("qp:osqp", eps_abs=1e-5, eps_rel=1e-5, polishing=False)
    assert osqp.solve(random_problem(np.random.default_rng(0))).ok


@pytest.mark.parametrize("name", available_solvers())
def test_a_solution_is_not_changed_by_later_solves(name: str) -> None:
    """A persistent solver must not hand out a buffer its next solve overwrites."""
    rng = np.random.default_rng(42)
    solver = make_solver(name)
    first = solver.solve(random_problem(rng, 10, 4, 8, damping=0.1))
    kept = first.qdot.copy()
    solver.solve(random_problem(rng, 10, 4, 8, damping=0.1))
    np.testing.assert_array_equal(first.qdot, kept)


@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_range_space_path_equals_the_svd_path(damping: float, monkeypatch) -> None:
    """closed-form's Cholesky shortcut gives the null-space (SVD) path's answer."""
    rng = np.random.default_rng(3)
    problems = [random_problem(rng, damping=damping) for _ in range(20)]
    assert all(closed_form_module._range_space(p) is not None for p in problems)
    fast = [solve(p, "closed-form").qdot for p in problems]
    monkeypatch.setattr(closed_form_module, "_range_space", lambda problem: None)
    for p, qdot in zip(problems, fast, strict=True):
        assert_close(qdot, solve(p, "closed-form").qdot, 1e-10, "range space vs SVD")
