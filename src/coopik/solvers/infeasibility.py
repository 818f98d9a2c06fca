"""When the hard constraints and the primary task cannot all hold: which rows conflict, and a
relaxed answer.

`diagnose` solves the *elastic* problem: every row gets a slack and the slacks are minimised,

```
minimise    1/2 ||s_eq||^2 + 1/2 ||s_in||^2 + 1/2 ||s_b||^2 + 1/2 delta ||qdot||^2
subject to  J_R qdot - xdot_R = s_eq
            G qdot <= h + s_in,             s_in >= 0
            lb - s_b <= qdot <= ub + s_b,   s_b >= 0  (one slack per finite bound side)
```

(``delta``, `DIAGNOSIS_DELTA` times ``J_R``'s scale, only makes the QP strictly convex). A
feasible problem needs no slack; in an infeasible one, the rows whose slack is nonzero are
those that conflict: they are named (primary rows by label or ``primary[i]``, inequality rows
by ``inequality_labels``, bounds by joint name or index).

`relax` keeps every hard constraint and turns the primary task into a heavily weighted soft
task (weight `RELAX_WEIGHT`): the answer follows the primary task as far as the constraints
allow, and its primary residual ``||J_R qdot - xdot_R||`` says how much was given up. Its
status is `SolveStatus.RELAXED`.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np
import qpsolvers

from coopik.problem import Array, Solution, SolveStatus, TaskProblem
from coopik.solvers._common import assemble_qp, failed, weighted_rows

__all__ = ["RELAX_WEIGHT", "describe", "diagnose", "primary_names", "relax"]

DIAGNOSIS_DELTA = 1e-9
"""Weight of ``||qdot||^2`` in the elastic problem, relative to ``||J_R||_F^2 / m``: small
enough not to create slack on a feasible problem (it moves the slacks by about
``delta |qdot|``, far below `SLACK_TOL`), large enough for quadprog's Cholesky."""

SLACK_TOL = 1e-6
"""A slack counts as nonzero above ``1e-6 (1 + max |right-hand side|)``."""

SLACK_SHARE = 0.01
"""...and above 1% of the largest slack. The quadratic elastic problem spreads a conflict over
every row coupled to it, with slacks falling off smoothly (on the shipped infeasible scenario:
17 rows above 1e-6, the largest 5e-3); the rows above this share are those that matter."""

RELAX_WEIGHT = 1e4
"""Weight of the primary task when relaxed: its squared residual costs ``1e8`` times a unit
of the secondary cost (weights about 1), so the primary task is given up only where the hard
constraints force it."""

RELAX_DELTA = 1e-10
"""Floor of the relaxed QP Hessian's diagonal, relative to ``w^2 ||J_R||_F^2 / m``: keeps it
positive definite when there are fewer secondary rows than null-space directions."""


def _bound_rows(lb: Array | None, ub: Array | None, n: int) -> tuple[Array, Array, list[int]]:
    """Finite bounds as rows ``C qdot <= d`` and the joint of each row (upper sides first)."""
    eye = np.eye(n)
    C, d, joints = [np.zeros((0, n))], [np.zeros(0)], []
    if ub is not None:
        upper = np.flatnonzero(np.isfinite(ub))
        C.append(eye[upper])
        d.append(ub[upper])
        joints += [int(i) for i in upper]
    if lb is not None:
        lower = np.flatnonzero(np.isfinite(lb))
        C.append(-eye[lower])
        d.append(-lb[lower])
        joints += [int(i) for i in lower]
    return np.vstack(C), np.concatenate(d), joints


def diagnose(
    problem: TaskProblem,
    joint_names: Sequence[str] | None = None,
    primary_labels: Sequence[str] | None = None,
) -> list[str]:
    """The rows that conflict, by name, largest slack first; empty when all can hold.

    Names: the primary rows ``primary_labels[i]`` (default ``primary[i]``), the inequality rows
    their ``inequality_labels`` (default ``G[i]``), the bounds ``upper bound of <joint>`` /
    ``lower bound of <joint>``, the joint by ``joint_names`` (default ``joint <index>``).
    Raises RuntimeError when the elastic QP cannot be solved (it is always feasible).
    """
    x, rows, joints, tol = _elastic(problem)
    n, m = problem.nq, problem.J_R.shape[0]
    p, b = rows.size, len(joints)
    s_eq, s_in, s_b = np.abs(x[n : n + m]), x[n + m : n + m + p], x[n + m + p :]
    primary = primary_names(problem, primary_labels)
    labels = problem.inequality_labels
    upper = 0 if problem.ub is None else int(np.isfinite(problem.ub).sum())
    named = [(s_eq[i], primary[i]) for i in range(m)]
    named += [(s_in[i], labels[rows[i]] if labels else f"G[{rows[i]}]") for i in range(p)]
    for i in range(b):
        joint = joints[i]
        name = joint_names[joint] if joint_names is not None else f"joint {joint}"
        named.append((s_b[i], f"{'upper' if i < upper else 'lower'} bound of {name}"))
    largest = max((slack for slack, _ in named), default=0.0)
    cut = max(tol, SLACK_SHARE * largest)
    return [name for slack, name in sorted(named, key=lambda x: -x[0]) if slack > cut]


_ELASTIC: weakref.WeakKeyDictionary[TaskProblem, tuple[Array, Array, list[int], float]]
_ELASTIC = weakref.WeakKeyDictionary()
"""`_elastic`'s answers, by problem object (a problem is immutable, and compared by identity)."""


def _elastic(problem: TaskProblem) -> tuple[Array, Array, list[int], float]:
    """The elastic problem's solution ``x = (qdot, s_eq, s_in, s_b)``, the finite rows of
    ``h`` it slackens, the joint of each bound slack and the slack tolerance; solved once per
    problem: an infeasible step of a run is diagnosed twice, by its solver for its message
    and by the controller for the rows' and joints' names."""
    found = _ELASTIC.get(problem)
    if found is None:
        found = _ELASTIC[problem] = _solve_elastic(problem)
    return found


def _solve_elastic(problem: TaskProblem) -> tuple[Array, Array, list[int], float]:
    """`_elastic`'s computation (see the module's docstring)."""
    problem = problem.equilibrated()  # slacks in each row's own scale
    n, m = problem.nq, problem.J_R.shape[0]
    G, h = problem.G, problem.h
    if G is None or h is None:
        G, h = np.zeros((0, n)), np.zeros(0)
    rows = np.flatnonzero(np.isfinite(h))
    G, h = G[rows], h[rows]
    C, d, joints = _bound_rows(problem.lb, problem.ub, n)
    p, b = h.size, d.size
    size = n + m + p + b
    jj = float(np.vdot(problem.J_R, problem.J_R)) / m or 1.0
    P = np.eye(size)
    P[:n, :n] *= DIAGNOSIS_DELTA * jj
    q = np.zeros(size)
    A = np.hstack([problem.J_R, -np.eye(m), np.zeros((m, p + b))])
    ineq = np.zeros((2 * (p + b), size))
    ineq[:p, :n], ineq[:p, n + m : n + m + p] = G, -np.eye(p)
    ineq[p : p + b, :n], ineq[p : p + b, n + m + p :] = C, -np.eye(b)
    ineq[p + b :, n + m :] = -np.eye(p + b)  # s_in, s_b >= 0
    rhs = np.concatenate([h, d, np.zeros(p + b)])
    x = qpsolvers.solve_qp(
        P, q, ineq if rhs.size else None, rhs if rhs.size else None, A, problem.xdot_R,
        solver="quadprog",
    )  # fmt: skip
    if x is None:
        raise RuntimeError("the elastic problem could not be solved")
    scale = np.abs(np.concatenate([problem.xdot_R, h, d]))
    x.setflags(write=False)  # shared by every diagnosis of this problem
    return x, rows, joints, SLACK_TOL * (1.0 + float(scale.max(initial=0.0)))


def primary_names(problem: TaskProblem, primary_labels: Sequence[str] | None = None) -> list[str]:
    """The names `diagnose` gives the primary rows: `primary_labels`, or ``primary[i]``."""
    m = problem.J_R.shape[0]
    if primary_labels is not None and len(primary_labels) == m:
        return list(primary_labels)
    return [f"primary[{i}]" for i in range(m)]


def describe(
    problem: TaskProblem, conflicts: Sequence[str], primary_labels: Sequence[str] | None = None
) -> str:
    """The message of an infeasible step, from `diagnose`'s list (same `primary_labels`)."""
    if not conflicts:
        return "infeasible (no conflicting rows found by the elastic problem)"
    names = set(primary_names(problem, primary_labels))
    primary = [c for c in conflicts if c in names]
    hard = [c for c in conflicts if c not in names]
    if primary and hard:
        return f"infeasible: the primary task ({', '.join(primary)}) conflicts with " + ", ".join(
            hard
        )
    return "infeasible: these rows conflict: " + ", ".join(conflicts)


def relax(
    problem: TaskProblem, weight: float = RELAX_WEIGHT, message: str = "", solver: str = "relax"
) -> Solution:
    """The hard constraints kept, the primary task a soft task of weight `weight`.

    Minimises ``1/2 w^2 ||J_R qdot - xdot_R||^2 + 1/2 ||Q (zdot - J_C qdot)||^2 +
    1/2 lambda^2 ||qdot||^2`` subject to the bounds and inequality rows (quadprog). Status
    RELAXED (FAILED when even the hard constraints alone cannot hold); `message` is prefixed
    to the relaxation's size.
    """
    data = assemble_qp(problem, penalty=0.0, eps=0.0)  # for its (equilibrated) hard rows
    WJ, Wz = weighted_rows(problem)
    J, xdot = problem.J_R, problem.xdot_R
    w2 = float(weight) ** 2
    P = WJ.T @ WJ + w2 * (J.T @ J)
    P.ravel()[:: problem.nq + 1] += problem.damping**2
    q = -(WJ.T @ Wz) - w2 * (J.T @ xdot)
    scale = w2 * float(np.vdot(J, J)) / J.shape[0] or 1.0
    P /= scale  # to unit scale: quadprog's tolerances are absolute
    q /= scale
    P.ravel()[:: problem.nq + 1] += RELAX_DELTA
    G, h = data.bounds_as_rows()
    try:
        x = qpsolvers.solve_qp(
            P, q, G if h.size else None, h if h.size else None, solver="quadprog"
        )
    except ValueError as error:  # quadprog: "constraints are inconsistent"
        return failed(problem, solver, f"relaxation failed: {error}")
    if x is None or not np.isfinite(x).all():
        return failed(problem, solver, "relaxation failed: no solution")
    residual = problem.primary_residual(x)
    note = f"relaxed: ||J_R qdot - xdot_R|| = {residual:.3e} (weight {weight:g})"
    return Solution.of(
        problem, x, SolveStatus.RELAXED, f"{message}; {note}" if message else note, solver
    )
