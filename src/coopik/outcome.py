"""What a run records of one step (`StepOutcome`), from the reference step or the compiled one.

Below both `coopik.controller` and `coopik.fast`, which build it, so neither imports the other
for it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .problem import SolveStatus, TaskProblem

Array = NDArray[np.float64]


class StepOutcome(NamedTuple):
    """What a run records of one step, from the reference step or the fast one (`coopik.fast`).

    Attributes:
        qdot: joint velocities (rad/s or m/s).
        status: how the solve ended.
        message: the solver's message ("" when it has nothing to say).
        error: the primary task's tracking error at the start of the step.
        min_distance: the smallest watched pair distance (m; inf when none are watched).
        rows: per secondary task, in the controller's order, its number of rows.
        relaxation: ``||J_R qdot - xdot_R||`` of a RELAXED step, else 0.
        seconds: wall time of the whole step.
        problem: the step's `TaskProblem` (None from the fast step's kernel, which builds none).
        compiled: True when the fast step's kernel answered (`coopik.fast`), False for the
            reference step.
        declined: why the fast step's kernel declined this step ("" when it answered, or
            when the reference step was taken without asking the kernel).

    A named tuple: the fast step builds one per step, and a tuple costs a fraction of a
    dataclass to build.
    """

    qdot: Array
    status: SolveStatus
    message: str
    error: Array
    min_distance: float
    rows: tuple[int, ...]
    relaxation: float
    seconds: float
    problem: TaskProblem | None = None
    compiled: bool = False
    declined: str = ""

    @property
    def ok(self) -> bool:
        """True when the step produced a usable answer (solved, damped or relaxed)."""
        return self.status in (SolveStatus.SOLVED, SolveStatus.DAMPED, SolveStatus.RELAXED)
