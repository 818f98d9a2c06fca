"""Hostile step problems and a verdict on every solver's answer to them, against independent
truth: a linear program for feasibility, the best answer's cost for optimality.

`fuzz_problem` draws a problem whose rows, weights and damping span many orders of magnitude
(row scales 1e-4..1e4, weights 1e-3..1e3 with zeros by default, damping 0 or 1e-4..1e4), with hard
inequality rows and bounds met by a known point (feasible), or with a pair of contradicting
rows (infeasible). `classify` runs solvers on one and sorts each answer into one `OUTCOMES`
class; `benchmarks/fuzz_solvers.py` counts them over many draws, the fuzz tests over a few.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ..problem import Array, SolveStatus, TaskProblem
from ..solvers import make_solver
from ..solvers._common import TIME_LIMIT
from ..solvers.verdict import judge

OUTCOMES = (
    "solved",
    "refused",
    "infeasible",
    "failed",
    "crashed",
    "nan",
    "wrong",
    "false_infeasible",
    "over_budget",
)
"""How an answer is classed. The first four are honest outcomes (a correct answer; a refusal of
a problem the solver cannot pose, UNSUPPORTED; infeasibility on a problem the LP shows
infeasible; a failure reported as such). The others are what the goal is zero of: an exception
(``crashed``), a non-finite ``qdot`` (``nan``), an answer marked usable that misses a row or
costs more than the best answer (``wrong``), INFEASIBLE on a problem the LP shows feasible
(``false_infeasible``), a solve that ran out of its iteration or time budget
(``over_budget``: status OVER_BUDGET, or longer than `TIME_LIMIT`)."""

COST_TOL = 1e-6
"""An answer is optimal when its cost is within ``COST_TOL (1 + cost)`` of the best answer's."""


@dataclass(frozen=True)
class Verdict:
    """One solver's answer to one fuzzed problem: its class, status, message and time."""

    solver: str
    outcome: str
    status: str
    message: str
    seconds: float


COST_DECADES = 3.0
"""`fuzz_problem`'s default spread of the weights, ``10^(+-3)``."""


def fuzz_problem(rng: np.random.Generator, cost_decades: float = COST_DECADES) -> TaskProblem:
    """One random step problem of hostile scale (see the module docstring); the weights span
    ``10^(+-cost_decades)``, the secondary rows and targets ``10^(+-(cost_decades - 1))``."""
    d = float(cost_decades)
    n = int(rng.integers(4, 20))
    m = int(rng.integers(1, min(6, n - 1) + 1))
    x0 = rng.standard_normal(n)  # meets every hard row of a feasible draw
    J_R = rng.standard_normal((m, n))
    if rng.random() < 0.5:
        J_R *= 10.0 ** rng.uniform(-4, 4, m)[:, None]
    k = int(rng.integers(0, 3 * n))
    J_C = rng.standard_normal((k, n)) * 10.0 ** rng.uniform(1 - d, d - 1, k)[:, None]
    weights = 10.0 ** rng.uniform(-d, d, k) * (rng.random(k) > 0.2)
    damping = 0.0 if rng.random() < 0.4 else float(10.0 ** rng.uniform(-4, 4))
    kw: dict[str, Array] = {}
    if rng.random() < 0.5:
        p = int(rng.integers(1, 2 * n))
        G = rng.standard_normal((p, n)) * 10.0 ** rng.uniform(-3, 3, p)[:, None]
        h = G @ x0 + np.abs(G).sum(axis=1) * rng.uniform(0.0, 1.0, p)
        if rng.random() < 0.3:  # g x <= c and -g x <= -c - 1: no x meets both
            g = G[0] / np.abs(G[0]).max()
            G, h = np.vstack([G, g, -g]), np.concatenate([h, [g @ x0, -(g @ x0) - 1.0]])
        kw.update(G=G, h=h)
    if rng.random() < 0.3:
        kw.update(lb=x0 - rng.uniform(0.0, 2.0, n), ub=x0 + rng.uniform(0.0, 2.0, n))
    zdot = rng.standard_normal(k) * 10.0 ** rng.uniform(1 - d, d - 1, k)
    return TaskProblem(J_R, J_R @ x0, J_C, zdot, weights, damping, **kw)


def feasible(problem: TaskProblem) -> bool:
    """Whether some ``qdot`` meets ``J_R qdot = xdot_R``, ``G qdot <= h`` and the bounds: a
    linear program (HiGHS) on the equilibrated rows, the independent truth for INFEASIBLE."""
    p = problem.equilibrated()
    G, h = p.G, p.h
    if G is not None and h is not None:
        finite = np.isfinite(h)
        G, h = G[finite], h[finite]
    n = p.nq
    lb = p.lb if p.lb is not None else np.full(n, -np.inf)
    ub = p.ub if p.ub is not None else np.full(n, np.inf)
    result = linprog(
        np.zeros(n),
        A_ub=G if G is not None and G.size else None,
        b_ub=h if G is not None and G.size else None,
        A_eq=p.J_R,
        b_eq=p.xdot_R,
        bounds=list(zip(lb, ub, strict=True)),
        method="highs",
    )
    return result.status == 0


def classify(problem: TaskProblem, solvers: Sequence[str]) -> list[Verdict]:
    """Every solver of `solvers` (each built fresh) on `problem`, each answer classed."""
    answers: dict[str, tuple[object, float]] = {}
    for name in solvers:
        start = time.perf_counter()
        try:
            answer: object = make_solver(name).solve(problem)
        except Exception as error:  # counting what escapes is the point
            answer = error
        answers[name] = (answer, time.perf_counter() - start)
    solved = [
        a.qdot
        for a, _ in answers.values()
        if getattr(a, "status", None) is SolveStatus.SOLVED and np.isfinite(a.qdot).all()
    ]
    # the best cost among the answers that meet every row (a DAMPED one need not)
    best = min((problem.objective(q) for q in solved if not judge(problem, q)), default=None)
    is_feasible = feasible(problem) if any(
        getattr(a, "status", None) is SolveStatus.INFEASIBLE for a, _ in answers.values()
    ) else True  # fmt: skip
    return [
        _verdict(problem, name, answer, seconds, best, is_feasible)
        for name, (answer, seconds) in answers.items()
    ]


def _verdict(
    problem: TaskProblem,
    name: str,
    answer: object,
    seconds: float,
    best: float | None,
    is_feasible: bool,
) -> Verdict:
    """The class of one answer (see `OUTCOMES`)."""
    if isinstance(answer, Exception):
        return Verdict(name, "crashed", "", repr(answer), seconds)
    status, message = answer.status, answer.message  # type: ignore[attr-defined]
    qdot = answer.qdot  # type: ignore[attr-defined]

    def verdict(outcome: str) -> Verdict:
        return Verdict(name, outcome, status.value, message, seconds)

    if not np.isfinite(qdot).all():
        return verdict("nan")
    if status is SolveStatus.OVER_BUDGET or seconds > TIME_LIMIT:
        return verdict("over_budget")
    if status is SolveStatus.INFEASIBLE:
        return verdict("infeasible" if not is_feasible else "false_infeasible")
    if status is SolveStatus.UNSUPPORTED:
        return verdict("refused")
    if not answer.ok:  # type: ignore[attr-defined]
        return verdict("failed")
    primary = status is SolveStatus.SOLVED
    cost = problem.objective(qdot)
    if judge(problem, qdot, primary=primary) or (
        primary and best is not None and cost > best + COST_TOL * (1.0 + abs(best))
    ):
        return verdict("wrong")
    return verdict("solved")
