"""Whether an answer meets its constraints: each row judged against its own scale.

One rule for every route that reports SOLVED (the closed forms, every QP backend, the compiled
step of `coopik.fast`): row ``i`` of ``A x = b`` is met when
``|A_i x - b_i| <= ROW_TOL (||A_i||_1 ||x||_inf + |b_i|)``, row ``i`` of ``G x <= h`` when
``G_i x - h_i <= ROW_TOL (||G_i||_1 ||x||_inf + |h_i|)``, and likewise for each bound
(``||x||_inf + |ub_i|``), with ``||x||_inf`` counted as at least `SPEED_FLOOR`.

The scale is the row's own (its size times the answer's, plus its right-hand side), so a row
of scale 1e-5 is held to the same relative accuracy as one of scale 1e5, and a loose bound
elsewhere (a joint bound of 500 rad/s) does not loosen a tight row (a damper of 0.5 m/s): an
absolute tolerance, or one scale for all rows, did both. The answer's size ``||x||_inf``
rather than the row's own terms ``|A_i| |x|``: a solver's error in one entry of ``x`` scales
with the whole of ``x`` (a bound near zero on one joint, met to 1e-10 while other joints move
at 1 rad/s, is met). The kernels are compiled (numba) so
that the compiled step calls the same code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from coopik.problem import MAX_MAGNITUDE, Array, TaskProblem

__all__ = ["ROW_TOL", "SPEED_FLOOR", "inequalities_met", "judge", "rows_met", "worst_row"]

ROW_TOL = 1e-6
"""Relative accuracy a row must meet (see the module docstring). Far above round-off
(``n eps`` of the row's scale) and above every backend's stopping tolerance as configured
here, far below any error that matters to a trajectory."""


SPEED_FLOOR = 1e-3
"""The answer's size ``||x||_inf`` counts as at least this much (rad/s, m/s) in a row's scale:
a step whose joints barely move (the first step of a run, ``qdot ~ 1e-5``) is judged on the
accuracy its rows have at 1 mrad/s, not at round-off of its own tiny size (an active-set
backend meets such rows to 1e-10 absolute, 1e-5 of the answer)."""


@njit(cache=True)
def worst_row(A: Array, x: Array, b: Array, one_sided: bool) -> tuple[int, float]:
    """``(i, e)``: the row of ``A x = b`` (``A x <= b`` when `one_sided`) with the largest
    relative error ``e_i = r_i / (||A_i||_1 max(||x||_inf, SPEED_FLOOR) + |b_i|)``,
    ``r_i = |A_i x - b_i|`` (or
    ``max(A_i x - b_i, 0)``); ``e`` is 0 for a met row of zero scale, inf for a missed one or a
    non-finite residual, and ``i = -1`` when there is no row. Rows with ``b_i = +inf`` (no
    bound) are met."""
    worst, where = 0.0, -1
    size = SPEED_FLOOR
    for j in range(x.size):
        size = max(size, abs(x[j]))
    for i in range(A.shape[0]):
        if one_sided and b[i] == math.inf:
            continue
        r, s = -b[i], 0.0
        for j in range(A.shape[1]):
            r += A[i, j] * x[j]
            s += abs(A[i, j])
        s = s * size + abs(b[i])
        if one_sided:
            r = max(r, 0.0)
        r = abs(r)
        if r == 0.0:
            e = 0.0
        elif s > 0.0 and math.isfinite(r):
            e = r / s
        else:
            e = math.inf
        if where < 0 or e > worst:
            worst, where = e, i
    return where, worst


@njit(cache=True)
def rows_met(A: Array, x: Array, b: Array, tol: float) -> bool:
    """Whether `x` is finite and meets every row of ``A x = b`` to `tol` of the row's scale."""
    for j in range(x.size):
        if not math.isfinite(x[j]):
            return False
    return worst_row(A, x, b, False)[1] <= tol


@njit(cache=True)
def inequalities_met(x: Array, G: Array, h: Array, lb: Array, ub: Array, tol: float) -> bool:
    """Whether `x` meets every row of ``G x <= h`` and every bound ``lb <= x <= ub`` to `tol`
    of its own scale, as `judge` counts them (a bound is the row ``+-e_i``); infinite bounds
    are no bounds. ``G`` may have no rows."""
    if worst_row(G, x, h, True)[1] > tol:
        return False
    size = SPEED_FLOOR
    for j in range(x.size):
        size = max(size, abs(x[j]))
    for i in range(x.size):
        for excess, bound in ((x[i] - ub[i], ub[i]), (lb[i] - x[i], lb[i])):
            if math.isfinite(bound) and excess > tol * (size + abs(bound)):
                return False
    return True


def judge(problem: TaskProblem, qdot: Array, primary: bool = True, tol: float = ROW_TOL) -> str:
    """Why `qdot` is not an answer to `problem`, or ``""`` when it is: finite, of a magnitude
    whose products do not overflow (`MAX_MAGNITUDE`), every primary row (when `primary`; off
    for answers that give the primary task up by design, DAMPED or RELAXED), every row of
    ``G qdot <= h`` and every bound met to `tol` of its own scale."""
    size = float(np.abs(qdot).max(initial=0.0))
    if not size <= MAX_MAGNITUDE:  # NaN fails every comparison
        if not np.isfinite(size):
            return "the answer is not finite"
        return f"|qdot| = {size:.1e} is beyond {MAX_MAGNITUDE:g} (overflow-scale answer)"
    checks: list[tuple[str, Array, Array, bool]] = []
    if primary:
        checks.append(("primary row", problem.J_R, problem.xdot_R, False))
    if problem.G is not None and problem.h is not None and problem.h.size:
        checks.append(("inequality row", problem.G, problem.h, True))
    n = problem.nq
    if problem.ub is not None:
        checks.append(("upper bound of joint", np.eye(n), problem.ub, True))
    if problem.lb is not None:
        checks.append(("lower bound of joint", -np.eye(n), -problem.lb, True))
    for what, A, b, one_sided in checks:
        i, error = worst_row(A, qdot, b, one_sided)
        if error > tol:
            return f"{what} {i} is off by {error:.1e} of its scale (tolerance {tol:.0e})"
    return ""
