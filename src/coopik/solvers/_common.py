"""What every solver shares: the solver protocol, the weighted rows, the QP data, the outcome.

The QP assembly lives here once so that `qp:*` (through qpsolvers) and the direct
`proxqp-direct` / `daqp-direct` solvers pose exactly the same QP, with the same regularisation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from coopik.problem import Array, Solution, SolveStatus, TaskProblem
from coopik.solvers.verdict import judge


class Solver(Protocol):
    """A solver: built once, reused for every step (warm starts and workspaces live in it)."""

    name: str

    def solve(self, problem: TaskProblem) -> Solution:
        """Answer one step's problem; never raises for a numerical failure, never returns NaN."""
        ...


def weighted_rows(problem: TaskProblem) -> tuple[Array, Array]:
    """``(Q J_C, Q zdot)`` with the zero-weight rows removed.

    Removing them (rather than multiplying them by zero) makes a zero weight delete its row
    bit for bit: every solver then computes exactly what it computes without that row.
    """
    w = problem.weights
    J_C, zdot = problem.J_C, problem.zdot
    if not w.all():
        keep = w > 0
        w, J_C, zdot = w[keep], J_C[keep], zdot[keep]
    return w[:, None] * J_C, w * zdot


@dataclass(frozen=True)
class QPData:
    """``minimise 1/2 x'Px + q'x s.t. A x = b, G x <= h, lb <= x <= ub``: the regularised form
    of a `TaskProblem`.

    Attributes:
        P: ``J_C' Q^2 J_C + max(lambda^2, eps_s) I + penalty_s J_R' J_R`` (symmetric positive
            definite whenever ``J_R`` has full row rank and ``eps > 0``).
        q: ``-J_C' Q^2 zdot - penalty_s J_R' xdot_R``.
        A: ``J_R``.
        b: ``xdot_R``.
        G, h: the problem's inequality rows without those with ``h = +inf`` (``0 x n`` and
            ``0`` when there are none), so no backend is handed an infinite right-hand side.
        lb, ub: the problem's bounds, None when a side bounds nothing (``+-inf`` entries kept:
            every backend used here reads them as "no bound").
    """

    P: Array
    q: Array
    A: Array
    b: Array
    G: Array
    h: Array
    lb: Array | None
    ub: Array | None

    @property
    def has_inequalities(self) -> bool:
        """Whether any inequality row or bound is left."""
        return bool(self.h.size) or self.lb is not None or self.ub is not None

    def bounds_as_rows(self) -> tuple[Array, Array]:
        """``(G, h)`` with the finite bounds appended as rows, for a backend that should not
        see infinite bounds (see `bounds_as_rows`)."""
        return bounds_as_rows(self.q.size, self.G, self.h, self.lb, self.ub)


def bounds_as_rows(
    n: int, G: Array | None, h: Array | None, lb: Array | None, ub: Array | None
) -> tuple[Array, Array]:
    """``G, h`` (None: no rows) with the finite bounds on the ``n`` variables appended as rows
    ``x_i <= ub_i`` and ``-x_i <= -lb_i``."""
    eye = np.eye(n)
    rows = [G if G is not None else np.zeros((0, n))]
    rhs = [h if h is not None else np.zeros(0)]
    if ub is not None:
        upper = np.isfinite(ub)
        rows.append(eye[upper])
        rhs.append(ub[upper])
    if lb is not None:
        lower = np.isfinite(lb)
        rows.append(-eye[lower])
        rhs.append(-lb[lower])
    return np.vstack(rows), np.concatenate(rhs)


COST_SCALE = (1e-2, 1e2)
"""The range `assemble_qp` brings the cost Hessian's mean diagonal into. Not to 1 exactly: the
error of an iterative backend is about its absolute tolerance over ``lambda_min(P)``, and on
the usual problems (scale 1..100) dividing by the scale would make that error larger."""


DAMPING_RESOLUTION = 1e-10
"""Smallest ``lambda^2`` relative to the cost Hessian's largest diagonal entry that a QP can
represent to 1e-6: round-off of ``1e-16 max|P|`` in ``P`` moves the answer by up to
``1e-16 max|P| / lambda^2`` relative. Below it (a damping of 2e-4 against weighted rows of
7e5, found by fuzzing: every backend 20-130% off, marked solved) `qp_data` refuses."""


def assemble_qp(problem: TaskProblem, penalty: float, eps: float) -> QPData:
    """The problem's QP, equilibrated and regularised so that every backend (quadprog, daqp,
    proxqp, osqp) can factor ``P`` and judge convergence in its own absolute tolerances.

    Equilibrated (`TaskProblem.equilibrated`): each row of ``J_R`` and of ``G`` is divided by
    its largest entry, which changes neither the feasible set nor the solution ``x`` (only the
    multipliers, which no caller reads in the original scale). Rows scaled 1e-5..1e5 made
    osqp, proxqp and daqp call feasible problems infeasible.

    ``penalty_s ||J_R qdot - xdot_R||^2 / 2`` (the ``rho`` term of the design) is added to the
    cost: it vanishes on the feasible set, so it changes no solution, but it makes ``P``
    positive definite whenever the secondary rows cover the null space of ``J_R``. The diagonal
    gets ``max(lambda^2, eps_s)`` instead of ``lambda^2``: a damped problem is posed exactly, an
    undamped one gets the floor ``eps_s``, which covers the remaining case (fewer secondary rows
    than null-space directions, or rank-deficient ones) and does change the answer. It acts like
    a damping ``lambda^2 = eps_s``: along a null-space direction with tiny secondary gain
    ``sigma`` an undamped QP returns ``sigma b / (sigma^2 + eps_s)`` where eq. 15 returns
    ``b / sigma``. That is why, near secondary (algorithmic) singularities, an undamped QP
    differs from eq. 15; elsewhere the relative change is ``eps_s / sigma_min^2``, about
    ``eps cond(Q J_C Z)^2``.
    `finish_qp` then polishes the backend's answer (`coopik.solvers.polish`), which solves on
    ``Q J_C`` itself without the floor: a polished answer has neither effect.

    Both are scaled to the problem: ``eps_s = eps * c`` and
    ``penalty_s = penalty * c / (||J_R||_F^2 / m)`` with ``c`` the mean diagonal of the cost
    Hessian (``||J_R||_F^2 / m`` when there is no cost), so ``penalty_s J_R' J_R`` is about as
    large as the cost Hessian and ``eps_s`` a fixed fraction of it, whatever the units. Then
    ``P`` and ``q`` are divided by a constant (the same minimiser) that brings ``c`` into
    `COST_SCALE`, the range in which the backends' absolute tolerances were tuned, whatever
    the damping (1e-4 or 1e6) or the weights: a cost of scale 1e-8 met proxqp's 1e-11 stopping
    tolerance at 1e-3 relative error, and a damping of 1e6 failed daqp and quadprog.

    The inequalities are otherwise passed through (see `QPData`): they are hard, so no
    regularisation touches them.

    Raises FloatingPointError when the data overflow (no backend can be given infinities),
    or when the damping is too small for the cost to represent (`DAMPING_RESOLUTION`).
    """
    problem = problem.equilibrated()
    WJ, Wz = weighted_rows(problem)
    return qp_data(
        WJ,
        Wz,
        problem.J_R,
        problem.xdot_R,
        problem.damping,
        (problem.G, problem.h),
        (problem.lb, problem.ub),
        penalty,
        eps,
    )


def qp_data(
    WJ: Array,
    Wz: Array,
    J: Array,
    xdot: Array,
    damping: float,
    rows: tuple[Array | None, Array | None],
    bounds: tuple[Array | None, Array | None],
    penalty: float,
    eps: float,
) -> QPData:
    """`assemble_qp` on arrays: the weighted rows ``(Q J_C, Q zdot)``, the equality rows
    ``J x = xdot`` (any number, none included: the QP cascade's first level has none), the
    damping, ``(G, h)`` and ``(lb, ub)`` (None: none), with the regularisation and scaling
    described there (the rows are taken as they are: equilibrating them is the caller's)."""
    n = WJ.shape[1]
    m = max(J.shape[0], 1)
    P = WJ.T @ WJ
    q = -(WJ.T @ Wz)
    lam2 = damping**2
    largest = float(P.diagonal().max(initial=0.0))
    if 0.0 < lam2 < DAMPING_RESOLUTION * largest:
        raise FloatingPointError(
            f"the damping ({damping:.1e}) is below the round-off of the QP's Hessian "
            f"(diagonal up to {largest:.1e}): no QP backend can answer it to 1e-6; the closed "
            f"forms can"
        )
    jj = float(np.vdot(J, J))
    # mean diagonal of the cost Hessian (vdot(WJ, WJ) = trace(P)); without one, J_R's scale
    scale = float(np.vdot(WJ, WJ)) / n + lam2 or jj / m or 1.0
    if jj > 0.0:
        penalty_s = penalty * scale * m / jj
        P += penalty_s * (J.T @ J)
        q -= penalty_s * (J.T @ xdot)
    P.ravel()[:: n + 1] += max(lam2, eps * scale)  # P is contiguous: ravel() is a view
    unit = scale / min(max(scale, COST_SCALE[0]), COST_SCALE[1])
    P /= unit
    q /= unit
    if not (np.isfinite(P).all() and np.isfinite(q).all()):
        raise FloatingPointError("the QP data overflowed (P or q is not finite)")
    G, h = rows
    if G is None or h is None:
        G, h = np.zeros((0, n)), np.zeros(0)
    elif not np.isfinite(h).all():
        G, h = G[np.isfinite(h)], h[np.isfinite(h)]
    lb, ub = bounds
    lb = lb if lb is not None and np.isfinite(lb).any() else None
    ub = ub if ub is not None and np.isfinite(ub).any() else None
    # writable copies: some backends (daqp) refuse read-only buffers
    return QPData(
        P=P,
        q=q,
        A=np.array(J),
        b=np.array(xdot),
        G=np.array(G),
        h=np.array(h),
        lb=None if lb is None else np.array(lb),
        ub=None if ub is None else np.array(ub),
    )


def converged_to_round_off(data: QPData, x: Array, y: Array) -> bool:
    """Whether ``(x, y)`` meets the QP's KKT conditions to working accuracy.

    True when ``P x + q + A' y`` and ``A x - b`` are within ``10 n eps`` of the magnitudes that
    make them up (e.g. ``|P| |x| + |q| + |A'| |y|``). An iterative backend with an absolute
    stopping tolerance below that floor (proxqp at ``eps_abs = 1e-11`` on a cost of scale 1e4
    and ``|x| ~ 100``) runs into its iteration limit with an answer as good as the data allow;
    this is the test for accepting it anyway. It reads the equality multipliers only, so with
    inequalities (whose multipliers it would need) it is always False.
    """
    if data.has_inequalities:
        return False
    floor = 10 * x.size * np.finfo(float).eps
    dual = data.P @ x + data.q + data.A.T @ y
    dual_size = np.abs(data.P) @ np.abs(x) + np.abs(data.q) + np.abs(data.A.T) @ np.abs(y)
    primal = data.A @ x - data.b
    primal_size = np.abs(data.A) @ np.abs(x) + np.abs(data.b)
    return bool(
        np.abs(dual).max(initial=0.0) <= floor * dual_size.max(initial=0.0)
        and np.abs(primal).max(initial=0.0) <= floor * primal_size.max(initial=0.0)
    )


def finish(
    problem: TaskProblem, qdot: Array, status: SolveStatus, message: str, solver: str
) -> Solution:
    """The `Solution`, or a FAILED one (zeros) if `qdot` is not an answer by
    `coopik.solvers.verdict.judge` (non-finite, overflow-scale, or missing a row: the primary
    rows are judged for a SOLVED answer only, since a DAMPED or RELAXED one gives them up by
    design)."""
    qdot = np.array(qdot, dtype=float)  # a copy: proxqp hands out a buffer it overwrites
    why = judge(problem, qdot, primary=status is SolveStatus.SOLVED)
    if why:
        detail = f" [{message}]" if message else ""
        return failed(problem, solver, f"not an answer: {why}{detail}")
    return Solution.of(problem, qdot, status, message, solver)


def finish_qp(
    problem: TaskProblem, x: Array, message: str, solver: str, inexact: bool = False
) -> Solution:
    """The solution from a QP backend that reported success: SOLVED only if every primary
    row, inequality row and bound is met to its own scale (`coopik.solvers.verdict`), since
    some backends report success on inconsistent constraints (daqp with a repeated row of
    ``J_R``), others stop at an absolute tolerance that a small row does not meet.

    `x` is first polished (`coopik.solvers.polish`): the exact optimum on the backend's active
    set replaces it when that meets the KKT conditions, since the backends' own answers lose
    the directions that only small weights reach (the QP's Hessian squares the weights).
    An `inexact` backend's answer (`coopik.solvers.qp.INEXACT`: osqp) is polished on any
    rows, the others' only when the rows are unbalanced (`coopik.solvers.polish`)."""
    from coopik.solvers.polish import polish  # it imports this module

    polished = polish(problem, x, always=inexact)
    solution = finish(
        problem, x if polished is None else polished, SolveStatus.SOLVED, message, solver
    )
    if solution.status is SolveStatus.FAILED and problem.has_inequalities:
        # a false claim of success (quadprog's |x| ~ 5e14 on conflicting rows): whether the
        # rows conflict is then the elastic problem's to say, as for a backend that gave up
        return infeasible(problem, solver, solution.message)
    return solution


def finish_spent(
    problem: TaskProblem, x: Array | None, message: str, solver: str
) -> Solution | None:
    """The SOLVED solution from the last iterate `x` of a backend that ran out of its budget,
    when the polish (`coopik.solvers.polish`, at most `MAX_ROUNDS` active-set changes) reaches
    the problem's optimum from it and the verdict accepts that; else None (the step stays
    OVER_BUDGET). An iterative backend stalls on an ill-conditioned QP (undamped, ``P``'s
    condition ~1e14 from its floor ``eps_s``) with its active set already right; the polish
    solves on that set exactly and checks the KKT conditions, so nothing unchecked is marked
    solved."""
    from coopik.solvers.polish import polish  # it imports this module

    if x is None or not np.isfinite(x).all():
        return None
    polished = polish(problem, x, always=True)  # None if x misses a row: no point to start from
    if polished is None:
        return None
    solution = finish(
        problem, polished, SolveStatus.SOLVED, f"{message}; polished from its last iterate", solver
    )
    return solution if solution.ok else None


def finish_unsolved(
    problem: TaskProblem,
    x: Array | None,
    message: str,
    solver: str,
    *,
    round_off: bool = False,
    spent: bool = False,
    polish: bool = True,
    inexact: bool = False,
) -> Solution:
    """The solution from a backend that did not report success (`message` says how): its `x`
    judged as solved when its KKT residuals are at round-off (`round_off`, see
    `converged_to_round_off`; `inexact` as in `finish_qp`), finished by the polish when its
    budget was `spent` and `polish` allows it (`finish_spent`), else `infeasible`'s
    diagnosis, OVER_BUDGET for a spent budget and FAILED otherwise when no row conflicts."""
    if round_off:
        accepted = f"{message}; accepted: KKT residuals at round-off"
        return finish_qp(problem, x, accepted, solver, inexact)
    rescued = finish_spent(problem, x, message, solver) if spent and polish else None
    if rescued is not None:
        return rescued
    otherwise = SolveStatus.OVER_BUDGET if spent else SolveStatus.FAILED
    return infeasible(problem, solver, message, otherwise)


TIME_LIMIT = 0.25
"""Seconds one solve of an iterative backend may take: osqp's own ``time_limit``; proxqp, which
has no clock, is bounded by iteration budgets chosen to end well within it
(`coopik.solvers.direct.PROXQP_MAX_ITER_IN`); `coopik.bench.fuzz` counts a solve that took
longer as over budget."""


def failed(problem: TaskProblem, solver: str, message: str) -> Solution:
    """A FAILED solution: zero joint velocities and the reason."""
    return Solution.of(problem, np.zeros(problem.nq), SolveStatus.FAILED, message, solver)


def unsupported(problem: TaskProblem, solver: str, message: str) -> Solution:
    """An UNSUPPORTED solution: zero joint velocities and what the solver cannot do."""
    return Solution.of(problem, np.zeros(problem.nq), SolveStatus.UNSUPPORTED, message, solver)


def infeasible(
    problem: TaskProblem,
    solver: str,
    message: str,
    otherwise: SolveStatus = SolveStatus.FAILED,
) -> Solution:
    """An INFEASIBLE solution when `coopik.solvers.diagnose` finds conflicting rows; its
    message starts with the account of them (joints by index), then the backend's `message`.

    Called when a backend says infeasible, and also when it gives no answer without saying why
    (daqp, quadprog through qpsolvers) or runs out of budget: the elastic problem then tells
    whether the constraints conflict. When it finds no conflicting row the step is `otherwise`
    (FAILED, or OVER_BUDGET for a spent budget), saying so: a backend's infeasible verdict is
    then false (proxqp gives such verdicts, see `BACKEND_OPTIONS`)."""
    from coopik.solvers.infeasibility import describe, diagnose  # it imports this module

    try:
        conflicts = diagnose(problem)
    except (RuntimeError, ValueError) as error:
        account = f"infeasible (diagnosis failed: {error})"
    else:
        if not conflicts:
            return Solution.of(
                problem,
                np.zeros(problem.nq),
                otherwise,
                f"{message} (the elastic problem finds every constraint satisfiable)",
                solver,
            )
        account = describe(problem, conflicts)
    return Solution.of(
        problem, np.zeros(problem.nq), SolveStatus.INFEASIBLE, f"{account} [{message}]", solver
    )
