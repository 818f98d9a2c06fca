"""Strict priority levels: a stack of tasks where lower levels never disturb higher ones.

A `HierarchicalProblem` holds any number of `Level` s. Level 0 is the primary (in coopik, the
relative task); each following level is solved as well as it can be without changing how well
every higher level is met. With ``W_k = diag(weights_k)`` level ``k`` asks for

```
W_k J_k qdot = W_k x_k        (equality rows, least squares when in conflict)
G_k qdot <= h_k               (inequality rows, optional)
```

`solve_hierarchy` answers it in one of two ways, which agree on equality-only hierarchies to
1e-6 rad/s (tests: random hierarchies of 3-4 levels, in conflict or leaving joints free): both
return the minimum-norm lexicographic optimum.

* ``"null-space"``, recursive null-space projection (Siciliano and Slotine 1991):
  ``qdot_0 = (W_0 J_0)^+ W_0 x_0`` and for each level ``k``
  ``qdot_k = qdot_{k-1} + (W_k J_k N_{k-1})^+ W_k (x_k - J_k qdot_{k-1})``, with ``N_k`` the
  projector on the null space of every level up to ``k``. ``N_k = Z_k Z_k'`` is carried as an
  orthonormal basis ``Z_k`` (from the SVD of ``W_k J_k Z_{k-1}``), never by subtracting
  projectors, so no round-off builds up in it. Singular values at or below
  ``rcond ||W_k J_k||_F`` count as zero (the cutoff of `coopik.solvers.closed_form`); with a
  damping ``lambda_k > 0`` the level's pseudoinverse is the damped one,
  ``sigma / (sigma^2 + lambda_k^2)``. With two undamped levels this is the paper's eq. 15 (the
  ``closed-form`` solver's answer). It cannot honour inequalities (UNSUPPORTED).
* ``"qp-cascade"``, a cascade of QPs (Kanoun, Lamiraux and Wieber 2011): level ``k`` minimises
  ``1/2 ||W_k (J_k qdot - x_k)||^2 + 1/2 ||w||^2`` subject to ``G_k qdot - w <= h_k`` and to every
  higher level's optimum: ``J_i qdot = J_i qdot*_i`` for the equality rows (which keeps their
  achieved residual) and ``G_i qdot <= h_i + w*_i`` for the inequality rows, ``w*_i`` the
  optimal slack found at level ``i`` (clipped at 0). Each QP is regularised exactly like the
  ``qp:*`` solvers' (`coopik.solvers._common.assemble_qp`), so the answer tends to the
  minimum-norm one; the kept equality rows are first reduced to an independent set (SVD), as a
  level in conflict with higher ones would otherwise hand the backend dependent constraints.
  A last stage (`_minimum_norm`) then picks the smallest ``qdot`` that keeps every level's
  optimum: each level's regularised QP only tends to it (up to 4e-3 rad/s away when the
  levels leave joints free).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import qpsolvers
from numpy.typing import ArrayLike

from coopik.problem import (
    Array,
    Solution,
    SolveStatus,
    TaskProblem,
    _labels,
    _matrix,
    _rhs,
    _vector,
    _weights,
)
from coopik.solvers._common import bounds_as_rows, finish, qp_data
from coopik.solvers.closed_form import RCOND
from coopik.solvers.qp import BACKEND_OPTIONS, EPS, PENALTY

__all__ = [
    "METHODS",
    "HierarchicalProblem",
    "HierarchySolution",
    "HierarchySolver",
    "Level",
    "solve_hierarchy",
]

METHODS = ("null-space", "qp-cascade")
"""The methods `solve_hierarchy` accepts."""

CASCADE_BACKENDS = ("quadprog", "daqp")
"""The qpsolvers backends the cascade is meant for: active-set, exact up to round-off."""

CASCADE_OPTIONS: dict[str, dict[str, float]] = {"daqp": {"primal_tol": 1e-9, "eta_prox": 1e-12}}
"""Backend options of the cascade, over `coopik.solvers.qp.BACKEND_OPTIONS`. daqp regularises a
near-singular ``P`` (the ``eps`` floor only) by proximal-point iterations, and with its defaults
stops them with an inequality violated by up to 1e-6 and an answer off by 1e-6, which the next
level would then keep as an optimal slack; with these the violation is ~1e-12 and the answer
within ~1e-10 of the null-space method's."""

SATURATED_TOL = 1e-9
"""An inequality row whose optimal slack exceeds ``SATURATED_TOL (1 + |h|)`` is saturated."""

CONSTRAINT_RANK_TOL = 1e-10
"""The kept equality rows of the cascade are reduced to the right singular vectors whose
singular values exceed this fraction of the largest (dependent rows are dropped)."""


@dataclass(frozen=True, eq=False)
class Level:
    """One priority level: weighted equality rows and optional inequality rows.

    Attributes:
        J: the level's Jacobian, ``m x n`` (``m`` may be 0 for an inequality-only level).
        target: the desired ``J qdot``, ``m``.
        weights: diagonal of ``W``, ``m`` entries >= 0 (default all ones); a zero weight
            removes its row exactly.
        labels: optional name per row of ``J``.
        G, h: optional inequality rows ``G qdot <= h`` (``p x n`` and ``p``; ``h`` may be
            ``+inf``: no bound). Both or neither.
        name: optional name of the level, for messages.
    """

    J: Array
    target: Array
    weights: Array | None = None
    labels: tuple[str, ...] | None = field(default=None)
    G: Array | None = None
    h: Array | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if (self.G is None) != (self.h is None):
            raise ValueError("G and h go together: give both or neither")
        J = np.asarray(self.J, dtype=float)
        G = None if self.G is None else np.asarray(self.G, dtype=float)
        if J.size == 0:
            # the joint count from J's own shape (0 x n, a task with no row this step), or G's
            cols = J.shape[1] if J.ndim == 2 and J.shape[1] else None
            if cols is None and G is not None and G.ndim == 2:
                cols = G.shape[-1]
            if cols is None:
                raise ValueError(f"J has no rows and no G gives the joint count (shape {J.shape})")
            J = J.reshape(0, cols)
        J = _matrix("J", J)
        m, n = J.shape
        if n == 0:
            raise ValueError("J has no columns: the level needs at least one joint")
        object.__setattr__(self, "J", J)
        object.__setattr__(self, "target", _vector("target", self.target, m, "one per row of J"))
        weights = np.ones(m) if self.weights is None else self.weights
        object.__setattr__(self, "weights", _weights(weights, m, "one per row of J"))
        if self.labels is not None:
            labels = _labels("labels", self.labels, m, "one per row of J")
            object.__setattr__(self, "labels", labels)
        if G is not None:
            G = _matrix("G", G.reshape(0, n) if G.size == 0 else G, n)
            h = _rhs(self.h, G.shape[0])
            object.__setattr__(self, "G", G)
            object.__setattr__(self, "h", h)

    @property
    def nq(self) -> int:
        """Number of joint velocities (columns)."""
        return self.J.shape[1]

    @property
    def has_inequalities(self) -> bool:
        """Whether the level has an inequality row with a finite bound."""
        return self.h is not None and bool(np.isfinite(self.h).any())

    def weighted_rows(self) -> tuple[Array, Array]:
        """``(W J, W target)`` without the zero-weight rows."""
        w, J, x = self.weights, self.J, self.target
        if not w.all():
            keep = w > 0
            w, J, x = w[keep], J[keep], x[keep]
        return w[:, None] * J, w * x

    def residual(self, qdot: ArrayLike) -> float:
        """``||W (J qdot - target)||``."""
        return float(np.linalg.norm(self.weights * (self.J @ np.asarray(qdot) - self.target)))

    def violation(self, qdot: ArrayLike) -> float:
        """The largest of ``G qdot - h``, clipped at 0 (0 without inequalities)."""
        if self.G is None or not self.G.shape[0]:
            return 0.0
        return max(0.0, float(np.max(self.G @ np.asarray(qdot) - self.h)))


@dataclass(frozen=True, eq=False)
class HierarchicalProblem:
    """Priority levels, level 0 first (the primary).

    Attributes:
        levels: the levels, highest priority first; all with the same number of columns.
        damping: ``lambda >= 0`` of the levels' damped pseudoinverses (null-space method)
            or of their ``||qdot||`` term (cascade). A number applies to every level but level
            0 (the primary, exact like `TaskProblem`'s ``J_R``); a sequence gives one value per
            level, level 0 included.
    """

    levels: tuple[Level, ...]
    damping: float | tuple[float, ...] = 0.0

    def __post_init__(self) -> None:
        levels = tuple(self.levels)
        if not levels:
            raise ValueError("a hierarchy needs at least one level")
        n = None
        for i, level in enumerate(levels):
            if not isinstance(level, Level):
                raise ValueError(f"level {i} must be a Level, got {type(level).__name__}")
            if n is None:
                n = level.nq
            elif level.nq != n:
                raise ValueError(
                    f"level {i}: J must have {n} columns (as level 0), got shape {level.J.shape}"
                )
            if level.G is not None and level.G.shape[1] != n:
                raise ValueError(f"level {i}: G must have {n} columns, got shape {level.G.shape}")
        object.__setattr__(self, "levels", levels)
        if np.ndim(self.damping) == 0:
            damping = (0.0,) + (float(self.damping),) * (len(levels) - 1)  # type: ignore[arg-type]
        else:
            damping = tuple(float(d) for d in self.damping)  # type: ignore[union-attr]
            if len(damping) != len(levels):
                raise ValueError(
                    f"damping must be a number or have {len(levels)} entries (one per level), "
                    f"got {len(damping)}"
                )
        for i, d in enumerate(damping):
            if not np.isfinite(d) or d < 0:
                raise ValueError(f"level {i}: damping must be a finite number >= 0, got {d}")
        object.__setattr__(self, "damping", damping)

    @classmethod
    def build(
        cls, levels: Sequence[Level | dict], damping: float | Sequence[float] = 0.0
    ) -> HierarchicalProblem:
        """The problem from `Level` s or dicts of `Level`'s fields; any validation error is
        re-raised naming the level (``level 2: weights must be >= 0 ...``)."""
        built = []
        for i, level in enumerate(levels):
            try:
                built.append(level if isinstance(level, Level) else Level(**level))
            except ValueError as error:
                raise ValueError(f"level {i}: {error}") from None
        return cls(tuple(built), damping if np.ndim(damping) == 0 else tuple(damping))  # type: ignore[arg-type]

    @classmethod
    def from_task_problem(cls, problem: TaskProblem) -> HierarchicalProblem:
        """Two levels: ``J_R`` (level 0) and the weighted secondary rows (level 1); the
        problem's ``G, h`` go to level 0 (hard). Bounds are not carried over."""
        return cls(
            (
                Level(problem.J_R, problem.xdot_R, G=problem.G, h=problem.h, name="primary"),
                Level(problem.J_C, problem.zdot, problem.weights, problem.labels, name="secondary"),
            ),
            problem.damping,
        )

    @property
    def nq(self) -> int:
        """Number of joint velocities."""
        return self.levels[0].nq

    @property
    def has_inequalities(self) -> bool:
        """Whether any level has a finite inequality row."""
        return any(level.has_inequalities for level in self.levels)

    def residuals(self, qdot: ArrayLike) -> tuple[float, ...]:
        """``||W_k (J_k qdot - x_k)||`` of every level."""
        return tuple(level.residual(qdot) for level in self.levels)

    def violations(self, qdot: ArrayLike) -> tuple[float, ...]:
        """The worst inequality violation of every level (0 without inequalities)."""
        return tuple(level.violation(qdot) for level in self.levels)


@dataclass(frozen=True, eq=False)
class HierarchySolution:
    """The answer to a `HierarchicalProblem`.

    Attributes:
        qdot: joint velocities, never NaN (zeros when the solve failed).
        status: how the solve ended (SOLVED, FAILED, INFEASIBLE or UNSUPPORTED).
        message: detail (dropped directions, which level's QP failed and why).
        residuals: ``||W_k (J_k qdot - x_k)||`` per level.
        violations: the worst ``G_k qdot - h_k`` per level, clipped at 0.
        method: ``"null-space"`` or ``"qp-cascade"``.
        seconds: wall-clock time of the solve.
    """

    qdot: Array
    status: SolveStatus
    message: str
    residuals: tuple[float, ...]
    violations: tuple[float, ...]
    method: str
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        """True when the solve produced a usable answer."""
        return self.status in (SolveStatus.SOLVED, SolveStatus.DAMPED)


def solve_hierarchy(
    problem: HierarchicalProblem,
    method: str = "null-space",
    backend: str = "quadprog",
    rcond: float = RCOND,
    penalty: float = PENALTY,
    eps: float = EPS,
) -> HierarchySolution:
    """Solve `problem` by `method` (see the module docstring); never raises for a numerical
    failure. `backend` (qp-cascade): a qpsolvers backend, quadprog or daqp; `rcond`
    (null-space): the relative singular-value cutoff; `penalty`, `eps` (qp-cascade): the
    regularisation of `assemble_qp`."""
    if method not in METHODS:
        raise ValueError(f"unknown hierarchy method {method!r}; available: {', '.join(METHODS)}")
    start = time.perf_counter()
    n = problem.nq
    try:
        if method == "null-space":
            if problem.has_inequalities:
                qdot, status, message = (
                    np.zeros(n),
                    SolveStatus.UNSUPPORTED,
                    "null-space ignores inequalities: use method='qp-cascade'",
                )
            else:
                qdot, status, message = _null_space(problem, rcond)
        else:
            if backend not in qpsolvers.available_solvers:
                raise ValueError(
                    f"qpsolvers backend {backend!r} is not installed; available: "
                    f"{', '.join(qpsolvers.available_solvers)}"
                )
            qdot, status, message = _cascade(problem, backend, penalty, eps)
    except np.linalg.LinAlgError as error:
        qdot, status, message = np.zeros(n), SolveStatus.FAILED, f"linear algebra failure: {error}"
    if not np.isfinite(qdot).all():
        qdot, status, message = np.zeros(n), SolveStatus.FAILED, f"non-finite result: {message}"
    return HierarchySolution(
        qdot=qdot,
        status=status,
        message=message,
        residuals=problem.residuals(qdot),
        violations=problem.violations(qdot),
        method=method,
        seconds=time.perf_counter() - start,
    )


def _null_space(problem: HierarchicalProblem, rcond: float) -> tuple[Array, SolveStatus, str]:
    """Recursive null-space projection in an orthonormal null-space basis."""
    n = problem.nq
    qdot = np.zeros(n)
    Z = np.eye(n)  # orthonormal basis of the null space of the levels so far
    notes = []
    for k, (level, lam) in enumerate(zip(problem.levels, problem.damping, strict=True)):
        if Z.shape[1] == 0:
            break  # no freedom left: the remaining levels get nothing
        WJ, Wx = level.weighted_rows()
        if WJ.shape[0] == 0:
            continue
        A = WJ @ Z
        b = Wx - WJ @ qdot
        u, s, vt = np.linalg.svd(A, full_matrices=True)
        cutoff = rcond * float(np.linalg.norm(WJ))
        keep = s > cutoff
        rank = int(np.count_nonzero(keep))
        if lam > 0:
            f = s / (s * s + lam * lam)
        else:
            f = np.divide(1.0, s, out=np.zeros_like(s), where=keep)
        r = s.size
        qdot = qdot + Z @ (vt[:r].T @ (f * (u[:, :r].T @ b)))
        dropped = int(np.count_nonzero(~keep & (s > 0)))
        if dropped:
            notes.append(f"level {k}: {dropped} directions with gain <= {cutoff:.1e} dropped")
        Z = Z @ vt[rank:].T
    return qdot, SolveStatus.SOLVED, "; ".join(notes)


def _independent_rows(A: Array, b: Array) -> tuple[Array, Array]:
    """``(V', V' x)`` equivalent to the consistent ``A x = b``: the rows of ``A`` reduced to
    an orthonormal basis of their span (singular values above `CONSTRAINT_RANK_TOL` of the
    largest); ``b`` must be ``A x0`` for some ``x0``, and the result is computed from the
    least-squares ``x0``."""
    if A.shape[0] == 0:
        return A, b
    u, s, vt = np.linalg.svd(A, full_matrices=False)
    keep = s > CONSTRAINT_RANK_TOL * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
    # V_r' x = V_r' x0 with x0 = V_r S_r^-1 U_r' b, i.e. S_r^-1 U_r' b
    return vt[keep], (u[:, keep].T @ b) / s[keep]


def _cascade(
    problem: HierarchicalProblem, backend: str, penalty: float, eps: float
) -> tuple[Array, SolveStatus, str]:
    """The cascade of QPs, one per level, each keeping the higher levels' optimum."""
    n = problem.nq
    options = {**BACKEND_OPTIONS.get(backend, {}), **CASCADE_OPTIONS.get(backend, {})}
    eq_rows: list[Array] = []  # the kept equality rows (unweighted, zero-weight rows removed)
    eq_rhs: list[Array] = []
    G_kept: list[Array] = [np.zeros((0, n))]
    h_kept: list[Array] = [np.zeros(0)]
    qdot = np.zeros(n)
    for k, (level, lam) in enumerate(zip(problem.levels, problem.damping, strict=True)):
        keep = level.weights > 0
        J, x, w = level.J[keep], level.target[keep], level.weights[keep]
        if level.G is not None and np.isfinite(level.h).any():
            finite = np.isfinite(level.h)
            Gk, hk = level.G[finite], level.h[finite]
        else:
            Gk, hk = np.zeros((0, n)), np.zeros(0)
        if J.shape[0] == 0 and Gk.shape[0] == 0:
            continue
        p = Gk.shape[0]
        # variables [qdot; slack] (the slack only when the level has inequality rows)
        A, b = _independent_rows(
            np.vstack(eq_rows) if eq_rows else np.zeros((0, n)),
            np.concatenate(eq_rhs) if eq_rhs else np.zeros(0),
        )
        pad = np.zeros
        weights = np.concatenate([w, np.ones(p)])
        J_level = np.block([[J, pad((J.shape[0], p))], [pad((p, n)), np.eye(p)]])
        G_all = np.block(
            [[np.vstack(G_kept), pad((sum(g.shape[0] for g in G_kept), p))], [Gk, -np.eye(p)]]
        )
        try:
            qp = qp_data(
                weights[:, None] * J_level,
                weights * np.concatenate([x, pad(p)]),
                np.hstack([A, pad((A.shape[0], p))]),
                b,
                lam,
                (G_all, np.concatenate([*h_kept, hk])),
                (None, None),
                penalty,
                eps,
            )
        except FloatingPointError as error:
            return np.zeros(n), SolveStatus.FAILED, f"level {k}: {error}"
        rows = qp.h.size > 0
        eqs = qp.b.size > 0
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = qpsolvers.solve_problem(
                    qpsolvers.Problem(
                        qp.P,
                        qp.q,
                        qp.G if rows else None,
                        qp.h if rows else None,
                        qp.A if eqs else None,
                        qp.b if eqs else None,
                    ),
                    solver=backend,
                    **options,
                )
            except Exception as error:  # whatever a backend raises, the solve has FAILED
                return np.zeros(n), SolveStatus.FAILED, f"level {k}: {backend} raised {error!r}"
        if not result.found or result.x is None:
            said = "; ".join(str(c.message) for c in caught)
            detail = f" ({said})" if said else ""
            status = SolveStatus.INFEASIBLE if k == 0 and rows else SolveStatus.FAILED
            return np.zeros(n), status, f"level {k}: {backend} found no solution{detail}"
        qdot = np.array(result.x[:n], dtype=float)
        if J.shape[0]:
            eq_rows.append(J)
            eq_rhs.append(J @ qdot)
        if p:
            # A saturated row (optimal slack w* > 0) must stay at h + w* at every lower level:
            # were it below, the level's cost would drop below its optimum. It is kept as an
            # equality row, which also spares the backend an inequality that is degenerate with
            # the equalities (a row of G conflicting with a higher equality, say).
            excess = Gk @ qdot - hk
            saturated = excess > SATURATED_TOL * (1.0 + np.abs(hk))
            if saturated.any():
                eq_rows.append(Gk[saturated])
                eq_rhs.append(Gk[saturated] @ qdot)
            G_kept.append(Gk[~saturated])
            h_kept.append(hk[~saturated] + np.maximum(excess[~saturated], 0.0))
    if not eq_rows:
        return qdot, SolveStatus.SOLVED, ""
    A, b = _independent_rows(np.vstack(eq_rows), np.concatenate(eq_rhs))
    return _minimum_norm(qdot, A, b, np.vstack(G_kept), np.concatenate(h_kept), backend, options)


def _minimum_norm(
    qdot: Array, A: Array, b: Array, G: Array, h: Array, backend: str, options: dict
) -> tuple[Array, SolveStatus, str]:
    """The smallest ``qdot`` that keeps every level's optimum (``A qdot = b``, ``A`` with
    orthonormal rows, and ``G qdot <= h``): the lexicographic optimum is a set when the levels
    leave joints free, and each level's regularised QP (`assemble_qp`'s floor) only
    approximately picks its smallest member (up to 4e-3 away on random redundant
    hierarchies). Without inequalities that is ``A' b``; with them one more QP, ``P = I``,
    which keeps the cascade's answer `qdot` (saying so) if the backend finds none."""
    if not G.shape[0]:
        return A.T @ b, SolveStatus.SOLVED, ""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = qpsolvers.solve_problem(
                qpsolvers.Problem(
                    np.eye(qdot.size), np.zeros(qdot.size), G, h, A if b.size else None,
                    b if b.size else None,
                ),
                solver=backend,
                **options,
            )  # fmt: skip
        except Exception:
            result = None
    if result is None or not result.found or result.x is None:
        return qdot, SolveStatus.SOLVED, "minimum-norm stage found no solution: not minimum-norm"
    return np.array(result.x, dtype=float), SolveStatus.SOLVED, ""


class HierarchySolver:
    """A `coopik.solvers.Solver` that answers a flat `TaskProblem` as a hierarchy.

    Level 0 is ``J_R`` (with the problem's hard inequalities, bounds as rows of ``G``: the
    cascade honours them, the null-space method refuses them, UNSUPPORTED). The secondary rows
    are split by task, the part of their label before ``:`` (``obstacles:...``): one level per
    name of `priority`, in order, then one last level with the rows of every task not listed.
    A listed task with no row at a step (an inactive obstacle task) gives an empty level.

    Args:
        priority: secondary task names, highest priority first.
        method: ``"null-space"`` or ``"qp-cascade"``.
        **options: the other options of `solve_hierarchy` (``backend``, ``rcond``, ...).
    """

    def __init__(self, priority: Sequence[str], method: str = "null-space", **options) -> None:
        if method not in METHODS:
            raise ValueError(
                f"unknown hierarchy method {method!r}; available: {', '.join(METHODS)}"
            )
        unknown = sorted(set(options) - _SOLVE_OPTIONS)
        if unknown:
            raise ValueError(
                f"unknown hierarchy options {unknown}; available: {sorted(_SOLVE_OPTIONS)}"
            )
        self.priority = tuple(priority)
        if len(set(self.priority)) != len(self.priority):
            raise ValueError(f"priority lists a task twice: {list(self.priority)}")
        self.method = method
        self.options = options
        self.name = f"hierarchy:{method}"

    def hierarchy(self, problem: TaskProblem) -> HierarchicalProblem:
        """The `HierarchicalProblem` of one step's flat problem."""
        n = problem.nq
        G, h = _hard_rows(problem)
        levels = [Level(problem.J_R, problem.xdot_R, G=G, h=h, name="primary")]
        tasks = np.array([label.split(":", 1)[0] for label in problem.labels or ()], dtype=object)
        if problem.labels is None:
            tasks = np.full(problem.J_C.shape[0], "", dtype=object)
        listed = np.zeros(tasks.size, dtype=bool)
        for name in (*self.priority, None):
            rows = ~listed if name is None else tasks == name
            if name is None and not rows.any():
                break
            listed |= rows
            levels.append(
                Level(
                    problem.J_C[rows].reshape(-1, n),
                    problem.zdot[rows],
                    problem.weights[rows],
                    name=name or "others",
                )
            )
        return HierarchicalProblem(tuple(levels), problem.damping)

    def solve(self, problem: TaskProblem) -> Solution:
        """Solve one step; the message names the method's outcome per level when not clean."""
        answer = solve_hierarchy(self.hierarchy(problem), self.method, **self.options)
        if answer.ok:  # judged like every solver's answer (`coopik.solvers.verdict`)
            return finish(problem, answer.qdot, answer.status, answer.message, self.name)
        return Solution.of(problem, answer.qdot, answer.status, answer.message, self.name)


_SOLVE_OPTIONS = frozenset({"backend", "rcond", "penalty", "eps"})
"""The options of `solve_hierarchy` a `HierarchySolver` passes on."""


def _hard_rows(problem: TaskProblem) -> tuple[Array | None, Array | None]:
    """The problem's ``G, h`` with its finite bounds appended as rows (None when none)."""
    G, h = bounds_as_rows(problem.nq, problem.G, problem.h, problem.lb, problem.ub)
    return (G, h) if G.shape[0] else (None, None)
