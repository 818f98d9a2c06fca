"""The verdict on an answer (`coopik.solvers.verdict`): the compiled step's check
`inequalities_met` on its own, tolerances that never grow with the answer's size, and the
stored problem on which quadprog called an answer of ``|qdot| ~ 5e14`` solved."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coopik.problem import SolveStatus, TaskProblem
from coopik.solvers import available_solvers, make_solver, qp
from coopik.solvers.verdict import ROW_TOL, inequalities_met, judge, rows_met

REPRO = Path(__file__).parent / "data" / "repro"
NO_BOUND = np.full(2, np.inf)


def _load(name: str) -> TaskProblem:
    data = np.load(REPRO / f"{name}.npz")
    return TaskProblem(**{k: float(data[k]) if k == "damping" else data[k] for k in data.files})


def _met(x, G=None, h=None, lb=-NO_BOUND, ub=NO_BOUND) -> bool:
    """`inequalities_met` at the verdict's tolerance; no rows unless `G`, `h` are given."""
    G, h = (np.zeros((0, 2)), np.zeros(0)) if G is None else (G, h)
    return inequalities_met(np.asarray(x, float), G, h, lb, ub, ROW_TOL)


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_a_bound_broken_by_a_ten_thousandth_of_its_size_is_not_met(side):
    """Bounds of 0.5 rad/s, answers of that size: 1e-4 past a bound is a broken bound, 1e-4
    inside it a met one (each 100 times the verdict's relative accuracy away from the
    line); an infinite bound bounds nothing."""
    bound = np.array([0.5, 0.5])
    lb, ub = (-NO_BOUND, bound) if side == "upper" else (-bound, NO_BOUND)
    sign = 1.0 if side == "upper" else -1.0
    assert not _met(sign * np.array([0.5 + 1e-4, 0.2]), lb=lb, ub=ub)
    assert _met(sign * np.array([0.5 - 1e-4, 0.2]), lb=lb, ub=ub)
    assert _met(sign * np.array([0.5, 0.5]), lb=lb, ub=ub)  # on the bound
    assert _met(sign * np.array([1e6, -1e6]), lb=-NO_BOUND, ub=NO_BOUND)


def test_a_bound_at_zero_is_held_to_the_datas_speed_not_the_answers():
    """A joint held at 0 while the rows ask for about 1 m/s: 1e-4 rad/s past it is broken,
    whatever the other joint does (its 1e5 rad/s does not loosen the bound)."""
    G, h = np.array([[1.0, 1.0]]), np.array([1.0])
    ub = np.array([0.0, np.inf])
    assert _met([0.0, 0.9], G, h, ub=ub)
    assert not _met([1e-4, 0.9], G, h, ub=ub)
    assert not _met([1e-4, -1e5], G, h, ub=ub)


def test_inequality_rows_are_judged_on_their_own_scale():
    """A row ``x_0 + x_1 <= 1`` and the same row scaled by 1e5: 1e-4 past it is broken in
    both, 1e-4 inside met in both; a row with no right-hand side (``+inf``) is no row."""
    for scale in (1.0, 1e5):
        G, h = scale * np.array([[1.0, 1.0]]), scale * np.array([1.0])
        assert not _met([0.5 + 1e-4, 0.5], G, h)
        assert _met([0.5 - 1e-4, 0.5], G, h)
    assert _met([1e3, 1e3], np.array([[1.0, 1.0]]), np.array([np.inf]))


def test_inequalities_met_agrees_with_judge():
    """The compiled step's check and the reference's `judge` are one rule: on random
    points around random rows and bounds, each accepts exactly what the other does."""
    rng = np.random.default_rng(4)
    agreed = set()
    for _ in range(300):
        n = 4
        G = rng.standard_normal((3, n)) * 10.0 ** rng.uniform(-3, 3, (3, 1))
        x0 = rng.standard_normal(n)
        h = G @ x0 + np.abs(G).sum(axis=1) * rng.uniform(0, 0.5, 3)
        lb, ub = x0 - rng.uniform(0, 1, n), x0 + rng.uniform(0, 1, n)
        x = x0 + rng.standard_normal(n) * 10.0 ** rng.uniform(-9, 0)
        problem = TaskProblem(np.zeros((1, n)), [0.0], np.zeros((0, n)), [], [], G=G, h=h,
                              lb=lb, ub=ub)  # fmt: skip
        met = inequalities_met(x, G, h, lb, ub, ROW_TOL)
        assert met == (judge(problem, x, primary=False) == "")
        agreed.add(met)
    assert agreed == {True, False}  # both verdicts were tried


def test_a_tolerance_does_not_grow_with_the_answers_size():
    """Data of scale 1, an answer of 5e14 (quadprog's on the stored problem): a row broken by
    2.4 is broken, and even an equality met exactly is not met, its round-off at that size
    (1e-1) being far above the row's tolerance; an inequality with more room than that
    round-off is met."""
    J, xdot = np.array([[1.0, 0.0]]), np.array([1.0])
    assert not rows_met(J, np.array([3.4, 5e14]), xdot, ROW_TOL)
    assert not rows_met(J, np.array([1.0, 5e14]), xdot, ROW_TOL)
    assert rows_met(J, np.array([1.0, 5.0]), xdot, ROW_TOL)
    G, h = np.array([[1.0, 0.0]]), np.array([1.0])
    assert not _met([3.4, 5e14], G, h)
    assert not _met([1.0, 5e14], G, h)
    assert _met([0.5, 5e14], G, h)
    assert _met([1.0, 5.0], G, h)


QP_ROUTES = [s for s in available_solvers() if not s.startswith("closed-form")]


@pytest.mark.parametrize("solver", QP_ROUTES)
def test_conflicting_rows_are_infeasible_on_every_qp_route(solver):
    """The stored problem's rows 3 and 4 (``g x <= -1`` and ``-g x <= -1``) conflict: every QP
    route says INFEASIBLE and names both; quadprog had called an answer of ``|qdot| ~ 5e14``
    (primary task 0.04 off, row 4 broken by 2.4) solved."""
    answer = make_solver(solver).solve(_load("quadprog_solved_infeasible"))
    assert answer.status is SolveStatus.INFEASIBLE, answer.message
    assert "G[3]" in answer.message and "G[4]" in answer.message, answer.message
    assert not answer.qdot.any()


def test_the_compiled_steps_check_refuses_quadprogs_answer(monkeypatch):
    """quadprog's own answer to the stored problem (taken before the verdict sees it) is
    refused by the compiled step's checks too: its primary rows and its inequality rows."""
    problem = _load("quadprog_solved_infeasible")
    seen = []
    original = qp.finish_qp

    def keep(problem, x, *args, **kwargs):
        seen.append(np.array(x, dtype=float))
        return original(problem, x, *args, **kwargs)

    monkeypatch.setattr(qp, "finish_qp", keep)
    make_solver("qp:quadprog").solve(problem)
    if not seen:
        pytest.skip("this quadprog build reports no solution on the stored problem")
    (x,) = seen
    n = problem.nq
    assert not rows_met(problem.J_R, x, problem.xdot_R, ROW_TOL)
    assert not inequalities_met(x, problem.G, problem.h, np.full(n, -np.inf),
                                np.full(n, np.inf), ROW_TOL)  # fmt: skip
