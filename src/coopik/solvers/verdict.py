"""Whether an answer meets its constraints: each row judged against its own scale.

One rule for every route that reports SOLVED (the closed forms, every QP backend, the compiled
step of `coopik.fast`): row ``i`` of ``A x = b`` is met when
``|A_i x - b_i| + n eps ||A_i||_1 ||x||_inf <= ROW_TOL (||A_i||_1 s + |b_i|)``, row ``i`` of
``G x <= h`` when ``G_i x - h_i + n eps ||G_i||_1 ||x||_inf <= ROW_TOL (||G_i||_1 s + |h_i|)``,
and likewise for each bound (the row ``+-e_i``).

The scale is the row's own (its size times a speed, plus its right-hand side), so a row of scale
1e-5 is held to the same relative accuracy as one of scale 1e5. The speed ``s`` comes from the
data alone, never from the answer: it is `data_speed`, the largest ``|b_k| / ||A_k||_1`` among
the rows of the same kind (the primary rows; the inequality rows, which the bounds share),
counted as at least `SPEED_FLOOR`. A tolerance that grew with the answer's size let an answer
of ``|qdot| ~ 5e14`` on data of scale 1 break an inequality by 2.4 and the primary task by 0.04
and be called solved (`tests/data/repro/quadprog_solved_infeasible.npz`). The term
``n eps ||A_i||_1 ||x||_inf`` is the round-off of evaluating ``A_i x`` itself: a row is met
only when it is met beyond it, so an answer too large for its rows to be checked at
`ROW_TOL` (about ``ROW_TOL / (n eps)`` times the data's speed) is never met, even where its
residuals happen to round to zero. The bounds do not enter the speed: a loose joint bound (500
rad/s) would loosen every other row. The kernels are compiled (numba) so that the compiled
step calls the same code.
"""

from __future__ import annotations

import math

import numpy as np

from coopik.problem import MAX_MAGNITUDE, Array, TaskProblem

from ..jit import njit

__all__ = [
    "ROW_TOL",
    "SPEED_FLOOR",
    "data_speed",
    "inequalities_met",
    "judge",
    "rows_met",
    "worst_row",
]

ROW_TOL = 1e-6
"""Relative accuracy a row must meet (see the module docstring). Far above round-off
(``n eps`` of the row's scale) and above every backend's stopping tolerance as configured
here, far below any error that matters to a trajectory."""


SPEED_FLOOR = 1e-3
"""The data's speed `data_speed` counts as at least this much (rad/s, m/s) in a row's scale: a
step whose rows ask for next to no motion (the first step of a run, ``xdot ~ 1e-5``) is judged
on the accuracy its rows have at 1 mrad/s, not at round-off of its own tiny size (an
active-set backend meets such rows to 1e-10 absolute)."""

_EPS = float(np.finfo(np.float64).eps)


@njit
def data_speed(A: Array, b: Array) -> float:
    """The largest speed the rows ``A x = b`` (or ``<= b``) ask for, ``max_k |b_k| / ||A_k||_1``
    over the rows with a finite ``b_k`` and a nonzero ``A_k``, and at least `SPEED_FLOOR`: the
    size the data give an answer, which a row's tolerance scales with."""
    speed = SPEED_FLOOR
    for i in range(A.shape[0]):
        if not math.isfinite(b[i]):
            continue
        s = 0.0
        for j in range(A.shape[1]):
            s += abs(A[i, j])
        if s > 0.0 and abs(b[i]) > speed * s:
            speed = abs(b[i]) / s
    return speed


@njit
def worst_row(
    A: Array, x: Array, b: Array, one_sided: bool, speed: float = 0.0
) -> tuple[int, float]:
    """``(i, e)``: the row of ``A x = b`` (``A x <= b`` when `one_sided`) with the largest
    relative error ``e_i = (r_i + n eps ||A_i||_1 ||x||_inf) / (||A_i||_1 s + |b_i|)``,
    ``r_i = |A_i x - b_i|`` (or ``A_i x - b_i``, the error then counted only above 0), ``s``
    the `speed` (`data_speed` of ``A, b`` when not positive); ``e`` is 0 for a row met exactly
    and beyond round-off, inf for a missed one of zero scale or a non-finite residual, and
    ``i = -1`` when there is no row. Rows with ``b_i = +inf`` (no bound) are met."""
    if speed <= 0.0:
        speed = data_speed(A, b)
    size = 0.0
    for j in range(x.size):
        size = max(size, abs(x[j]))
    worst, where = 0.0, -1
    for i in range(A.shape[0]):
        if one_sided and b[i] == math.inf:
            continue
        r, s = -b[i], 0.0
        for j in range(A.shape[1]):
            r += A[i, j] * x[j]
            s += abs(A[i, j])
        round_off = A.shape[1] * _EPS * s * size
        r = max(r + round_off, 0.0) if one_sided else abs(r) + round_off
        s = s * speed + abs(b[i])
        if r == 0.0:
            e = 0.0
        elif s > 0.0 and math.isfinite(r):
            e = r / s
        else:
            e = math.inf
        if where < 0 or e > worst:
            worst, where = e, i
    return where, worst


@njit
def rows_met(A: Array, x: Array, b: Array, tol: float) -> bool:
    """Whether `x` is finite and meets every row of ``A x = b`` to `tol` of the row's scale."""
    for j in range(x.size):
        if not math.isfinite(x[j]):
            return False
    return worst_row(A, x, b, False)[1] <= tol


@njit
def inequalities_met(x: Array, G: Array, h: Array, lb: Array, ub: Array, tol: float) -> bool:
    """Whether `x` meets every row of ``G x <= h`` and every bound ``lb <= x <= ub`` to `tol`
    of its own scale, as `judge` counts them (a bound is the row ``+-e_i``, at the speed of
    ``G, h``); infinite bounds are no bounds. ``G`` may have no rows."""
    speed = data_speed(G, h)
    if worst_row(G, x, h, True, speed)[1] > tol:
        return False
    size = 0.0
    for j in range(x.size):
        size = max(size, abs(x[j]))
    round_off = x.size * _EPS * size
    for i in range(x.size):
        for excess, bound in ((x[i] - ub[i], ub[i]), (lb[i] - x[i], lb[i])):
            if math.isfinite(bound) and excess + round_off > tol * (speed + abs(bound)):
                return False
    return True


def judge(problem: TaskProblem, qdot: Array, primary: bool = True, tol: float = ROW_TOL) -> str:
    """Why `qdot` is not an answer to `problem`, or ``""`` when it is: finite, of a magnitude
    whose products do not overflow (`MAX_MAGNITUDE`), every primary row (when `primary`; off
    for answers that give the primary task up by design, DAMPED or RELAXED), every row of
    ``G qdot <= h`` and every bound met to `tol` of its own scale (the module docstring)."""
    size = float(np.abs(qdot).max(initial=0.0))
    if not size <= MAX_MAGNITUDE:  # NaN fails every comparison
        if not np.isfinite(size):
            return "the answer is not finite"
        return f"|qdot| = {size:.1e} is beyond {MAX_MAGNITUDE:g} (overflow-scale answer)"
    has_rows = problem.G is not None and problem.h is not None and problem.h.size > 0
    # the inequality rows' speed, which the bounds share (as `inequalities_met` counts them)
    speed = data_speed(problem.G, problem.h) if has_rows else SPEED_FLOOR
    checks: list[tuple[str, Array, Array, bool, float]] = []
    if primary:
        checks.append(("primary row", problem.J_R, problem.xdot_R, False, 0.0))
    if has_rows:
        checks.append(("inequality row", problem.G, problem.h, True, speed))
    n = problem.nq
    if problem.ub is not None:
        checks.append(("upper bound of joint", np.eye(n), problem.ub, True, speed))
    if problem.lb is not None:
        checks.append(("lower bound of joint", -np.eye(n), -problem.lb, True, speed))
    for what, A, b, one_sided, row_speed in checks:
        i, error = worst_row(A, qdot, b, one_sided, row_speed)
        if error > tol:
            return f"{what} {i} is off by {error:.1e} of its scale (tolerance {tol:.0e})"
    return ""
