"""``coopik solvers``: list the solvers installed here and what each supports."""

from __future__ import annotations

import argparse
from dataclasses import dataclass


@dataclass(frozen=True)
class SolverInfo:
    """What one solver is and supports.

    Attributes:
        name: its name (``solver.name`` in a scenario, ``--solver``).
        kind: ``closed form``, ``QP (qpsolvers)`` or ``QP (direct)``.
        hard_constraints: whether it honours bounds and ``G qdot <= h`` (the closed forms
            refuse a problem with any: status ``unsupported``).
        warm_start: whether it starts each step from the previous one.
        fast: whether ``solver.fast`` (the compiled step, `coopik.fast`) can use it.
        options: its keyword options (``solver.options``).
    """

    name: str
    kind: str
    hard_constraints: bool
    warm_start: bool
    fast: bool
    options: tuple[str, ...]


def _options(solver: object) -> tuple[str, ...]:
    """The keyword options of `solver`'s constructor (``**settings`` as ``<name>...``)."""
    import inspect

    names = []
    for p in inspect.signature(type(solver)).parameters.values():
        if p.name == "backend":  # qp:<backend> fixes it
            continue
        names.append(f"{p.name}..." if p.kind is p.VAR_KEYWORD else p.name)
    return tuple(names)


def describe(name: str) -> SolverInfo:
    """The `SolverInfo` of the installed solver `name`."""
    from ..solvers import make_solver
    from ..solvers.closed_form import ClosedForm, _ClosedFormBase
    from ..solvers.direct import DAQPDirect, ProxQPDirect
    from ..solvers.qp import QPSolver

    solver = make_solver(name)
    if isinstance(solver, _ClosedFormBase):
        kind = "closed form"
    elif isinstance(solver, QPSolver):
        kind = "QP (qpsolvers)"
    else:
        kind = "QP (direct)"
    return SolverInfo(
        name=name,
        kind=kind,
        hard_constraints=not isinstance(solver, _ClosedFormBase),
        warm_start=isinstance(solver, DAQPDirect | ProxQPDirect),
        fast=isinstance(solver, ClosedForm | DAQPDirect),
        options=_options(solver),
    )


def solver_table(infos: list[SolverInfo]) -> str:
    """A plain-text table of `infos`, one solver per line."""
    head = ["solver", "kind", "hard constraints", "warm start", "fast step", "options"]
    rows = [
        [
            i.name,
            i.kind,
            "yes" if i.hard_constraints else "no (refused)",
            "yes" if i.warm_start else "no",
            "yes" if i.fast else "no",
            ", ".join(i.options),
        ]
        for i in infos
    ]
    widths = [max(len(head[c]), *(len(r[c]) for r in rows)) for c in range(len(head) - 1)]

    def line(cells: list[str]) -> str:
        return "  ".join([*(x.ljust(w) for x, w in zip(cells, widths, strict=False)), cells[-1]])

    return "\n".join([line(head), *(line(r) for r in rows)])


def cmd_solvers(args: argparse.Namespace) -> int:
    """``coopik solvers``: print the installed solvers and what each supports."""
    from ..solvers import available_solvers

    print(solver_table([describe(name) for name in available_solvers()]))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopik solvers`` to the subcommands."""
    solvers = sub.add_parser(
        "solvers",
        help="list the solvers installed here and what each supports",
        description="List every solver name (for solver.name in a scenario and --solver) with "
        "its kind, whether it honours hard constraints, warm-starts, can run the compiled "
        "step (solver.fast) and which solver.options it takes.",
        epilog="example: coopik solvers",
    )
    solvers.set_defaults(func=cmd_solvers)
