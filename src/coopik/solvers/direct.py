"""Persistent QP solvers called through their own Python APIs, warm-started between steps.

``proxqp-direct`` keeps a ``proxsuite.proxqp.dense.QP`` and ``daqp-direct`` a ``daqp.Model``:
the workspace is allocated on the first step (and again when ``n`` or ``m`` change), later steps
only update the data and start from the previous step's result. Both pose the QP of
`coopik.solvers._common.assemble_qp`, the same one as ``qp:*``.
"""

from __future__ import annotations

import daqp
import numpy as np
from numpy.typing import NDArray
from proxsuite import proxqp

from coopik.problem import Array, Solution, TaskProblem
from coopik.solvers._common import (
    QPData,
    assemble_qp,
    converged_to_round_off,
    failed,
    finish_qp,
    finish_unsolved,
)
from coopik.solvers.qp import EPS, PENALTY, PROXQP_EPS_ABS, PROXQP_RHO

_PROXQP_EPS_DUAL_INF = 1e-14
"""proxqp's dual-infeasibility threshold, lowered from 1e-4: P is positive definite, so the QP
is never dual infeasible, but with the default proxqp declares it so whenever
``lambda_min(P)`` is below ~1e-4 (a damping of 0.01 on a cost of scale 10 is enough)."""

_PROXQP_EPS_PRIMAL_INF = 1e-12
"""proxqp's primal-infeasibility threshold, lowered from 1e-4: with inequalities the default
declares feasible problems "primal infeasible" (a 4-joint problem with 8 bounds and rows whose
solution is met to 1e-15 by every other backend, found by the tests); from 1e-8 down it
solves them, and an infeasible problem is still detected."""

_DAQP_EQUALITY = 5
"""daqp's sense flag of an equality row (``blower = A x = bupper``)."""
_DAQP_EXITFLAGS = {
    2: "soft optimal",
    1: "optimal",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "overdetermined initial active set",
}

PROXQP_MAX_ITER = 100
"""``proxqp-direct``'s budget of outer iterations per solve (a well-posed step takes about 3, see
`ProxQPDirect`)."""
PROXQP_MAX_ITER_IN = 100
"""...and of inner iterations per outer one (proxqp's default, 1,500, let an infeasible step
run 15 million iterations, 62 s). Together at most 10,000 inner iterations; the slowest
``proxqp-direct`` solve of `benchmarks/fuzz_solvers.py` is in ``benchmarks/RESULTS.md``,
inside `TIME_LIMIT`."""
PROXQP_WARM_MAX_ITER = 10
"""Outer iterations a warm start may use before the step is re-solved cold: a warm start
that needs more is not helping (one from a previous, infeasible step ran 156 s on a step that
takes 1 ms cold)."""


class ProxQPDirect:
    """``proxqp-direct``: a proxsuite dense QP object kept across steps.

    Each step after the first updates ``H, g, A, b`` (and the inequality rows ``C, u`` and box
    bounds, as proxqp's own constraints) and, with `warm_start`, solves from the previous result
    (``WARM_START_WITH_PREVIOUS_RESULT``); a step whose number of rows changed starts cold. If
    the warm solve ends in anything but PROXQP_SOLVED, the step is re-solved cold (fresh
    ``init``, equality-constrained initial guess) before its outcome is reported: with
    inequalities the warm start may falsely report "primal infeasible" (DESIGN.md). Without
    `warm_start` every step is cold, and a step that did not end SOLVED leaves nothing to warm
    start from.

    Budgets: the warm attempt gets `PROXQP_WARM_MAX_ITER` outer iterations, the cold solve
    `max_iter` (`PROXQP_MAX_ITER`), each outer iteration at most `max_iter_in` inner ones; a
    solve that runs out of them is finished by the polish from its last iterate when that
    reaches the optimum (`coopik.solvers._common.finish_spent`), else OVER_BUDGET (INFEASIBLE
    when the elastic diagnosis finds conflicting rows). proxqp has no clock of its own: these
    iteration budgets are what bound its time, within `TIME_LIMIT` (see `PROXQP_MAX_ITER_IN`).

    Measured at 14 joints, 6 + 30 rows (``benchmarks/solvers.py``): the warm start saves no
    iterations (about 3 either way: the equality-constrained guess is already nearly exact for
    an equality-only QP); what pays is keeping the object, 50 us per step against 89 us with a
    new one.

    Args:
        penalty: weight of the constraint penalty in the QP's cost (see `assemble_qp`).
        eps: relative floor of the QP Hessian's diagonal (see `assemble_qp`).
        eps_abs: proxqp's absolute stopping tolerance.
        proximal_rho: proxqp's proximal weight ``rho``.
        max_iter: proxqp's limit of outer iterations per solve.
        max_iter_in: proxqp's limit of inner iterations per outer one.
        warm_start: start each step from the previous one's primal and dual result.
    """

    name = "proxqp-direct"

    def __init__(
        self,
        penalty: float = PENALTY,
        eps: float = EPS,
        eps_abs: float = PROXQP_EPS_ABS,
        proximal_rho: float = PROXQP_RHO,
        max_iter: int = PROXQP_MAX_ITER,
        max_iter_in: int = PROXQP_MAX_ITER_IN,
        warm_start: bool = True,
    ) -> None:
        self.penalty = float(penalty)
        self.eps = float(eps)
        self.eps_abs = float(eps_abs)
        self.proximal_rho = float(proximal_rho)
        self.max_iter = int(max_iter)
        self.max_iter_in = int(max_iter_in)
        self.warm_start = bool(warm_start)
        #: whether a spent budget's last iterate is polished (`finish_spent`); off while
        #: `coopik.solvers.budget.solve_within` cuts the budget, which the polish would overrun
        self.polish_spent = True
        self._qp: proxqp.dense.QP | None = None
        self._shape: tuple[int, ...] | None = None

    def solve(self, problem: TaskProblem) -> Solution:
        """Solve one step, warm if possible, cold if the warm solve did not converge."""
        try:
            data = assemble_qp(problem, self.penalty, self.eps)
        except FloatingPointError as error:
            return failed(problem, self.name, str(error))
        qp = self._qp
        solved = proxqp.QPSolverOutput.PROXQP_SOLVED
        if self.warm_start and qp is not None and self._shape == _shape(data):
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.settings.max_iter = PROXQP_WARM_MAX_ITER
            qp.update(H=data.P, g=data.q, A=data.A, b=data.b, **self._inequalities(data))
            qp.solve()
            if qp.results.info.status != solved:
                qp = self._cold(data)
        else:
            qp = self._cold(data)
        solution = self._outcome(problem, data, qp)
        if qp.results.info.status != solved or not solution.ok:
            self._qp = None  # nothing to warm-start the next step from
        return solution

    def _cold(self, data: QPData) -> proxqp.dense.QP:
        """A fresh QP object (new preconditioner), solved from the equality-constrained guess."""
        m, n = data.A.shape
        box = data.lb is not None or data.ub is not None
        qp = proxqp.dense.QP(n, m, data.h.size, box)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.eps_dual_inf = _PROXQP_EPS_DUAL_INF
        qp.settings.eps_primal_inf = _PROXQP_EPS_PRIMAL_INF
        qp.settings.max_iter = self.max_iter
        qp.settings.max_iter_in = self.max_iter_in
        qp.settings.verbose = False
        qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        qp.init(
            H=data.P,
            g=data.q,
            A=data.A,
            b=data.b,
            rho=self.proximal_rho,
            **self._inequalities(data),
        )
        qp.solve()
        self._qp, self._shape = qp, _shape(data)
        return qp

    @staticmethod
    def _inequalities(data: QPData) -> dict[str, Array]:
        """proxqp's ``C, l, u`` rows (``-inf <= G x <= h``) and box ``l_box, u_box``."""
        out: dict[str, Array] = {}
        if data.h.size:
            out.update(C=data.G, l=np.full(data.h.size, -np.inf), u=data.h)
        if data.lb is not None or data.ub is not None:
            n = data.q.size
            out["l_box"] = data.lb if data.lb is not None else np.full(n, -np.inf)
            out["u_box"] = data.ub if data.ub is not None else np.full(n, np.inf)
        return out

    def _outcome(self, problem: TaskProblem, data: QPData, qp: proxqp.dense.QP) -> Solution:
        """The step's solution from the QP object's last result."""
        status, x = qp.results.info.status, qp.results.x
        if status == proxqp.QPSolverOutput.PROXQP_SOLVED:
            return finish_qp(problem, x, "", self.name)
        message = f"proxqp: {status.name} after {qp.results.info.iter} iterations"
        return finish_unsolved(
            problem, x, message, self.name,
            round_off=converged_to_round_off(data, x, qp.results.y),
            spent=status == proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED,
            polish=self.polish_spent,
        )  # fmt: skip


class DAQPDirect:
    """``daqp-direct``: a ``daqp.Model`` kept across steps.

    daqp solves ``min 1/2 x'Hx + f'x s.t. blower <= A x <= bupper``, where, when the bounds
    have ``ms`` more entries than ``A`` has rows, the first ``ms`` bound ``x_0 .. x_{ms-1}``
    directly. The primary rows are marked as equalities by their sense flag, ``G x <= h`` are
    rows with ``blower = -inf`` and the problem's ``lb, ub`` are daqp's simple bounds. With
    `warm_start`, later steps call ``Model.update``, which keeps the workspace and starts from
    the previous step's active set (a step whose number of rows changed sets up a new model);
    without it, every step runs ``setup`` again. With only equality rows the active set is
    known in advance, so the warm start saves the allocation, not iterations (1 either way):
    34 us per step against 45 us with a new model each step (``benchmarks/solvers.py``, 14
    joints, 6 + 30 rows).

    Args:
        penalty: weight of the constraint penalty in the QP's cost (see `assemble_qp`).
        eps: relative floor of the QP Hessian's diagonal (see `assemble_qp`).
        warm_start: update the previous model rather than set up a new one.
        **settings: daqp settings (``primal_tol``, ``iter_limit``, ...); ValueError for a
            name daqp does not have (daqp itself ignores it silently).
    """

    name = "daqp-direct"

    def __init__(
        self, penalty: float = PENALTY, eps: float = EPS, warm_start: bool = True, **settings: float
    ) -> None:
        known = daqp.Model().settings
        unknown = sorted(set(settings) - set(known))
        if unknown:
            raise ValueError(
                f"unknown daqp-direct option{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(map(repr, unknown))}; daqp's settings: {', '.join(known)}"
            )
        self.penalty = float(penalty)
        self.eps = float(eps)
        self.warm_start = bool(warm_start)
        self.settings = settings
        self._model: daqp.Model | None = None
        self._shape: tuple[int, ...] | None = None

    def solve(self, problem: TaskProblem) -> Solution:
        """Solve one step; daqp's exit flag decides the status."""
        try:
            x, exitflag = self._run(assemble_qp(problem, self.penalty, self.eps))
        except FloatingPointError as error:
            return failed(problem, self.name, str(error))
        except RuntimeError as error:  # daqp raises when a model could not be set up
            self._model = None
            return failed(problem, self.name, f"daqp: {error}")
        if exitflag > 0:
            return finish_qp(problem, x, "", self.name)
        self._model = None  # a failed model is not a state to warm-start from
        message = f"daqp: exit flag {exitflag} ({_DAQP_EXITFLAGS.get(exitflag, 'unknown')})"
        # infeasible (-1) is daqp's own verdict; for the others the diagnosis tells
        return finish_unsolved(problem, x, message, self.name, spent=exitflag == -4)

    def solve_rows(
        self, P: Array, f: Array, rows: DAQPRows, shape: tuple[int, ...]
    ) -> tuple[Array, int]:
        """daqp on a QP already in its layout (`coopik.fast` writes it, `_daqp_rows`'s
        ``A, bupper, blower, sense``), warm-started like `solve` while `shape` (`_shape`'s
        tuple) stays: ``(x, exitflag)``, optimal when ``exitflag > 0``."""
        try:
            x, exitflag = self._run_rows(P, f, rows, shape)
        except RuntimeError:
            exitflag, x = -7, np.zeros(f.size)
        if exitflag <= 0:
            self._model = None
        return x, exitflag

    def _run(self, data: QPData) -> tuple[np.ndarray, int]:
        """``(x, exitflag)`` from an updated or a new model."""
        return self._run_rows(data.P, data.q, _daqp_rows(data), _shape(data))

    def _run_rows(
        self, P: Array, f: Array, rows: DAQPRows, shape: tuple[int, ...]
    ) -> tuple[np.ndarray, int]:
        """``(x, exitflag)`` from an updated or a new model, on daqp's rows."""
        model = self._model
        A, bupper, blower, sense = rows
        if self.warm_start and model is not None and self._shape == shape:
            flag = model.update(H=P, f=f, A=A, bupper=bupper, blower=blower)
            if flag >= 0:
                x, _, exitflag, _ = model.solve()
                return x, exitflag
        model = daqp.Model()
        if self.settings:
            model.settings = self.settings
        flag, _ = model.setup(P, f, A, bupper, blower, sense)
        if flag < 0:
            return np.zeros(f.size), flag
        self._model, self._shape = model, shape
        x, _, exitflag, _ = model.solve()
        return x, exitflag


def _shape(data: QPData) -> tuple[int, ...]:
    """What a kept workspace must match to be reused: the rows of each kind and the bounds."""
    return daqp_shape(*data.A.shape, data.h.size, data.lb is not None or data.ub is not None)


def daqp_shape(m: int, n: int, p: int, bounded: bool) -> tuple[int, ...]:
    """The key of a daqp workspace: ``m`` primary rows, ``n`` joints, ``p`` inequality rows,
    whether the joints are bounded."""
    return (m, n, p, bounded)


DAQPRows = tuple[Array, Array, Array, NDArray[np.intc]]
"""daqp's ``A, bupper, blower, sense`` (see `_daqp_rows`)."""


def daqp_sense(n_bounds: int, m: int, p: int) -> NDArray[np.intc]:
    """daqp's sense flags for `_daqp_rows`' layout: the ``m`` primary rows after the
    ``n_bounds`` simple bounds are equalities, the ``p`` rows after them inequalities."""
    sense = np.zeros(n_bounds + m + p, dtype=np.intc)
    sense[n_bounds : n_bounds + m] = _DAQP_EQUALITY
    return sense


def _daqp_rows(data: QPData) -> DAQPRows:
    """daqp's ``A, bupper, blower, sense``: simple bounds first (all ``n`` when any), then the
    primary equality rows, then ``G x <= h``."""
    n, p = data.q.size, data.h.size
    bounds = data.lb is not None or data.ub is not None
    lb = data.lb if data.lb is not None else np.full(n, -np.inf)
    ub = data.ub if data.ub is not None else np.full(n, np.inf)
    nb = n if bounds else 0
    A = np.vstack([data.A, data.G]) if p else data.A
    bupper = np.concatenate([ub[:nb], data.b, data.h])
    blower = np.concatenate([lb[:nb], data.b, np.full(p, -np.inf)])
    return A, bupper, blower, daqp_sense(nb, data.b.size, p)
