"""Polish a QP backend's answer: the exact optimum on the active set the backend found.

The QP every backend is given (`coopik.solvers._common.assemble_qp`) has the Hessian
``J_C' Q^2 J_C``, which squares the spread of the weighted rows, and a floor ``eps_s`` on its
diagonal: with weights spanning ``10^+-3`` the backends' answers, marked optimal, were up to 70%
off the optimum (`benchmarks/fuzz_solvers.py`). Their active set is still right. `polish`
keeps it and solves the equality-constrained least squares on it exactly and stably, by the
null-space method on ``Q J_C`` itself (never its normal equations), as the closed forms do:

    minimise ||Q (J_C x - zdot)||^2 + lambda^2 ||x||^2  subject to  C x = d,

``C`` the primary rows and the inequality rows (bounds included) that ``x`` holds with
equality. The result is the optimum of the whole problem when every other row is met and every
active row's multiplier has the sign of a ``<=`` constraint (the KKT conditions). Otherwise a
primal active-set method goes on from there: it steps towards the result as far as the other
rows allow (the row that blocks joins the set) or releases the row with the most negative
multiplier, for up to `MAX_ROUNDS` rounds. A release is kept only if the step it allows lowers
the cost by more than round-off: with weights of 1e5 the multipliers' round-off (about
``1e-16 ||Q J_C||^2 ||x|| / sigma_min(C)``) reached 5e-3, above real multipliers (a threshold
at that round-off kept a row of multiplier -7e-4, 50% off the optimum), so no threshold on
the multipliers alone decides. Undamped, the answer is the minimum-norm minimiser
(eq. 15's).
"""

from __future__ import annotations

import numpy as np

from coopik.problem import Array, TaskProblem
from coopik.solvers._common import bounds_as_rows, weighted_rows
from coopik.solvers.closed_form import RCOND, _regularised_lstsq
from coopik.solvers.verdict import ROW_TOL, SPEED_FLOOR, judge

__all__ = ["ACTIVE_TOL", "BALANCED_SPREAD", "MAX_ROUNDS", "polish"]

ACTIVE_TOL = 1e-7
"""An inequality row is active at the backend's answer when it is met with equality to this
fraction of its scale at the answer's size (`_excess`): below `ROW_TOL`, so a row the polished
answer keeps active is still met, above every backend's stopping tolerance."""

MAX_ROUNDS = 60
"""Active-set changes (one row in or out each) `polish` tries before it gives up. The
backend's set is usually right, or a few rows off (osqp's inexact answer); from daqp's set on
one fuzzed problem with 25 rows the optimum took 29 rounds."""

BALANCED_SPREAD = 1e3
"""`polish` leaves an active-set backend's answer as it is when the weighted secondary rows'
sizes are within this factor of each other. The QP's floor ``eps_s`` (`EPS` = 1e-13 of the
largest rows' scale) then moves the answer by about ``EPS * spread^2`` = 1e-7 relative at
most, and the squared round-off stays below that; `benchmarks/fuzz_solvers.py --problems
2500` found no wrong answer with this value, 6 with 1e4 and 24 with 1e5. It saves the
polish's cost (an SVD and a least-squares solve, 50-130 us per step here) on the usual step,
whose rows all have weight 1 (the paper's obstacle steps: spreads up to 903). osqp's answers
are always polished: its own inaccuracy made one wrong at spread 1
(`coopik.solvers.qp.INEXACT`)."""

_RANK_TOL = 1e-10
"""Singular values of the (equilibrated) constraint rows at or below this fraction of the
largest count as zero: dependent rows (a repeated primary row) then cost no rank."""


def polish(problem: TaskProblem, x: Array, always: bool = False) -> Array | None:
    """The problem's optimum found from the backend's answer `x` and its active set by a primal
    active-set method (see the module docstring), or None when `x` is no answer by the verdict
    (`coopik.solvers.verdict.judge`: a backend's wrong claim is not repaired) or no optimum is
    reached in `MAX_ROUNDS` rounds; `x` is then left to the verdict as it is. Unless `always`,
    also None when the weighted rows are balanced (`BALANCED_SPREAD`)."""
    WJ, Wz = weighted_rows(problem)  # equilibrating leaves the secondary rows as they are
    if not always and _balanced(WJ):
        return None  # the QP is as well conditioned as its rows: the backend's x stands
    x = np.array(x, dtype=float)
    if judge(problem, x):
        return None  # not a point to start from: the verdict will say why
    problem = problem.equilibrated()
    if not problem.has_inequalities:  # the active set is the primary rows: one solve
        answer = _equality_lstsq(WJ, Wz, problem.damping, problem.J_R, problem.xdot_R, False)
        return None if answer is None else answer[0]
    G, h = bounds_as_rows(problem.nq, problem.G, problem.h, problem.lb, problem.ub)
    finite = np.isfinite(h)
    G, h = G[finite], h[finite]
    scale = np.abs(G).sum(axis=1)
    active = _excess(G, h, scale, x) >= -ACTIVE_TOL
    m = problem.J_R.shape[0]
    released: Array | None = None  # the point where a row was last released
    for _ in range(MAX_ROUNDS):
        C = np.vstack([problem.J_R, G[active]])
        d = np.concatenate([problem.xdot_R, h[active]])
        answer = _equality_lstsq(WJ, Wz, problem.damping, C, d, True)
        if answer is None:
            return None
        y, multipliers = answer
        step = y - x
        alpha, blocking = _ratio_test(G, h, x, step, active)
        x = x + alpha * step
        if blocking >= 0:
            active[blocking] = True
            continue
        if released is not None and not _lower(problem, x, released):
            return released  # the released row's multiplier was round-off: that was optimal
        released = None
        row_multipliers = multipliers[m:]
        if row_multipliers.size and row_multipliers.min() < 0.0:
            active[np.flatnonzero(active)[int(np.argmin(row_multipliers))]] = False
            released = x
            continue
        return x
    return None


def _balanced(WJ: Array) -> bool:
    """Whether the weighted rows' sizes (largest entries; zero rows aside) are within
    `BALANCED_SPREAD` of each other."""
    size = np.abs(WJ).max(axis=1, initial=0.0)
    size = size[size > 0]
    return not size.size or bool(size.max() <= BALANCED_SPREAD * size.min())


def _ratio_test(G: Array, h: Array, x: Array, step: Array, active: Array) -> tuple[float, int]:
    """``(alpha, i)``: the longest fraction ``alpha <= 1`` of `step` from `x` that keeps every
    inactive row met, and the row that blocks it (-1 when none does)."""
    rate = G @ step
    slack = h - G @ x
    candidates = ~active & (rate > 0) & (rate > slack)
    if not candidates.any():
        return 1.0, -1
    ratios = np.where(candidates, np.maximum(slack, 0.0) / np.where(candidates, rate, 1.0), np.inf)
    i = int(np.argmin(ratios))
    return float(ratios[i]), i


def _lower(problem: TaskProblem, x: Array, before: Array) -> bool:
    """Whether `x` costs less than `before` by more than round-off (1e-12 of the cost)."""
    cost, previous = problem.objective(x), problem.objective(before)
    return cost < previous - 1e-12 * (1.0 + abs(previous))


def _excess(G: Array, h: Array, scale: Array, x: Array) -> Array:
    """``(G x - h)`` of each row relative to its scale at `x`'s size (positive: missed): the
    polish's measure of which rows are active or block a step; its result is then judged by
    the verdict, whose scale comes from the data alone."""
    size = max(float(np.abs(x).max(initial=0.0)), SPEED_FLOOR)
    denominator = scale * size + np.abs(h)
    return (G @ x - h) / np.where(denominator > 0, denominator, 1.0)


def _equality_lstsq(
    WJ: Array, Wz: Array, damping: float, C: Array, d: Array, multipliers: bool
) -> tuple[Array, Array | None] | None:
    """``(x, nu)``: ``argmin ||WJ x - Wz||^2 + damping^2 ||x||^2 s.t. C x = d`` (the
    minimum-norm one when undamped) and, when asked for (else None), the multipliers ``nu``
    of ``C x = d`` (``grad + C' nu = 0``), by the null-space method: ``x = x0 + Z y`` with
    ``x0`` the minimum-norm solution of ``C x = d`` and ``Z`` an orthonormal basis of ``C``'s
    null space, both from its SVD; None when the rows are inconsistent."""
    u, s, vt = np.linalg.svd(C, full_matrices=True)
    rank = int(np.count_nonzero(s > _RANK_TOL * s[0])) if s.size and s[0] > 0 else 0
    x0 = vt[:rank].T @ ((u[:, :rank].T @ d) / s[:rank])
    if np.abs(C @ x0 - d).max(initial=0.0) > ROW_TOL * (
        np.abs(C).sum(axis=1).max(initial=0.0) * max(np.abs(x0).max(initial=0.0), SPEED_FLOOR)
        + np.abs(d).max(initial=0.0)
    ):
        return None  # inconsistent rows: no point meets them all
    Z = vt[rank:].T
    # x0 is orthogonal to Z, so damping^2 ||x0 + Z y||^2 = damping^2 (||x0||^2 + ||y||^2)
    y, _ = _regularised_lstsq(WJ @ Z, Wz - WJ @ x0, damping, RCOND * float(np.linalg.norm(WJ)))
    x = x0 + Z @ y
    if not np.isfinite(x).all():
        return None
    if not multipliers:
        return x, None
    gradient = WJ.T @ (WJ @ x - Wz) + damping**2 * x
    nu = u[:, :rank] @ ((vt[:rank] @ -gradient) / s[:rank]) if rank else np.zeros(C.shape[0])
    return x, nu
