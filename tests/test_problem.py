"""TaskProblem validation and its residual helpers."""

from __future__ import annotations

import numpy as np
import pytest

from coopik.problem import Solution, SolveStatus, TaskProblem


def arrays(n: int = 5, m: int = 2, k: int = 3) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "J_R": rng.standard_normal((m, n)),
        "xdot_R": rng.standard_normal(m),
        "J_C": rng.standard_normal((k, n)),
        "zdot": rng.standard_normal(k),
        "weights": rng.uniform(0.1, 10.0, k),
    }


def test_valid_problem_is_stored_as_float_arrays() -> None:
    data = arrays()
    problem = TaskProblem(**{key: value.tolist() for key, value in data.items()}, damping=1)
    assert problem.nq == 5
    assert problem.damping == 1.0 and isinstance(problem.damping, float)
    for key, value in data.items():
        stored = getattr(problem, key)
        assert stored.dtype == np.float64
        np.testing.assert_array_equal(stored, value)


@pytest.mark.parametrize("J_C", [[], np.zeros((0, 5)), np.zeros((0,))])
def test_no_secondary_rows(J_C: object) -> None:
    data = arrays()
    problem = TaskProblem(data["J_R"], data["xdot_R"], J_C, [], [])
    assert problem.J_C.shape == (0, 5)
    assert problem.zdot.shape == problem.weights.shape == (0,)
    assert problem.secondary_residual(np.zeros(5)) == 0.0


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("J_R", np.zeros(5), r"J_R must be a 2-D array"),
        ("J_R", np.zeros((2, 0)), r"at least one joint"),
        ("J_C", np.zeros((3, 4)), r"J_C must have 5 columns"),
        ("J_C", np.zeros((3, 5, 1)), r"J_C must be a 2-D array"),
        ("xdot_R", np.zeros(3), r"xdot_R must have shape \(2,\)"),
        ("xdot_R", np.zeros((2, 1)), r"xdot_R must have shape \(2,\)"),
        ("zdot", np.zeros(2), r"zdot must have shape \(3,\)"),
        ("weights", np.zeros(4), r"weights must have shape \(3,\)"),
    ],
)
def test_wrong_shapes_are_rejected(key: str, value: np.ndarray, match: str) -> None:
    data = arrays()
    data[key] = value
    with pytest.raises(ValueError, match=match):
        TaskProblem(**data)


@pytest.mark.parametrize(
    ("key", "index", "bad"),
    [
        ("J_R", (1, 3), np.nan),
        ("J_C", (2, 0), np.inf),
        ("xdot_R", (1,), np.nan),
        ("zdot", (0,), -np.inf),
        ("weights", (2,), np.nan),
    ],
)
def test_non_finite_entries_are_named_by_array_and_index(
    key: str, index: tuple[int, ...], bad: float
) -> None:
    data = arrays()
    data[key][index] = bad
    with pytest.raises(ValueError, match="non-finite") as error:
        TaskProblem(**data)
    assert key in str(error.value)
    assert str(index) in str(error.value)


def test_negative_weight_is_rejected_with_its_index() -> None:
    data = arrays()
    data["weights"][1] = -0.5
    with pytest.raises(ValueError, match=r"weights\[1\] = -0.5"):
        TaskProblem(**data)


def test_zero_weight_is_allowed() -> None:
    data = arrays()
    data["weights"][:] = 0.0
    assert TaskProblem(**data).secondary_residual(np.ones(5)) == 0.0


@pytest.mark.parametrize("damping", [-1e-3, np.nan, np.inf])
def test_bad_damping_is_rejected(damping: float) -> None:
    with pytest.raises(ValueError, match="damping"):
        TaskProblem(**arrays(), damping=damping)


def test_labels_must_match_the_secondary_rows() -> None:
    problem = TaskProblem(**arrays(), labels=["a", "b", "c"])
    assert problem.labels == ("a", "b", "c")
    with pytest.raises(ValueError, match="labels must have 3 entries"):
        TaskProblem(**arrays(), labels=["a", "b"])


def test_residuals_and_objective() -> None:
    data = arrays()
    problem = TaskProblem(**data, damping=0.5)
    qdot = np.arange(5.0)
    primary = np.linalg.norm(data["J_R"] @ qdot - data["xdot_R"])
    secondary = np.linalg.norm(data["weights"] * (data["zdot"] - data["J_C"] @ qdot))
    assert problem.primary_residual(qdot) == pytest.approx(primary)
    assert problem.secondary_residual(qdot) == pytest.approx(secondary)
    assert problem.objective(qdot) == pytest.approx(0.5 * secondary**2 + 0.5 * 0.25 * 30.0)


def test_solution_of_computes_residuals() -> None:
    problem = TaskProblem(**arrays())
    qdot = np.ones(5)
    solution = Solution.of(problem, qdot, SolveStatus.DAMPED, "why", "closed-form")
    assert solution.ok
    assert solution.primary_residual == pytest.approx(problem.primary_residual(qdot))
    assert solution.secondary_residual == pytest.approx(problem.secondary_residual(qdot))
    assert not Solution.of(problem, qdot, SolveStatus.FAILED, "", "x").ok
    assert not Solution.of(problem, qdot, SolveStatus.INFEASIBLE, "", "x").ok


# --- hostile input (issue 13) ----------------------------------------------------------------

FIELDS = ("J_R", "xdot_R", "J_C", "zdot", "weights")


def test_a_primary_task_without_rows_is_refused() -> None:
    """A 0-row J_R was accepted, then closed-form-pinv raised IndexError and every QP
    ZeroDivisionError."""
    with pytest.raises(ValueError, match="J_R has no rows"):
        TaskProblem(np.zeros((0, 5)), [], np.zeros((0, 5)), [], [])


@pytest.mark.parametrize("key", FIELDS)
@pytest.mark.parametrize("bad", [None, {"a": 1}, "abc", [[1.0, 2.0], [3.0]], [object()]])
def test_a_value_that_is_not_an_array_of_numbers_names_its_field(key: str, bad: object) -> None:
    data: dict[str, object] = dict(arrays())
    data[key] = bad
    with pytest.raises(ValueError, match=rf"^{key}\b"):
        TaskProblem(**data)


@pytest.mark.parametrize("key", [*FIELDS, "lb", "ub", "G", "h"])
def test_complex_arrays_are_refused_not_truncated(key: str) -> None:
    """Complex arrays lost their imaginary part silently."""
    data: dict[str, object] = dict(arrays())
    data.update(lb=np.full(5, -1.0), ub=np.full(5, 1.0), G=np.ones((2, 5)), h=np.ones(2))
    data[key] = np.asarray(data[key]) + 1j
    with pytest.raises(ValueError, match=rf"^{key} must be real"):
        TaskProblem(**data)


@pytest.mark.parametrize("bad", ["a", None, [1.0], {"x": 1}])
def test_a_damping_that_is_not_a_number_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match=r"^damping"):
        TaskProblem(**arrays(), damping=bad)


@pytest.mark.parametrize("bad", ["abc", [1, 2, 3], 7])
def test_labels_must_be_strings(bad: object) -> None:
    with pytest.raises(ValueError, match=r"^labels"):
        TaskProblem(**arrays(), labels=bad)


def test_the_problem_keeps_read_only_copies() -> None:
    """A NaN written into the caller's array after construction reached the solver (quadprog
    then said solved); now the problem owns its data and nobody can write into it."""
    data = arrays()
    problem = TaskProblem(**data, G=np.ones((1, 5)), h=np.ones(1), lb=-np.ones(5))
    before = problem.J_R.copy()
    data["J_R"][0, 0] = np.nan
    np.testing.assert_array_equal(problem.J_R, before)
    for name in (*FIELDS, "G", "h", "lb"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(problem, name)[0] = 1.0


@pytest.mark.parametrize("value", [1e151, -1e200, 1e-151, -1e-300])
@pytest.mark.parametrize("key", FIELDS)
def test_overflow_and_underflow_scale_data_are_refused(key: str, value: float) -> None:
    """Data of 1e200 or 1e-200 overflow in products: |qdot| 1e199 came out marked solved."""
    data = arrays()
    data[key].flat[1] = value
    with pytest.raises(ValueError, match=rf"^{key}\[.*outside the range"):
        TaskProblem(**data)


def test_equilibrated_rows_keep_the_solution_and_the_feasible_set() -> None:
    data = arrays()
    scale = np.array([1e-4, 1e4])
    problem = TaskProblem(
        data["J_R"] * scale[:, None], data["xdot_R"] * scale, data["J_C"], data["zdot"],
        data["weights"], G=np.array([[1e-4, 0, 0, 0, 0], [0, 0, 0, 0, 0]]), h=[1e-4, 1.0],
    )  # fmt: skip
    scaled = problem.equilibrated()
    assert np.abs(scaled.J_R).max(axis=1) == pytest.approx([1.0, 1.0])
    np.testing.assert_allclose(scaled.G[0], [1, 0, 0, 0, 0])
    np.testing.assert_array_equal(scaled.G[1], 0.0)  # a zero row: by the largest entry
    assert scaled.h[1] == pytest.approx(1e4) and scaled.h[0] == pytest.approx(1.0)
    x = np.random.default_rng(1).standard_normal(5)
    residual = problem.J_R @ x - problem.xdot_R
    np.testing.assert_allclose(
        scaled.J_R @ x - scaled.xdot_R, residual / np.abs(problem.J_R).max(axis=1)
    )
    assert scaled.J_C is problem.J_C and scaled.damping == problem.damping
    # a row below 1e-10 of the largest is numerically zero (a singularity): not scaled up
    tiny = TaskProblem(
        data["J_R"] * np.array([1e-12, 1.0])[:, None], data["xdot_R"], data["J_C"],
        data["zdot"], data["weights"],
    ).equilibrated()  # fmt: skip
    assert np.abs(tiny.J_R[0]).max() < 1e-10
