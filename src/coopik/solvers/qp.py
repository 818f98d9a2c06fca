"""``qp:<backend>``: the problem as a QP, solved by any backend of qpsolvers.

This is the generic, stateless route (one ``qpsolvers.solve_problem`` call per step, no warm
start): it exists to cross-validate the closed forms against independent solvers and to make
every backend qpsolvers finds usable by name. The persistent, warm-started solvers are in
`coopik.solvers.direct`.

The QP is ``minimise 1/2 x'Px + q'x subject to J_R x = xdot_R, G x <= h, lb <= x <= ub`` with
``P = J_C' Q^2 J_C + lambda^2 I`` and ``q = -J_C' Q^2 zdot``, regularised as described in
`coopik.solvers._common.assemble_qp` (``penalty`` and ``eps`` options).
"""

from __future__ import annotations

import warnings
from typing import Any

import qpsolvers
import scipy.sparse as spa

from coopik.problem import Solution, TaskProblem
from coopik.solvers._common import (
    TIME_LIMIT,
    assemble_qp,
    converged_to_round_off,
    failed,
    finish_qp,
    finish_unsolved,
)

PENALTY = 1.0
"""Weight of the constraint penalty, relative to the cost's scale (see `assemble_qp`). Not
called ``rho``, the name of a backend option in osqp and proxqp."""
EPS = 1e-13
"""Relative floor of P's diagonal (see `assemble_qp`). Small enough to move a well-conditioned
answer by ~1e-13 cond(Q J_C Z)^2 (relative); large enough to stay clear of round-off in P
(about 1e-15 of its scale here: quadprog's Cholesky starts failing on singular problems at
eps = 1e-15)."""

PROXQP_EPS_ABS = 1e-11
"""proxqp's absolute stopping tolerance. Its default, 1e-5, is far too loose to cross-check:
the error in ``x`` is about ``eps_abs / lambda_min(P)``, i.e. 1e-7 for lambda_min = 1e-4
(lambda = 0.01) and up to 1e-5 for lambda = 1e-3 on a cost of scale 1e2. Tighter is not
affordable: at 1e-12 the dual residual's round-off floor is often above the tolerance and
proxqp runs to its iteration limit (5x slower on average, milliseconds on such steps)."""

PROXQP_RHO = 1e-9
"""proxqp's proximal weight on ``x`` (its ``rho``; default 1e-6). Each proxqp iteration removes
a fraction ``lambda_min(P) / (lambda_min(P) + rho)`` of the proximal bias, so with the default
and a small damping (``lambda_min`` = 1e-6 for lambda = 1e-3) it crawls: 16 iterations to a
7e-6 error on a real two-arm step, against 2 iterations and 3e-9 with 1e-9. Undamped,
``lambda_min(P)`` is the floor ``eps_s`` (about 1e-11) and proxqp runs out of its budget (88 of
2,500 fuzzed problems); lowering ``rho`` to 1e-12 let it finish most of them but made one
``qp:proxqp`` solve run 25,528 inner iterations (0.16-0.3 s, qpsolvers cannot pass
``max_iter_in``), so such steps are finished by the polish instead
(`coopik.solvers._common.finish_spent`)."""

BACKEND_OPTIONS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-9,
        "eps_rel": 1e-9,
        "polishing": True,
        "polish_refine_iter": 10,
        "scaling": 0,
        "max_iter": 20_000,
        "time_limit": TIME_LIMIT,
        "raise_error": False,
    },
    "proxqp": {
        "backend": "dense",
        "eps_abs": PROXQP_EPS_ABS,
        "eps_rel": 0.0,
        "rho": PROXQP_RHO,
        "max_iter": 20,
    },
    "daqp": {},
    "quadprog": {},
}
"""Default options per backend, tight enough to cross-validate at 1e-6. osqp is a first-order
method: its ADMM answer is only accurate to about ``eps / lambda_min(P)``, so it needs
polishing (a solve of the KKT system on the active set) to reach 1e-6 on problems with a small
damping. With osqp's Ruiz scaling on, polishing fails on such problems (P's condition number
~1e6) and the ADMM answer is returned, off by up to 1e-2; unscaled (``scaling=0``) and with 10
refinement steps instead of 3, it succeeded on every random problem of the tests (worst error
5e-9). proxqp: see `PROXQP_EPS_ABS` and `PROXQP_RHO`; qpsolvers cannot pass proxqp's
``eps_dual_inf``, so ``qp:proxqp`` may falsely report a strictly convex QP dual infeasible (a
FAILED step) when ``lambda_min(P) < ~1e-4``, nor ``eps_primal_inf``, so with inequalities
``qp:proxqp`` may falsely report a feasible QP primal infeasible (an INFEASIBLE step);
``proxqp-direct`` lowers both thresholds.
Budgets (every solve bounded, `TIME_LIMIT`): osqp stops itself at ``max_iter`` or
``time_limit``; proxqp, which has no time limit, at ``max_iter`` outer iterations (each runs at
most proxqp's 1,500 inner ones; without a limit an infeasible problem ran 62 s). A solve that
spends its budget is finished by the polish from the last iterate when that reaches the
optimum (`coopik.solvers._common.finish_spent`), else it is OVER_BUDGET.
Active-set backends (daqp, quadprog) are exact up to round-off with their defaults. Backends
not listed run with their defaults."""


INEXACT = frozenset({"osqp"})
"""Backends whose answers `coopik.solvers._common.finish_qp` always polishes: osqp's ADMM
answer is accurate to its tolerances only when its own polishing fails, which made an answer
wrong on balanced rows (`benchmarks/fuzz_solvers.py`). proxqp, at `PROXQP_EPS_ABS`, was never
wrong on balanced rows, so like the active-set backends it is polished only on unbalanced
ones (`coopik.solvers.polish.BALANCED_SPREAD`)."""

BOUNDS_AS_ROWS = frozenset({"osqp"})
"""Backends given the finite bounds as rows of ``G`` rather than as ``lb, ub``: qpsolvers turns
osqp's bounds into ``+-I`` rows with infinite right-hand sides for the missing ones, and osqp,
unscaled (see `BACKEND_OPTIONS`), then stalls at its iteration limit on problems it solves at
once without those rows."""


def qp_backends() -> list[str]:
    """The qpsolvers backends installed here (``qpsolvers.available_solvers``)."""
    return list(qpsolvers.available_solvers)


class QPSolver:
    """``qp:<backend>``: one qpsolvers call per step on the regularised QP.

    Args:
        backend: a name from `qp_backends`.
        penalty: weight of the constraint penalty added to ``P`` (see `assemble_qp`).
        eps: relative floor of ``P``'s diagonal (see `assemble_qp`).
        **options: backend options, overriding `BACKEND_OPTIONS`.
    """

    def __init__(
        self, backend: str, penalty: float = PENALTY, eps: float = EPS, **options: Any
    ) -> None:
        if backend not in qpsolvers.available_solvers:
            raise ValueError(
                f"qpsolvers backend {backend!r} is not installed; available: "
                f"{', '.join(qpsolvers.available_solvers)}"
            )
        self.backend = backend
        self.name = f"qp:{backend}"
        self.penalty = float(penalty)
        self.eps = float(eps)
        self.options = {**BACKEND_OPTIONS.get(backend, {}), **options}
        self._sparse = backend not in qpsolvers.dense_solvers  # e.g. osqp takes CSC only
        #: whether every answer is polished (`INEXACT`)
        self.inexact = backend in INEXACT
        #: whether a spent budget's last iterate is polished (`finish_spent`); off while
        #: `coopik.solvers.budget.solve_within` cuts the budget, which the polish would overrun
        self.polish_spent = True

    def solve(self, problem: TaskProblem) -> Solution:
        """Solve one step; backend errors and warnings end up in the solution's message."""
        try:
            qp = assemble_qp(problem, self.penalty, self.eps)
        except FloatingPointError as error:
            return failed(problem, self.name, str(error))
        P, A, G, h, lb, ub = qp.P, qp.A, qp.G, qp.h, qp.lb, qp.ub
        if self.backend in BOUNDS_AS_ROWS:
            (G, h), lb, ub = qp.bounds_as_rows(), None, None
        if self._sparse:
            P, A, G = spa.csc_matrix(P), spa.csc_matrix(A), spa.csc_matrix(G)
        rows = h.size > 0
        qp_problem = qpsolvers.Problem(
            P, qp.q, G if rows else None, h if rows else None, A, qp.b, lb, ub
        )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = qpsolvers.solve_problem(qp_problem, solver=self.backend, **self.options)
            except Exception as error:  # whatever a backend raises, the step has FAILED
                return failed(problem, self.name, f"{self.backend} raised {error!r}")
        said = "; ".join(str(w.message) for w in caught)
        x, y = result.x, result.y
        if result.found and x is not None:
            return finish_qp(problem, x, said, self.name, self.inexact)
        status = self._backend_status(result)
        message = f"{self.backend} found no solution" + (f" (status {status})" if status else "")
        if said:
            message += f": {said}"
        round_off = x is not None and y is not None and converged_to_round_off(qp, x, y)
        # osqp: "maximum iterations reached", "run time limit reached"; proxqp: MAX_ITER_REACHED
        spent = any(word in status.lower() for word in ("max", "limit"))
        # else whether the constraints conflict (the backend may not say: daqp, quadprog here)
        return finish_unsolved(
            problem, x, message, self.name, round_off=round_off, spent=spent,
            polish=self.polish_spent, inexact=self.inexact,
        )  # fmt: skip

    @staticmethod
    def _backend_status(result: qpsolvers.Solution) -> str:
        """The backend's own status string, when qpsolvers kept it."""
        info = result.extras.get("info") if result.extras else None
        return str(info.status) if info is not None and hasattr(info, "status") else ""
