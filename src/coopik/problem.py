"""The per-step problem every solver answers, as plain arrays.

A `TaskProblem` is the only thing a solver sees: no robot model, no tasks. That is what lets a
scenario run record every step and replay it to every solver (cross-validation, benchmarks,
regression tests on real problems).

The problem, with ``W = diag(weights)`` (the paper's ``Q``) and ``lambda = damping``:

```
minimise    1/2 ||W (zdot - J_C qdot)||^2 + 1/2 lambda^2 ||qdot||^2
subject to  J_R qdot = xdot_R
            lb <= qdot <= ub           (optional hard bounds)
            G qdot <= h                (optional hard inequality rows)
```

With ``lambda = 0``, ``J_R`` of full row rank and no inequalities, the minimum-norm minimiser is
the paper's weighted equation 15. The closed forms cannot honour inequalities (they refuse a
problem that has any, see `SolveStatus.UNSUPPORTED`); every QP solver does.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


DEFAULT_DAMPING = 0.01
"""The damping ``lambda`` a `coopik.Controller` (and a scenario's ``solver.damping``) takes
unless told otherwise. ``lambda`` weighs ``||qdot||`` (rad/s or m/s) against the weighted
secondary rows (their target's units: m/s, rad/s), so it is in those units per unit of joint
rate (m/rad for a Cartesian row, 1 for a joint row). Where eq. 15 is well posed it moves the
answer by ``(lambda / sigma)^2`` relative along a null-space direction of secondary gain
``sigma`` (1e-4 at ``sigma = 1``); where a row barely reaches the null space it bounds the rate
that row may ask for by ``|z| / (2 lambda)`` (eq. 15: unbounded); and it makes the cost's
Hessian positive definite, so the compiled step's range-space solve applies (`coopik.fast`:
undamped, a UR5 + Kinova pair with avoidance had every step declined as ill-conditioned) and
every solver has the same one minimiser. The QPs represent it for weighted rows up to about
1e6 on the Hessian's diagonal (`coopik.solvers._common.DAMPING_RESOLUTION`). 0 gives the
paper's undamped eq. 15."""

MAX_MAGNITUDE = 1e150
"""Largest magnitude accepted in a problem's finite data, and its inverse the smallest nonzero
one: beyond them, products such as ``J_C' J_C`` or ``J_R qdot`` overflow or underflow double
precision, so no solver could answer (or check its answer) in floating point (secondary rows
of size 1e-200 gave eq. 15 answers of 1e199). Bounds and ``h`` are not limited (``+-inf``:
no bound)."""


def _array(name: str, value: object) -> Array:
    """`value` as a read-only float array owned by the problem (a copy: a caller writing into
    its own array afterwards changes nothing here); ValueError naming `name` for anything that
    is not real numbers (None, a dict, a string, ragged lists, complex or object arrays)."""
    if value is None or isinstance(value, (dict, str, bytes)):
        raise ValueError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as error:  # ragged lists, unconvertible objects
        raise ValueError(f"{name} must be an array of real numbers: {error}") from None
    if raw.dtype.kind == "c":
        raise ValueError(
            f"{name} must be real, got a complex array (the imaginary part would be lost)"
        )
    if raw.dtype.kind not in "biuf":
        raise ValueError(f"{name} must be an array of real numbers, got dtype {raw.dtype}")
    arr = np.array(raw, dtype=float)
    arr.flags.writeable = False
    return arr


def _matrix(name: str, value: ArrayLike, cols: int | None = None) -> Array:
    """`value` as a finite 2-D float array, with `cols` columns when given (a 0-size value
    with `cols` given is ``0 x cols``: no rows)."""
    arr = _array(name, value)
    if arr.size == 0 and cols is not None:
        arr = arr.reshape(0, cols)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns (one per joint), got shape {arr.shape}")
    _check_finite(name, arr)
    return arr


def _vector(name: str, value: ArrayLike, size: int, what: str) -> Array:
    """`value` as a finite 1-D float array of length `size` (`what` says why that length)."""
    arr = _array(name, value)
    if arr.ndim != 1 or arr.shape[0] != size:
        raise ValueError(f"{name} must have shape ({size},) ({what}), got shape {arr.shape}")
    _check_finite(name, arr)
    return arr


def _bound(name: str, value: ArrayLike | None, size: int) -> Array | None:
    """`value` as a 1-D float array of length `size` (``+-inf`` allowed: no bound), or None."""
    if value is None:
        return None
    arr = _array(name, value)
    if arr.ndim != 1 or arr.shape[0] != size:
        raise ValueError(f"{name} must have shape ({size},) (one per joint), got shape {arr.shape}")
    if np.isnan(arr).any():
        raise ValueError(f"{name} has a NaN at index {int(np.flatnonzero(np.isnan(arr))[0])}")
    return arr


def _check_finite(name: str, arr: Array) -> None:
    """Raise, naming the array and the first bad index, when `arr` has a NaN or an inf, or an
    entry beyond `MAX_MAGNITUDE`."""
    size = np.abs(arr)
    if (
        np.isfinite(arr.sum())  # NaN and inf propagate into the sum: one cheap check
        and size.max(initial=0.0) <= MAX_MAGNITUDE
        and not np.any((size < 1.0 / MAX_MAGNITUDE) & (size > 0.0))
    ):
        return
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        where = tuple(int(i) for i in bad[0])
        raise ValueError(
            f"{name} has {len(bad)} non-finite entries; the first is at index {where}: {arr[where]}"
        )
    bad = np.argwhere((size > MAX_MAGNITUDE) | ((size < 1.0 / MAX_MAGNITUDE) & (size > 0.0)))
    where = tuple(int(i) for i in bad[0])
    raise ValueError(
        f"{name}[{', '.join(map(str, where))}] = {arr[where]:.3g} is outside the range "
        f"{1.0 / MAX_MAGNITUDE:g}..{MAX_MAGNITUDE:g} of nonzero magnitudes: products of such "
        f"data overflow or underflow"
    )


def _weights(value: ArrayLike, size: int, what: str) -> Array:
    """`value` as ``size`` finite weights >= 0 (a diagonal of ``Q``)."""
    weights = _vector("weights", value, size, what)
    if np.any(weights < 0):
        i = int(np.argmin(weights))
        raise ValueError(f"weights must be >= 0 (diagonal of Q); weights[{i}] = {weights[i]}")
    return weights


def _labels(name: str, value: Sequence[str], size: int, what: str) -> tuple[str, ...]:
    """`value` as a tuple of ``size`` row names (`what` says whose rows)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise ValueError(f"{name} must be a sequence of strings, got {type(value).__name__}")
    labels = tuple(value)
    if not all(isinstance(label, str) for label in labels):
        raise ValueError(f"{name} must be a sequence of strings")
    if len(labels) != size:
        raise ValueError(f"{name} must have {size} entries ({what}), got {len(labels)}")
    return labels


def _rhs(value: ArrayLike, rows: int) -> Array:
    """`value` as the right-hand side ``h`` of ``rows`` inequality rows: numbers or +inf."""
    h = _array("h", value)
    if h.ndim != 1 or h.shape[0] != rows:
        raise ValueError(f"h must have shape ({rows},) (one per row of G), got shape {h.shape}")
    if np.isnan(h).any() or np.any(h == -np.inf):
        i = int(np.flatnonzero(np.isnan(h) | (h == -np.inf))[0])
        raise ValueError(f"h must be a number or +inf (no bound); h[{i}] = {h[i]}")
    return h


@dataclass(frozen=True, eq=False)
class TaskProblem:
    """One control step's problem: primary equality task and weighted secondary rows.

    Attributes:
        J_R: primary (relative) task Jacobian, ``m x n``.
        xdot_R: primary task velocity, ``m``.
        J_C: composite Jacobian of the secondary tasks, ``k x n`` (``k`` may be 0).
        zdot: desired secondary velocities, ``k``.
        weights: diagonal of ``Q``, ``k`` entries >= 0; a zero weight removes its row exactly.
        damping: ``lambda >= 0``, the weight of ``||qdot||`` (damped least squares).
        labels: optional name per secondary row, so a result can say which row is which.
        lb, ub: optional hard bounds ``lb <= qdot <= ub``, ``n`` entries each (``-inf`` /
            ``+inf`` for no bound; ``lb <= ub``). None: no bound on that side.
        G, h: optional hard inequality rows ``G qdot <= h`` (``p x n`` and ``p``; ``h`` may be
            ``+inf``: no bound). Both or neither.
        inequality_labels: optional name per row of ``G``.
    """

    J_R: Array
    xdot_R: Array
    J_C: Array
    zdot: Array
    weights: Array
    damping: float = 0.0
    labels: tuple[str, ...] | None = field(default=None)
    lb: Array | None = None
    ub: Array | None = None
    G: Array | None = None
    h: Array | None = None
    inequality_labels: tuple[str, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        J_R = _matrix("J_R", self.J_R)
        n = J_R.shape[1]
        if n == 0:
            raise ValueError("J_R has no columns: the problem needs at least one joint")
        if J_R.shape[0] == 0:
            raise ValueError("J_R has no rows: a step problem needs a primary task")
        J_C = _matrix("J_C", self.J_C, n)
        k = J_C.shape[0]
        object.__setattr__(self, "J_R", J_R)
        object.__setattr__(self, "J_C", J_C)
        object.__setattr__(
            self, "xdot_R", _vector("xdot_R", self.xdot_R, J_R.shape[0], "one per row of J_R")
        )
        object.__setattr__(self, "zdot", _vector("zdot", self.zdot, k, "one per row of J_C"))
        object.__setattr__(self, "weights", _weights(self.weights, k, "one per row of J_C"))
        try:
            damping = float(self.damping)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"damping must be a number, got {self.damping!r}") from None
        if not np.isfinite(damping) or damping < 0 or damping > MAX_MAGNITUDE:
            raise ValueError(f"damping must be a finite number >= 0, got {self.damping}")
        object.__setattr__(self, "damping", damping)
        if self.labels is not None:
            labels = _labels("labels", self.labels, k, "one per row of J_C")
            object.__setattr__(self, "labels", labels)
        self._check_inequalities(n)

    def _check_inequalities(self, n: int) -> None:
        """Validate and normalise ``lb, ub, G, h, inequality_labels`` (`n` joints)."""
        lb, ub = _bound("lb", self.lb, n), _bound("ub", self.ub, n)
        if lb is not None and ub is not None and np.any(lb > ub):
            i = int(np.flatnonzero(lb > ub)[0])
            raise ValueError(f"lb must be <= ub; lb[{i}] = {lb[i]} > ub[{i}] = {ub[i]}")
        if lb is not None and np.any(lb == np.inf):
            raise ValueError(f"lb[{int(np.argmax(lb))}] is +inf: no qdot can meet it")
        if ub is not None and np.any(ub == -np.inf):
            raise ValueError(f"ub[{int(np.argmin(ub))}] is -inf: no qdot can meet it")
        object.__setattr__(self, "lb", lb)
        object.__setattr__(self, "ub", ub)
        if (self.G is None) != (self.h is None):
            raise ValueError("G and h go together: give both or neither")
        if self.G is None:
            if self.inequality_labels is not None:
                raise ValueError("inequality_labels given without G and h")
            return
        G = _matrix("G", self.G, n)
        p = G.shape[0]
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "h", _rhs(self.h, p))
        if self.inequality_labels is not None:
            labels = _labels("inequality_labels", self.inequality_labels, p, "one per row of G")
            object.__setattr__(self, "inequality_labels", labels)

    @property
    def has_inequalities(self) -> bool:
        """Whether any bound or inequality row is posed (the closed forms cannot honour them)."""
        return (
            (self.G is not None and self.G.shape[0] > 0)
            or (self.lb is not None and bool(np.isfinite(self.lb).any()))
            or (self.ub is not None and bool(np.isfinite(self.ub).any()))
        )

    def inequality_violation(self, qdot: ArrayLike) -> float:
        """The largest of ``G qdot - h``, ``lb - qdot`` and ``qdot - ub``, clipped at 0."""
        qdot = np.asarray(qdot, dtype=float)
        worst = 0.0
        if self.G is not None and self.G.shape[0]:
            worst = max(worst, float(np.max(self.G @ qdot - self.h)))
        if self.lb is not None:
            worst = max(worst, float(np.max(self.lb - qdot)))
        if self.ub is not None:
            worst = max(worst, float(np.max(qdot - self.ub)))
        return worst

    def equilibrated(self) -> TaskProblem:
        """The same problem with each row of ``J_R`` (and its ``xdot_R``) and of ``G`` (and its
        ``h``) divided by the row's largest entry: the same feasible set and the same solution,
        but rows of one scale, so that tolerances and rank decisions treat every row alike
        (rows scaled 1e-5..1e5 made backends call a feasible problem infeasible). A zero or
        negligible row (`_NEGLIGIBLE_ROW`) is divided by the matrix's largest entry instead,
        so it stays negligible. The secondary rows are not touched: their scale is their
        weight, which is part of the problem."""
        J_R, xdot_R = _unit_rows(self.J_R, self.xdot_R)
        G, h = self.G, self.h
        if G is not None and h is not None:
            G, h = _unit_rows(G, h)
        if J_R is self.J_R and G is self.G:
            return self
        fields = dict(self.__dict__, J_R=J_R, xdot_R=xdot_R, G=G, h=h)
        scaled = object.__new__(TaskProblem)  # the data are checked already: no re-validation
        scaled.__dict__.update(fields)
        return scaled

    def without_inequalities(self) -> TaskProblem:
        """The same problem with every bound and inequality row removed."""
        return TaskProblem(
            self.J_R, self.xdot_R, self.J_C, self.zdot, self.weights, self.damping, self.labels
        )

    @property
    def nq(self) -> int:
        """Number of joint velocities (columns)."""
        return self.J_R.shape[1]

    def primary_residual(self, qdot: ArrayLike) -> float:
        """``||J_R qdot - xdot_R||``."""
        return float(np.linalg.norm(self.J_R @ np.asarray(qdot) - self.xdot_R))

    def secondary_residual(self, qdot: ArrayLike) -> float:
        """``||Q (zdot - J_C qdot)||``, the weighted secondary residual."""
        return float(np.linalg.norm(self.weights * (self.zdot - self.J_C @ np.asarray(qdot))))

    def objective(self, qdot: ArrayLike) -> float:
        """The minimised cost ``1/2 ||Q (zdot - J_C qdot)||^2 + 1/2 lambda^2 ||qdot||^2``."""
        qdot = np.asarray(qdot)
        return 0.5 * self.secondary_residual(qdot) ** 2 + 0.5 * self.damping**2 * float(qdot @ qdot)


_NEGLIGIBLE_ROW = 1e-10
"""`TaskProblem.equilibrated` leaves a row alone when its largest entry is below this fraction
of the matrix's largest: such a row is (numerically) zero, as at a kinematic singularity, and
scaling it up would hide the rank loss the solvers must see."""


_BALANCED = 10.0
"""Rows whose largest entries are all within this factor of each other and of 1 are left as
they are by `TaskProblem.equilibrated` (the usual case, robot Jacobians in SI units): scaling
them would change nothing that matters and cost every step a few microseconds."""


def _unit_rows(A: Array, b: Array) -> tuple[Array, Array]:
    """``(D A, D b)`` with ``D`` the inverse of each row's largest magnitude (of the matrix's
    largest for a negligible row, see `_NEGLIGIBLE_ROW`; 1 for a zero matrix), as read-only
    arrays; ``(A, b)`` themselves when the rows are balanced already (`_BALANCED`)."""
    scale = np.abs(A).max(axis=1, initial=0.0)
    largest = float(scale.max(initial=0.0)) or 1.0
    if scale.size and scale.min() >= 1.0 / _BALANCED and largest <= _BALANCED:
        return A, b
    scale[scale <= _NEGLIGIBLE_ROW * largest] = largest
    A, b = A / scale[:, None], b / scale
    A.flags.writeable = b.flags.writeable = False
    return A, b


class SolveStatus(str, enum.Enum):
    """How a solve ended."""

    SOLVED = "solved"
    """The problem was solved as posed."""
    DAMPED = "damped"
    """A singularity was met (``J_R`` rank-deficient, or eq. 15 near-singular) and damping was
    applied; the primary residual says how much of the primary task was kept."""
    INFEASIBLE = "infeasible"
    """The solver proved the constraints cannot all hold; the message names the conflicting
    rows (`coopik.solvers.diagnose`) and ``qdot`` is zero."""
    RELAXED = "relaxed"
    """The constraints could not all hold and the primary task was relaxed: the hard
    constraints are kept and the primary task became a heavily weighted soft task
    (`coopik.solvers.relax`, the ``relax`` policy of `coopik.Controller`); the primary
    residual says how much of it was given up. A usable answer (`Solution.ok`)."""
    FAILED = "failed"
    """The solver did not produce an answer; ``qdot`` is zero."""
    OVER_BUDGET = "over_budget"
    """An iterative backend used up its iteration or time budget for the step before it
    converged (an on-line controller cannot wait); ``qdot`` is zero and the message says
    which budget and how much was used."""
    UNSUPPORTED = "unsupported"
    """The solver cannot pose this problem as given (a closed form asked to honour
    inequalities); ``qdot`` is zero and the message says which solvers can."""


@dataclass(frozen=True, eq=False)
class Solution:
    """A solver's answer to a `TaskProblem`.

    Attributes:
        qdot: joint velocities (rad/s or m/s), never NaN (zeros when the solve failed).
        status: how the solve ended.
        message: human-readable detail (which singularity, what the backend said).
        primary_residual: ``||J_R qdot - xdot_R||``.
        secondary_residual: ``||Q (zdot - J_C qdot)||``.
        solver: the name of the solver that produced it.
    """

    qdot: Array
    status: SolveStatus
    message: str
    primary_residual: float
    secondary_residual: float
    solver: str

    @classmethod
    def of(
        cls, problem: TaskProblem, qdot: Array, status: SolveStatus, message: str, solver: str
    ) -> Solution:
        """Build a solution, computing its residuals from `problem`."""
        return cls(
            qdot=qdot,
            status=status,
            message=message,
            primary_residual=problem.primary_residual(qdot),
            secondary_residual=problem.secondary_residual(qdot),
            solver=solver,
        )

    @property
    def ok(self) -> bool:
        """True when the solve produced a usable answer (solved, damped or relaxed)."""
        return self.status in (SolveStatus.SOLVED, SolveStatus.DAMPED, SolveStatus.RELAXED)
